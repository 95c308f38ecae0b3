// Activations from every file in the shared data, matched to their models' muscles, and their
// resampling onto a motion's frames.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <set>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/muscle/activations.hpp"
#include "support/test_data.hpp"

namespace osimskin::muscle {
namespace {

struct ActivationCase {
  const char* name;
  const char* model;
  const char* file;
  std::size_t muscles_matched;
  bool excitations;
};

class EveryActivationFile : public ::testing::TestWithParam<ActivationCase> {};

TEST_P(EveryActivationFile, IsReadWithItsMusclesMatched) {
  const ActivationCase& c = GetParam();
  const osim::Model model = osim::read_model(test::data(c.model));
  const Activations a = read_activations(model, test::data(c.file));
  std::cout << c.name << ": " << a.source << ", " << a.matched_muscles.size() << " matched, "
            << a.missing_muscles.size() << " missing, " << a.unmatched_columns.size() << " unmatched columns"
            << (a.excitations ? " (excitations)" : "") << "\n";
  EXPECT_EQ(a.matched_muscles.size(), c.muscles_matched);
  EXPECT_EQ(a.excitations, c.excitations);
  EXPECT_EQ(a.matched_muscles.size() + a.missing_muscles.size(), model.muscles.size());
  ASSERT_EQ(a.values.rows(), static_cast<Eigen::Index>(a.time.size()));
  for (std::size_t m = 0; m < model.muscles.size(); ++m) {
    if (a.column_of[m] < 0) continue;
    const auto col = a.values.col(static_cast<Eigen::Index>(m));
    EXPECT_TRUE(col.allFinite()) << model.muscles[m].name;
    EXPECT_GE(col.minCoeff(), -0.01) << model.muscles[m].name;
    EXPECT_LE(col.maxCoeff(), 1.01) << model.muscles[m].name;
  }
}

const char* const kSO =
    "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/OutputReference/ResultsStaticOptimization/subject01_StaticOptimization_activation.sto";
const char* const kGait2392 =
    "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_simbody_adjusted_StaticOp.osim";

// Every activation file in the shared data (EveryActivationFileIsPaired checks the list is
// complete), with its model: the pairings of ../shared/data/README.md, and by content for the
// files it does not list (DoublePendulum_controls.sto is arm26's controls despite its name; the
// leg6dof9musc CMC states belong to the RRA-adjusted model CMC ran on).
const ActivationCase kCases[] = {
    ActivationCase{"gait2392_static_optimization", kGait2392, kSO, 92, false},
    ActivationCase{
        "gait2354_forward_states",
        "opensim-models/Pipelines/Gait2354_Simbody/OutputReference/subject01_simbody_adjusted.osim",
        "opensim-models/Pipelines/Gait2354_Simbody/OutputReference/ResultsForward/subject01_walk1_states.sto", 54,
        false},
    ActivationCase{
        "gait10dof18musc_cmc_states", "opensim-models/Tutorials/Working_with_Static_Optimization/subject01.osim",
        "opensim-models/Tutorials/Design_to_Reduce_Metabolic_Cost/CMC/ResultsCMC/walk_subject_states.sto", 18, false},
    ActivationCase{
        "gait10dof18musc_4x_states", "opensim-core/Applications/CMC/tests/resources/gait10dof18musc_subject01.osim",
        "opensim-core/Applications/CMC/tests/resources/gait10dof18musc_std_walk_subject_states_unix.sto", 18, false},
    ActivationCase{
        "arm26_static_optimization", "opensim-models/Models/Arm26/arm26.osim",
        "opensim-models/Tutorials/Computed_Muscle_Control/OutputReference/StaticOptimization/PhysiologicalResults/arm26_StaticOptimization_activation.sto",
        6, false},
    ActivationCase{
        "arm26_cmc_states", "opensim-models/Models/Arm26/arm26.osim",
        "opensim-models/Tutorials/Computed_Muscle_Control/OutputReference/ComputedMuscleControl/Results/arm26_states.sto",
        6, false},
    ActivationCase{
        "arm26_controls", "opensim-models/Models/Arm26/arm26.osim",
        "opensim-models/Tutorials/Computed_Muscle_Control/OutputReference/ComputedMuscleControl/Results/arm26_controls.sto",
        6, true},
    ActivationCase{"moco_solution", "opensim-core/OpenSim/Moco/Test/subject_walk_armless_18musc.osim",
                   "opensim-core/OpenSim/Moco/Test/std_testMocoInverse_subject_18musc_solution.sto", 18, false},
    ActivationCase{
        "arm26_forward_states", "opensim-models/Models/Arm26/arm26.osim",
        "opensim-models/Tutorials/Computed_Muscle_Control/OutputReference/ForwardDynamics/PhysiologicalResults/arm26_states.sto",
        6, false},
    ActivationCase{"arm26_controls_double_pendulum_name", "opensim-models/Models/Arm26/arm26.osim",
                   "opensim-core/Applications/Analyze/tests/resources/DoublePendulum_controls.sto", 6, true},
    ActivationCase{
        "leg6dof9musc_cmc_states",
        "opensim-models/Tutorials/Strength_of_Simulation/Stance/Reference/RRA/leg6dof9musc_RRA_adjusted.osim",
        "opensim-models/Tutorials/Strength_of_Simulation/Stance/Reference/CMC/leg6dof9musc_CMC_states.sto", 9, false}};

// Activation files whose model in the shared data has no muscles: Moco's running test adds its
// 18 muscles in code, so subject_20dof18musc_running.osim carries no ForceSet. Reading them is
// a clear error (checked in EveryActivationFileIsPaired).
const char* const kWithoutMuscleModel[][2] = {
    {"field-models/opensim-core-moco-test-running/running_solution_full_stride.sto",
     "field-models/opensim-core-moco-test-running/subject_20dof18musc_running.osim"}};

INSTANTIATE_TEST_SUITE_P(SharedData, EveryActivationFile, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<ActivationCase>& p) { return std::string(p.param.name); });

TEST(Activations, StaticOptimizationListsTheReserveActuatorsAsUnmatched) {
  const osim::Model model = osim::read_model(test::data(kGait2392));
  const Activations a = read_activations(model, test::data(kSO));
  EXPECT_TRUE(a.missing_muscles.empty());
  ASSERT_FALSE(a.unmatched_columns.empty());
  for (const auto& c : a.unmatched_columns) EXPECT_EQ(c.find("soleus"), std::string::npos) << c;
}

TEST(Activations, AFileForAnotherModelIsRefused) {
  const osim::Model arm = osim::read_model(test::data("opensim-models/Models/Arm26/arm26.osim"));
  try {
    read_activations(arm, test::data(kSO));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another model"), std::string::npos) << e.what();
  }
}

TEST(Activations, ResampledByTimeZeroOutsideClampedAndNaNZeroed) {
  const osim::Model model = osim::read_model(test::data(kGait2392));
  io::Table t = io::read_storage(test::data(kSO));
  const int soleus = model.muscle_index("soleus_r");
  const int col = t.column("soleus_r");
  ASSERT_GE(col, 0);
  t.values(0, col) = 1.7;                                       // out of range: clamped
  t.values(1, col) = std::numeric_limits<double>::quiet_NaN();  // NaN: zeroed
  const Activations a = activations_from_table(model, t);
  const double t0 = a.time.front(), t1 = a.time.back();
  const std::vector<double> times{t0 - 0.1, t0, 0.5 * (a.time[5] + a.time[6]), t1, t1 + 0.1};
  const ResampledActivations r = resample_activations(a, times);
  EXPECT_EQ(r.frames_outside, 2u);
  EXPECT_EQ(r.a(0, soleus), 0.0);  // before the file: zero, not the nearest value
  EXPECT_EQ(r.a(4, soleus), 0.0);
  EXPECT_EQ(r.a(1, soleus), 1.0);  // clamped
  EXPECT_NEAR(r.a(2, soleus), 0.5 * (t.values(5, col) + t.values(6, col)), 1e-12);
  EXPECT_NEAR(r.a(3, soleus), t.values(static_cast<Eigen::Index>(t.rows()) - 1, col), 1e-12);
  EXPECT_GE(r.clamped_values, 1u);
  const std::vector<double> between{0.5 * (a.time[0] + a.time[1])};
  EXPECT_GE(resample_activations(a, between).nan_values, 1u);
  EXPECT_EQ(resample_activations(a, between).a(0, soleus), 0.0);
  EXPECT_FALSE(r.warnings.empty());
  // Times that do not overlap at all are reported.
  const ResampledActivations none = resample_activations(a, {t1 + 1.0, t1 + 2.0});
  EXPECT_EQ(none.frames_outside, 2u);
  EXPECT_NE(none.warnings.front().find("do not overlap"), std::string::npos);
}

// Every activation-like file in the shared data (*activation*.sto, *states*.sto, *controls*.sto,
// Moco *solution*.sto) is in kCases, so a file added to the data must be paired with its model.
TEST(Activations, EveryActivationFileIsPaired) {
  const std::filesystem::path root = test::data_dir();
  std::set<std::string> listed;
  for (const auto& c : kCases) listed.insert(c.file);
  for (const auto& [file, model] : kWithoutMuscleModel) {
    listed.insert(file);
    try {
      read_activations(osim::read_model(test::data(model)), test::data(file));
      ADD_FAILURE() << file << ": expected an InputError (its model has no muscles)";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("no muscles"), std::string::npos) << e.what();
    }
  }
  std::vector<std::string> unpaired;
  std::size_t found = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (!e.is_regular_file() || e.path().extension() != ".sto") continue;
    const std::string name = e.path().filename().string();
    const bool kind = name.find("activation") != std::string::npos || name.find("states") != std::string::npos ||
                      name.find("controls") != std::string::npos || name.find("solution") != std::string::npos;
    if (!kind) continue;
    ++found;
    const std::string rel = std::filesystem::relative(e.path(), root).generic_string();
    if (!listed.count(rel)) unpaired.push_back(rel);
  }
  std::cout << found << " activation files in the shared data, " << listed.size() << " paired\n";
  EXPECT_EQ(found, listed.size());
  for (const auto& u : unpaired) ADD_FAILURE() << "not paired with a model in kCases: " << u;
}

TEST(Activations, AnArmFileForTheGaitModelIsRefusedNamingTheFile) {
  const osim::Model gait = osim::read_model(test::data(kGait2392));
  const auto file = test::data(
      "opensim-models/Tutorials/Computed_Muscle_Control/OutputReference/StaticOptimization/PhysiologicalResults/arm26_StaticOptimization_activation.sto");
  try {
    read_activations(gait, file);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    std::cout << e.what() << "\n";
    EXPECT_NE(std::string(e.what()).find("another model"), std::string::npos) << e.what();
    EXPECT_NE(e.file().find("arm26_StaticOptimization_activation.sto"), std::string::npos) << e.file();
  }
}

TEST(Activations, TimesOutsideTheMotionAreReportedWithBothRanges) {
  const osim::Model model = osim::read_model(test::data(kGait2392));
  const Activations a = read_activations(model, test::data(kSO));  // 0.5 .. 1.999 s
  const ResampledActivations none = resample_activations(a, {3.0, 3.5, 4.0});
  ASSERT_FALSE(none.warnings.empty());
  std::cout << none.warnings.front() << "\n";
  EXPECT_NE(none.warnings.front().find("do not overlap"), std::string::npos);
  EXPECT_NE(none.warnings.front().find("0.500 .. 1.999 s"), std::string::npos) << none.warnings.front();
  EXPECT_NE(none.warnings.front().find("3.000 .. 4.000 s"), std::string::npos) << none.warnings.front();
  EXPECT_EQ(none.a.cwiseAbs().maxCoeff(), 0.0);
  const ResampledActivations some = resample_activations(a, {0.0, 1.0, 2.5});
  ASSERT_FALSE(some.warnings.empty());
  std::cout << some.warnings.front() << "\n";
  EXPECT_NE(some.warnings.front().find("2 of 3 motion frame(s) (0.000 .. 2.500 s)"), std::string::npos)
      << some.warnings.front();
}

}  // namespace
}  // namespace osimskin::muscle
