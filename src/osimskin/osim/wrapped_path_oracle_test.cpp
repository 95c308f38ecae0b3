// Wrapped muscle paths against OpenSim 4.6's own MuscleAnalysis (../shared/data/opensim-live,
// README.md there says how they were made): lengths and moment arms, every muscle, every frame.
// Tolerances are the issue's: 1e-4 m for lengths, 1e-3 m for moment arms.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/io/storage.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"
#include "osimskin/osim/scale_set.hpp"
#include "osimskin/osim/wrapped_path.hpp"
#include "support/test_data.hpp"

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
      const double ours =
          coordinate < 0 ? path.length : moment_arm(model, model.muscles[m], path, q, coordinate, scratch);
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

// One live MuscleAnalysis run: its model, motion, and output files' common prefix.
struct Run {
  const char* label;
  const char* model;
  const char* motion;
  const char* prefix;  // under opensim-live/, before Length.sto or MomentArm_<coord>.sto
  std::size_t muscles, frames;
};

const Run kArm26{
    "arm26",
    "opensim-models/Models/Arm26/arm26.osim",
    "opensim-models/Tutorials/Computed_Muscle_Control/OutputReference/InverseKinematics/arm26_InverseKinematics.mot",
    "arm26/arm26_MuscleAnalysis_",
    6,
    121};
const Run kLaiArnold{"Lai-Arnold",
                     "field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim",
                     "field-models/opencap-processing/walk.mot",
                     "laiarnold_walk/laiarnold_walk_MuscleAnalysis_",
                     80,
                     222};

// Every muscle in every frame against the run's `file` (Length, or MomentArm_<coord> with
// coordinate >= 0), within tol.
void expect_run_matches(const Run& run, const std::string& file, int coordinate, double tol) {
  const Model model = read_model(test::data(run.model));
  const Motion motion = read_motion(model, test::data(run.motion));
  const io::Table oracle = io::read_storage(test::data(std::string("opensim-live/") + run.prefix + file + ".sto"));
  const Worst w = compare(model, motion, oracle, coordinate, kVerbose);
  EXPECT_EQ(w.compared, run.muscles * run.frames) << file;
  EXPECT_LE(w.error, tol) << file << " at " << w.where;
  std::printf("%s %s: max error %.3g m (%s)\n", run.label, file.c_str(), w.error, w.where.c_str());
}

void expect_moment_arms_match(const Run& run, std::initializer_list<const char*> coordinates) {
  const Model model = read_model(test::data(run.model));
  for (const char* coord : coordinates) {
    ASSERT_GE(model.coordinate_index(coord), 0) << coord;
    expect_run_matches(run, std::string("MomentArm_") + coord, model.coordinate_index(coord), 1e-3);
  }
}

TEST(WrappedPathOracle, Arm26LengthsMatchOpenSimWithTheCylinderAndEllipsoidWraps) {
  expect_run_matches(kArm26, "Length", -1, 1e-4);
}

TEST(WrappedPathOracle, Arm26MomentArmsMatchOpenSim) {
  expect_moment_arms_match(kArm26, {"r_shoulder_elev", "r_elbow_flex"});
}

TEST(WrappedPathOracle, LaiArnoldWalkLengthsMatchOpenSim) { expect_run_matches(kLaiArnold, "Length", -1, 1e-4); }

TEST(WrappedPathOracle, LaiArnoldWalkMomentArmsMatchOpenSimWithThePatellaCoupled) {
  expect_moment_arms_match(kLaiArnold, {"knee_angle_r", "hip_flexion_r", "ankle_angle_r"});
}

// OpenSim 4.6's Scale tool scaled Rajagopal 2016 (opensim-live/scale_rajagopal_walk): every
// wrap object of its output against our application of the same scale set to the generic
// model. The output file prints 17 digits, hence 1e-9 m.
TEST(WrappedPathOracle, ScalingMovesAndSizesWrapObjectsAsOpenSimsScaleTool) {
  Model ours = read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  const auto live = test::data("opensim-live/scale_rajagopal_walk");
  ScaleSet scales = read_scale_set(live / "scaleSet_applied_walk.xml");
  std::erase_if(scales.factors,
                [&](const auto& f) { return ours.body_index(f.first) < 0; });  // its *_offset frames scale nothing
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
    const double err =
        std::max({(a.frame.translation - b.frame.translation).cwiseAbs().maxCoeff(), std::abs(a.radius - b.radius),
                  std::abs(a.length - b.length), (a.dimensions - b.dimensions).cwiseAbs().maxCoeff(),
                  std::abs(a.inner_radius - b.inner_radius), std::abs(a.outer_radius - b.outer_radius)});
    if (err > worst) worst = err, where = a.name;
  }
  EXPECT_LE(worst, 1e-9) << where;
}

}  // namespace
}  // namespace osimskin::osim
