// Kinematics against reference outputs written by OpenSim itself (../shared/data/README.md,
// "Reference outputs written by OpenSim"). Tolerances are the issue's, stated per test.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "osimskin/io/storage.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"
#include "osimskin/osim/scale_set.hpp"
#include "support/test_data.hpp"

namespace osimskin::osim {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// Compares BodyKinematics positions (mass centres, m) and body-fixed XYZ angles (deg) with an
// OpenSim BodyKinematics_pos file, frame by frame. Angles are compared modulo 360 deg.
void expect_body_kinematics(const Model& model, const Motion& motion, const io::Table& oracle, double pos_tol,
                            double angle_tol) {
  ASSERT_EQ(motion.frames(), oracle.rows());
  std::vector<RigidTransform> x(model.bodies.size());
  double worst_pos = 0.0, worst_angle = 0.0;
  std::string worst_pos_where, worst_angle_where;
  std::size_t compared = 0;
  for (std::size_t f = 0; f < motion.frames(); ++f) {
    ASSERT_NEAR(motion.time[f], oracle.time[f], 1e-9);
    body_transforms(model, motion.frame(f), x);
    for (std::size_t b = 0; b < model.bodies.size(); ++b) {
      const std::string& name = model.bodies[b].name;
      const int cx = oracle.column(name + "_X");
      if (cx < 0) continue;
      const Eigen::Vector3d p = x[b].apply(model.bodies[b].mass_center);
      const Eigen::Vector3d a = body_fixed_xyz_angles(x[b].rotation) * kRadToDeg;
      for (int k = 0; k < 3; ++k) {
        const double dp = std::abs(p[k] - oracle.values(static_cast<Eigen::Index>(f), cx + k));
        double da = std::abs(a[k] - oracle.values(static_cast<Eigen::Index>(f), cx + 3 + k));
        da = std::min(da, std::abs(360.0 - da));
        if (dp > worst_pos) {
          worst_pos = dp;
          worst_pos_where = name + " frame " + std::to_string(f);
        }
        if (da > worst_angle) {
          worst_angle = da;
          worst_angle_where = name + " frame " + std::to_string(f);
        }
      }
      ++compared;
    }
  }
  EXPECT_GT(compared, motion.frames() * 5);
  EXPECT_LE(worst_pos, pos_tol) << "at " << worst_pos_where;
  EXPECT_LE(worst_angle, angle_tol) << "at " << worst_angle_where;
}

TEST(KinematicsOracle, Gait2354BodyKinematicsMatchOpenSim) {
  const auto dir = test::data("opensim-models/Pipelines/Gait2354_Simbody/OutputReference");
  Model model = read_model(dir / "subject01_simbody_adjusted.osim");
  // The oracle run used this torso mass centre, not the file's (shared/data/README.md).
  model.bodies[model.body_index("torso")].mass_center = Eigen::Vector3d(0.01685, 0.34551, 0.015433);
  const Motion motion = read_motion(model, dir / "ResultsForward/subject01_walk1_Kinematics_q.sto");
  EXPECT_TRUE(motion.in_degrees);
  const io::Table oracle = io::read_storage(dir / "ResultsForward/subject01_walk1_BodyKinematics_pos_global.sto");
  expect_body_kinematics(model, motion, oracle, 1e-6, 1e-5);
}

TEST(KinematicsOracle, Gait2392BodyKinematicsMatchOpenSimThoughTheHeaderSaysRadians) {
  const auto dir = test::data("opensim-models/Pipelines/Gait2392_Simbody/OutputReference");
  Model model = read_model(dir / "subject01_simbody_adjusted.osim");
  model.bodies[model.body_index("torso")].mass_center = Eigen::Vector3d(0.00652, 0.34551, 0.033141);
  const io::Table q = io::read_storage(dir / "ResultsForward/subject01_walk1_Kinematics_q.sto");
  ASSERT_TRUE(q.header_in_degrees.has_value());
  EXPECT_FALSE(*q.header_in_degrees);  // the header lies ...
  const Motion motion = motion_from_table(model, q);
  EXPECT_TRUE(motion.in_degrees) << motion.units_decision;  // ... and the values tell
  const io::Table oracle = io::read_storage(dir / "ResultsForward/subject01_walk1_BodyKinematics_pos.sto");
  expect_body_kinematics(model, motion, oracle, 1e-6, 1e-5);
}

// OpenCap's walk on the Lai-Arnold model (patella couplers) against OpenSim 4.6's
// BodyKinematics (opensim-live/laiarnold_walk): every body of every frame within 1e-6 m and
// 1e-5 deg. walk.mot says inDegrees=yes, yet its knee_angle_*_beta columns hold radians, as
// OpenSim writes the columns of coordinates it calls Coupled.
TEST(KinematicsOracle, LaiArnoldWalkBodyKinematicsMatchOpenSim) {
  const Model model = read_model(
      test::data("field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim"));
  const Motion motion = read_motion(model, test::data("field-models/opencap-processing/walk.mot"));
  EXPECT_TRUE(motion.in_degrees) << motion.units_decision;
  for (const auto& w : motion.warnings) EXPECT_EQ(w.find("disagrees"), std::string::npos) << w;
  const io::Table oracle =
      io::read_storage(test::data("opensim-live/laiarnold_walk/laiarnold_walk_BodyKinematics_pos_global.sto"));
  expect_body_kinematics(model, motion, oracle, 1e-6, 1e-5);
}

// The same walk with its patella columns corrupted (an offset of 0.3 rad on the right, the
// values in degrees on the left): the bodies are where OpenSim's assembly puts them all the
// same, because the dependent coordinates follow their couplers, and one warning per coupler
// says which coordinate disagreed and by how much.
TEST(KinematicsOracle, LaiArnoldBodiesMatchOpenSimWhateverThePatellaColumnsHold) {
  const Model model = read_model(
      test::data("field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim"));
  io::Table walk = io::read_storage(test::data("field-models/opencap-processing/walk.mot"));
  const int right = walk.column("knee_angle_r_beta"), left = walk.column("knee_angle_l_beta");
  ASSERT_GE(right, 0);
  ASSERT_GE(left, 0);
  walk.values.col(right).array() += 0.3;
  walk.values.col(left) *= 180.0 / std::numbers::pi;
  const auto corrupted = test::scratch_dir("laiarnold_patella") / "walk_corrupted_patella.mot";
  io::write_storage(corrupted, walk);
  const Motion motion = read_motion(model, corrupted);
  const io::Table oracle =
      io::read_storage(test::data("opensim-live/laiarnold_walk/laiarnold_walk_BodyKinematics_pos_global.sto"));
  expect_body_kinematics(model, motion, oracle, 1e-6, 1e-5);
  std::size_t right_warnings = 0, left_warnings = 0;
  for (const auto& w : motion.warnings) {
    if (w.find("knee_angle_r_beta") != std::string::npos && w.find("by up to 0.3 rad") != std::string::npos)
      ++right_warnings;
    if (w.find("knee_angle_l_beta") != std::string::npos && w.find("disagrees") != std::string::npos) ++left_warnings;
  }
  EXPECT_EQ(right_warnings, 1u);
  EXPECT_EQ(left_warnings, 1u);
}

TEST(KinematicsOracle, DoublePendulumPointKinematicsMatchOpenSim) {
  const Model model = read_model(test::data("opensim-core/Applications/Analyze/tests/resources/double_pendulum.osim"));
  const Motion motion =
      read_motion(model, test::data("opensim-models/Tutorials/Point_Kinematics_Example/double_pendulum_run.sto"));
  const io::Table oracle = io::read_storage(
      test::data("opensim-models/Tutorials/Point_Kinematics_Example/double_pendulum_PointKinematics_COM_pos.sto"));
  ASSERT_EQ(motion.frames(), oracle.rows());
  const int rod2 = model.body_index("rod2");
  ASSERT_GE(rod2, 0);
  std::vector<RigidTransform> x(model.bodies.size());
  double worst = 0.0;
  for (std::size_t f = 0; f < motion.frames(); ++f) {
    body_transforms(model, motion.frame(f), x);
    const Eigen::Vector3d p = x[rod2].translation;  // the point (0, 0, 0) of rod2
    for (int k = 0; k < 3; ++k)
      worst = std::max(worst, std::abs(p[k] - oracle.values(static_cast<Eigen::Index>(f), k)));
  }
  EXPECT_LE(worst, 1e-7);
}

TEST(KinematicsOracle, Gait1018MuscleLengthsMatchOpenSim) {
  const Model model = read_model(test::data("opensim-core/OpenSim/Moco/Test/walk_gait1018_subject01.osim"));
  const Motion motion =
      read_motion(model, test::data("opensim-core/OpenSim/Moco/Test/walk_gait1018_state_reference.mot"));
  const io::Table oracle = io::read_storage(
      test::data("opensim-core/OpenSim/Tests/Wrapping/std_testGeometryPathWrapping_walk_gait1018_muscle_lengths.sto"));
  ASSERT_EQ(motion.frames(), oracle.rows());
  std::vector<RigidTransform> x(model.bodies.size());
  double worst = 0.0;
  std::size_t columns = 0;
  for (std::size_t c = 0; c < oracle.labels.size(); ++c) {
    const std::string& label = oracle.labels[c];
    const std::string name =
        label.substr(std::string("/forceset/").size(), label.find('|') - std::string("/forceset/").size());
    const int m = model.muscle_index(name);
    ASSERT_GE(m, 0) << label;
    ++columns;
    for (std::size_t f = 0; f < motion.frames(); ++f) {
      body_transforms(model, motion.frame(f), x);
      const double length = muscle_length(model, model.muscles[m], motion.frame(f), x);
      worst =
          std::max(worst, std::abs(length - oracle.values(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c))));
    }
  }
  EXPECT_EQ(columns, 18u);
  EXPECT_LE(worst, 1e-6);
}

// The Scale tool's output model against our application of its ScaleSet to the generic model:
// every body origin, marker and muscle path point in ground, at the default pose and across a
// walk. The scale factors are printed with 6 digits, hence 5e-6 m.
TEST(KinematicsOracle, ScaleSetReproducesTheScaleToolOutput) {
  const auto pipeline = test::data("opensim-models/Pipelines/Gait2354_Simbody");
  Model scaled = read_model(test::data("opensim-models/Models/Gait2354_Simbody/gait2354_simbody.osim"));
  add_marker_set(scaled, pipeline / "gait2354_Scale_MarkerSet.xml");
  apply_scale_set(scaled, read_scale_set(pipeline / "OutputReference/subject01_scaleSet_applied.xml"),
                  pipeline / "OutputReference/subject01_scaleSet_applied.xml");
  const Model oracle = read_model(pipeline / "OutputReference/subject01_scaledOnly.osim");
  ASSERT_EQ(scaled.dof(), oracle.dof());
  ASSERT_EQ(scaled.bodies.size(), oracle.bodies.size());
  const Motion motion = read_motion(oracle, pipeline / "OutputReference/subject01_walk1_ik.mot");
  std::vector<RigidTransform> xs(scaled.bodies.size()), xo(oracle.bodies.size());
  std::vector<Eigen::Vector3d> ps, po;
  double worst_body = 0.0, worst_point = 0.0, worst_marker = 0.0;
  std::size_t markers_compared = 0;
  for (std::size_t f = 0; f < motion.frames(); f += 10) {
    body_transforms(scaled, motion.frame(f), xs);
    body_transforms(oracle, motion.frame(f), xo);
    for (std::size_t b = 0; b < scaled.bodies.size(); ++b) {
      const int ob = oracle.body_index(scaled.bodies[b].name);
      ASSERT_GE(ob, 0);
      worst_body = std::max(worst_body, (xs[b].translation - xo[ob].translation).norm());
    }
    for (const auto& m : scaled.muscles) {
      const int om = oracle.muscle_index(m.name);
      ASSERT_GE(om, 0) << m.name;
      muscle_path_points(scaled, m, motion.frame(f), xs, ps);
      muscle_path_points(oracle, oracle.muscles[om], motion.frame(f), xo, po);
      ASSERT_EQ(ps.size(), po.size()) << m.name;
      for (std::size_t k = 0; k < ps.size(); ++k) worst_point = std::max(worst_point, (ps[k] - po[k]).norm());
    }
    for (const auto& mk : scaled.markers) {
      const int om = oracle.marker_index(mk.name);
      if (om < 0) continue;
      // scaledOnly is the Scale tool's output before marker placement: markers are scaled only.
      const auto& o = oracle.markers[om];
      const Eigen::Vector3d a = xs[mk.body].apply(mk.location), b = xo[o.body].apply(o.location);
      worst_marker = std::max(worst_marker, (a - b).norm());
      ++markers_compared;
    }
  }
  EXPECT_LE(worst_body, 5e-6);
  EXPECT_LE(worst_point, 5e-6);
  EXPECT_GT(markers_compared, 0u);
  EXPECT_LE(worst_marker, 5e-6);
}

// The same gait2392 model in the 3.x and 4.x layouts gives the same transforms.
TEST(KinematicsOracle, Gait2392Layouts3xAnd4xAgree) {
  const Model m3 = read_model(test::data("opensim-models/notebooks/resources/Tutorial 4/gait2392.osim"));
  const Model m4 = read_model(test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim"));
  EXPECT_FALSE(m3.layout_4x);
  EXPECT_TRUE(m4.layout_4x);
  ASSERT_EQ(m3.bodies.size(), m4.bodies.size());
  ASSERT_EQ(m3.dof(), m4.dof());
  EXPECT_EQ(m3.muscles.size(), m4.muscles.size());
  for (const char* name : {"normal.mot", "crouch1.mot", "crouch2.mot"}) {
    const auto file = test::data(std::string("opensim-models/Tutorials/Intro_to_Musculoskeletal_Modeling/") + name);
    const Motion q3 = read_motion(m3, file), q4 = read_motion(m4, file);
    std::vector<RigidTransform> x3(m3.bodies.size()), x4(m4.bodies.size());
    double worst = 0.0, worst_muscle = 0.0;
    for (std::size_t f = 0; f < q3.frames(); ++f) {
      body_transforms(m3, q3.frame(f), x3);
      body_transforms(m4, q4.frame(f), x4);
      for (std::size_t b = 0; b < m3.bodies.size(); ++b) {
        const int b4 = m4.body_index(m3.bodies[b].name);
        ASSERT_GE(b4, 0);
        worst = std::max(worst, (x3[b].translation - x4[b4].translation).norm());
        worst = std::max(worst, (x3[b].rotation - x4[b4].rotation).cwiseAbs().maxCoeff());
      }
      for (const auto& m : m3.muscles) {
        const int i4 = m4.muscle_index(m.name);
        ASSERT_GE(i4, 0);
        worst_muscle = std::max(worst_muscle, std::abs(muscle_length(m3, m, q3.frame(f), x3) -
                                                       muscle_length(m4, m4.muscles[i4], q4.frame(f), x4)));
      }
    }
    EXPECT_LE(worst, 1e-6) << name;
    EXPECT_LE(worst_muscle, 1e-5) << name;
  }
}

}  // namespace
}  // namespace osimskin::osim
