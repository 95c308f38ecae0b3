// Wrapped muscle paths against OpenSim 4.6's own MuscleAnalysis (../shared/data/opensim-live,
// README.md there says how they were made): lengths and moment arms, every muscle, every frame.
// Tolerances are the issue's: 1e-4 m for lengths, 1e-3 m for moment arms.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../../../tests/test_data.hpp"
#include "osimskin/io/storage.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"
#include "osimskin/osim/scale_set.hpp"
#include "osimskin/osim/wrapped_path.hpp"

namespace osimskin::osim {
namespace {

// What a comparison found: the worst error, where, and the worst of the straight path there.
struct Worst {
  double error = 0.0;
  std::string where;
  std::size_t compared = 0;
};

// Lengths (coordinate < 0) or moment arms about `coordinate`, per frame and muscle, against an
// OpenSim MuscleAnalysis table. Prints each muscle's worst error when `verbose`.
Worst compare(const Model& model, const Motion& motion, const io::Table& oracle, int coordinate, bool verbose = false) {
  Worst worst;
  EXPECT_EQ(motion.frames(), oracle.rows());
  std::vector<RigidTransform> x(model.bodies.size());
  std::vector<double> per_muscle(model.muscles.size(), 0.0);
  WrappedPath path;
  MomentArmScratch scratch;
  for (std::size_t f = 0; f < motion.frames() && f < oracle.rows(); ++f) {
    EXPECT_NEAR(motion.time[f], oracle.time[f], 1e-6);
    const double* q = motion.frame(f);
    body_transforms(model, q, x);
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      const int col = oracle.column(model.muscles[m].name);
      if (col < 0) continue;
      compute_wrapped_path(model, model.muscles[m], q, x, path);
      const double ours = coordinate < 0 ? path.length : moment_arm(model, model.muscles[m], path, q, coordinate, scratch);
      const double err = std::abs(ours - oracle.values(static_cast<Eigen::Index>(f), col));
      per_muscle[m] = std::max(per_muscle[m], err);
      if (err > worst.error) {
        worst.error = err;
        worst.where = model.muscles[m].name + " frame " + std::to_string(f);
      }
      ++worst.compared;
    }
  }
  if (verbose) {
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      if (per_muscle[m] > 1e-5) std::printf("  %-22s %.3g\n", model.muscles[m].name.c_str(), per_muscle[m]);
    }
  }
  return worst;
}

const char* kVerbose = std::getenv("OSIMSKIN_ORACLE_VERBOSE");

TEST(WrappedPathOracle, Arm26LengthsMatchOpenSimWithTheCylinderAndEllipsoidWraps) {
  const Model model = read_model(test::data("opensim-models/Models/Arm26/arm26.osim"));
  const Motion motion = read_motion(model, test::data("opensim-models/Tutorials/Computed_Muscle_Control/OutputReference/"
                                                      "InverseKinematics/arm26_InverseKinematics.mot"));
  const io::Table oracle = io::read_storage(test::data("opensim-live/arm26/arm26_MuscleAnalysis_Length.sto"));
  const Worst w = compare(model, motion, oracle, -1, kVerbose);
  EXPECT_EQ(w.compared, 6u * 121u);
  EXPECT_LE(w.error, 1e-4) << "at " << w.where;
  std::printf("arm26 lengths: max error %.3g m (%s)\n", w.error, w.where.c_str());
}

TEST(WrappedPathOracle, Arm26MomentArmsMatchOpenSim) {
  const Model model = read_model(test::data("opensim-models/Models/Arm26/arm26.osim"));
  const Motion motion = read_motion(model, test::data("opensim-models/Tutorials/Computed_Muscle_Control/OutputReference/"
                                                      "InverseKinematics/arm26_InverseKinematics.mot"));
  for (const char* coord : {"r_shoulder_elev", "r_elbow_flex"}) {
    const io::Table oracle =
        io::read_storage(test::data(std::string("opensim-live/arm26/arm26_MuscleAnalysis_MomentArm_") + coord + ".sto"));
    const Worst w = compare(model, motion, oracle, model.coordinate_index(coord), kVerbose);
    EXPECT_EQ(w.compared, 6u * 121u);
    EXPECT_LE(w.error, 1e-3) << coord << " at " << w.where;
    std::printf("arm26 moment arms about %s: max error %.3g m (%s)\n", coord, w.error, w.where.c_str());
  }
}

const char* kLaiModel = "field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim";

TEST(WrappedPathOracle, LaiArnoldWalkLengthsMatchOpenSim) {
  const Model model = read_model(test::data(kLaiModel));
  const Motion motion = read_motion(model, test::data("field-models/opencap-processing/walk.mot"));
  const io::Table oracle = io::read_storage(test::data("opensim-live/laiarnold_walk/laiarnold_walk_MuscleAnalysis_Length.sto"));
  const Worst w = compare(model, motion, oracle, -1, kVerbose);
  EXPECT_EQ(w.compared, 80u * 222u);
  EXPECT_LE(w.error, 1e-4) << "at " << w.where;
  std::printf("Lai-Arnold lengths: max error %.3g m (%s)\n", w.error, w.where.c_str());
}

TEST(WrappedPathOracle, LaiArnoldWalkMomentArmsMatchOpenSimWithThePatellaCoupled) {
  const Model model = read_model(test::data(kLaiModel));
  const Motion motion = read_motion(model, test::data("field-models/opencap-processing/walk.mot"));
  for (const char* coord : {"knee_angle_r", "hip_flexion_r", "ankle_angle_r"}) {
    const io::Table oracle = io::read_storage(
        test::data(std::string("opensim-live/laiarnold_walk/laiarnold_walk_MuscleAnalysis_MomentArm_") + coord + ".sto"));
    const Worst w = compare(model, motion, oracle, model.coordinate_index(coord), kVerbose);
    EXPECT_EQ(w.compared, 80u * 222u);
    EXPECT_LE(w.error, 1e-3) << coord << " at " << w.where;
    std::printf("Lai-Arnold moment arms about %s: max error %.3g m (%s)\n", coord, w.error, w.where.c_str());
  }
}

// OpenSim 4.6's Scale tool scaled Rajagopal 2016 (opensim-live/scale_rajagopal_walk): every
// wrap object of its output against our application of the same scale set to the generic
// model. The output file prints 17 digits, hence 1e-9 m.
TEST(WrappedPathOracle, ScalingMovesAndSizesWrapObjectsAsOpenSimsScaleTool) {
  Model ours = read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  const auto live = test::data("opensim-live/scale_rajagopal_walk");
  ScaleSet scales = read_scale_set(live / "scaleSet_applied_walk.xml");
  std::erase_if(scales.factors, [&](const auto& f) { return ours.body_index(f.first) < 0; });  // its *_offset frames scale nothing
  apply_scale_set(ours, scales, live / "scaleSet_applied_walk.xml");
  const Model theirs = read_model(live / "subject_scaled_walk.osim");
  ASSERT_EQ(ours.wrap_objects.size(), theirs.wrap_objects.size());
  ASSERT_GT(ours.wrap_objects.size(), 10u);
  double worst = 0.0;
  std::string where;
  for (std::size_t i = 0; i < ours.wrap_objects.size(); ++i) {
    const WrapObject& a = ours.wrap_objects[i];
    const WrapObject& b = theirs.wrap_objects[i];
    ASSERT_EQ(a.name, b.name);
    const double err = std::max({(a.frame.translation - b.frame.translation).cwiseAbs().maxCoeff(), std::abs(a.radius - b.radius),
                                 std::abs(a.length - b.length), (a.dimensions - b.dimensions).cwiseAbs().maxCoeff(),
                                 std::abs(a.inner_radius - b.inner_radius), std::abs(a.outer_radius - b.outer_radius)});
    if (err > worst) worst = err, where = a.name;
  }
  EXPECT_LE(worst, 1e-9) << where;
}

}  // namespace
}  // namespace osimskin::osim
