// How a motion table is read against a model: the degrees-or-radians decision that `info` and
// every reader share, and the dependent coordinates that follow their couplers.
#include "osimskin/osim/motion.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "osimskin/io/storage.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "support/test_data.hpp"

namespace osimskin::osim {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

struct Pairing {
  const char* motion;
  const char* model;
  bool in_degrees;
};

// Moco solutions, CMC and forward states (speeds above a full turn per second, activations,
// fibre lengths, multipliers), and two degree files, one whose header says radians: what
// `kinematics` reads with the model is what `info` says without one.
TEST(AngleUnits, InfoWithoutAModelDecidesAsKinematicsWithTheModel) {
  const Pairing pairings[] = {
      {"field-models/opensim-core-moco-test-running/running_solution_full_stride.sto",
       "field-models/opensim-core-moco-test-running/subject_20dof18musc_running.osim", false},
      {"opensim-core/OpenSim/Moco/Test/std_testMocoInverse_subject_18musc_solution.sto",
       "opensim-core/OpenSim/Moco/Test/subject_walk_armless_18musc.osim", false},
      {"field-models/opensim-core-moco-example2DWalking/referenceCoordinates.sto",
       "field-models/opensim-core-moco-example2DWalking/2D_gait.osim", false},
      {"opensim-models/Tutorials/Design_to_Reduce_Metabolic_Cost/CMC/ResultsCMC/walk_subject_states.sto",
       "opensim-models/Tutorials/Working_with_Static_Optimization/subject01.osim", false},
      {"opensim-core/Applications/CMC/tests/resources/gait10dof18musc_std_walk_subject_states_unix.sto",
       "opensim-core/Applications/CMC/tests/resources/gait10dof18musc_subject01.osim", false},
      {"opensim-models/Tutorials/Computed_Muscle_Control/OutputReference/ComputedMuscleControl/Results/arm26_states.sto",
       "opensim-models/Models/Arm26/arm26.osim", false},
      {"opensim-models/Pipelines/Gait2354_Simbody/OutputReference/ResultsForward/subject01_walk1_states.sto",
       "opensim-models/Pipelines/Gait2354_Simbody/OutputReference/subject01_simbody_adjusted.osim", false},
      {"opensim-models/Pipelines/Gait2392_Simbody/OutputReference/ResultsForward/subject01_walk1_Kinematics_q.sto",
       "opensim-models/Pipelines/Gait2392_Simbody/OutputReference/subject01_simbody_adjusted.osim", true},
      {"field-models/opencap-processing/walk.mot",
       "field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim", true},
  };
  for (const auto& p : pairings) {
    const Model model = read_model(test::data(p.model));
    const io::Table table = io::read_storage(test::data(p.motion));
    const UnitsDecision with_model = decide_angle_units(table, &model);
    const UnitsDecision without = decide_angle_units(table, nullptr);
    EXPECT_EQ(with_model.in_degrees, p.in_degrees) << p.motion << ": " << with_model.reason;
    EXPECT_EQ(without.in_degrees, p.in_degrees) << p.motion << ": " << without.reason;
    EXPECT_EQ(motion_from_table(model, table).in_degrees, p.in_degrees) << p.motion;
  }
}

// A Moco solution of the Rajagopal-type walk (inDegrees=no, /jointset/.../value labels) whose
// coupled column knee_angle_l_beta was written in degrees (up to 72.5): a dependent coordinate
// is no evidence, so the file is radians, and the coupler gives knee_angle_l_beta its value.
TEST(AngleUnits, ACoupledColumnInDegreesDoesNotMakeAMocoSolutionDegrees) {
  const Model model = read_model(test::data("opensim-core/OpenSim/Moco/Test/subject_walk_armless_18musc.osim"));
  io::Table table =
      io::read_storage(test::data("opensim-core/OpenSim/Moco/Test/std_testMocoInverse_subject_18musc_solution.sto"));
  ASSERT_EQ(table.header_in_degrees, std::optional<bool>(false));
  const int beta = table.column("/jointset/patellofemoral_l/knee_angle_l_beta/value");
  ASSERT_GE(beta, 0);
  table.values.col(beta) *= kRadToDeg;
  ASSERT_GT(table.values.col(beta).maxCoeff(), 72.0);

  EXPECT_FALSE(decide_angle_units(table, &model).in_degrees) << decide_angle_units(table, &model).reason;
  EXPECT_FALSE(decide_angle_units(table, nullptr).in_degrees) << decide_angle_units(table, nullptr).reason;
  const Motion motion = motion_from_table(model, table);
  EXPECT_FALSE(motion.in_degrees);
  const int knee = model.coordinate_index("knee_angle_l"), dependent = model.coordinate_index("knee_angle_l_beta");
  const auto& coupler =
      model.couplers[static_cast<std::size_t>(model.coordinates[static_cast<std::size_t>(dependent)].coupler)];
  double worst = 0.0;
  for (std::size_t f = 0; f < motion.frames(); ++f) {
    const double expected = coupler.scale_factor * coupler.function->value(motion.frame(f)[knee]);
    worst = std::max(worst, std::abs(motion.frame(f)[dependent] - expected));
  }
  EXPECT_LE(worst, 1e-12);
  ASSERT_EQ(motion.warnings.size(), 1u);
  EXPECT_NE(motion.warnings[0].find("knee_angle_l_beta"), std::string::npos) << motion.warnings[0];
}

// Speeds are no evidence either: a table of small angles whose speed columns reach 12 rad/s.
TEST(AngleUnits, SpeedsForcesAndActivationsAreNoEvidence) {
  const io::Table table = io::parse_storage(
      "states\nversion=1\ninDegrees=no\nendheader\n"
      "time\thip_flexion_r\thip_flexion_r_u\t/jointset/hip_r/hip_flexion_r/speed\tsoleus_r.fiber_length\t"
      "ground_force_vy\tlambda_cid3_p0\t/forceset/soleus_r/activation\n"
      "0\t0.5\t12\t12\t0.05\t700\t9\t0.2\n"
      "0.01\t0.6\t-12\t-12\t0.05\t710\t9\t0.3\n",
      "speeds.sto");
  const UnitsDecision d = decide_angle_units(table, nullptr);
  EXPECT_FALSE(d.in_degrees) << d.reason;
  EXPECT_NE(d.reason.find("hip_flexion_r 0.6"), std::string::npos) << d.reason;
  // ... while one angle beyond a full turn makes the header's "no" wrong.
  const io::Table degrees =
      io::parse_storage("q\ninDegrees=no\nendheader\ntime\thip_flexion_r\n0\t0.5\n0.01\t35\n", "deg.sto");
  EXPECT_TRUE(decide_angle_units(degrees, nullptr).in_degrees);
  // OpenSim's Storage reads a .mot file that has neither a version nor an inDegrees line as
  // degrees, however small its angles; a .sto file so written is radians.
  const std::string small = "q\nnRows=2\nnColumns=2\nendheader\ntime\thip_flexion_r\n0\t0.5\n0.01\t0.6\n";
  EXPECT_TRUE(decide_angle_units(io::parse_storage(small, "simm.mot"), nullptr).in_degrees);
  EXPECT_FALSE(decide_angle_units(io::parse_storage(small, "simm.sto"), nullptr).in_degrees);
  EXPECT_FALSE(decide_angle_units(io::parse_storage("version=1\n" + small, "v1.mot"), nullptr).in_degrees);
  // The user's word stands over everything.
  EXPECT_FALSE(decide_angle_units(degrees, nullptr, AngleUnits::radians).in_degrees);
  EXPECT_TRUE(decide_angle_units(table, nullptr, AngleUnits::degrees).in_degrees);
}

// OpenSim converts only coordinates whose MotionType is Rotational: the patella's
// knee_angle_r_beta (moved by splines, no slope-1 axis) is Coupled there, so a degree file
// holds it in radians and it is read as written.
TEST(AngleUnits, CoordinatesOpenSimCallsCoupledAreReadAsWritten) {
  const Model model = read_model(
      test::data("field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim"));
  EXPECT_FALSE(model.coordinates[static_cast<std::size_t>(model.coordinate_index("knee_angle_r_beta"))].motion_type ==
               MotionType::rotational);
  EXPECT_TRUE(model.coordinates[static_cast<std::size_t>(model.coordinate_index("knee_angle_r"))].motion_type ==
              MotionType::rotational);
  EXPECT_TRUE(model.coordinates[static_cast<std::size_t>(model.coordinate_index("hip_flexion_r"))].motion_type ==
              MotionType::rotational);
}

}  // namespace
}  // namespace osimskin::osim
