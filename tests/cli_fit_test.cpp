// End-to-end tests of `osimskin fit` and `osimskin export` on real data.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

using test::count_lines_starting;
using test::data;
using test::run_cli;

const std::string kModel =
    "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_simbody_adjusted_StaticOp.osim";
const std::string kMotion = "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_walk1_Kinematics.sto";

TEST(CliFit, FitWritesTheBodyAndAReportWithTheRequiredFields) {
  const auto dir = test::scratch_dir("cli-fit");
  const auto r =
      run_cli("--json fit '" + data(kModel).string() + "' -o '" + (dir / "body.fit").string() + "' --report '" +
              (dir / "report.json").string() + "' --obj '" + (dir / "rest.obj").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir / "report.json");
  const auto j = nlohmann::json::parse(in);
  for (const char* key : {"rmse_m", "max_m", "skin_distance_min_m", "skin_distance_max_m"}) {
    EXPECT_TRUE(j["markers"][key].is_number()) << key;
  }
  EXPECT_TRUE(j["joint_centers"].is_array());
  EXPECT_TRUE(j["joint_centers"][0]["name"].is_string());
  EXPECT_TRUE(j["joint_centers"][0]["distance_m"].is_number());
  EXPECT_TRUE(j["height_m"].is_number());
  EXPECT_TRUE(j["skeleton_height_m"].is_number());
  EXPECT_TRUE(j["shape"].is_object());
  EXPECT_TRUE(j["scales"].is_object());
  EXPECT_EQ(j["body_map"]["femur_r"]["role"], "femur");
  EXPECT_EQ(count_lines_starting(dir / "rest.obj", "o marker:"), 39u);
  EXPECT_GT(std::filesystem::file_size(dir / "body.fit"), 100000u);
}

TEST(CliFit, ExportWritesOneFrameOfSkinAndBones) {
  const auto dir = test::scratch_dir("cli-export");
  ASSERT_EQ(run_cli("-q fit '" + data(kModel).string() + "' -o '" + (dir / "body.fit").string() + "'").exit_code, 0);
  for (const char* method : {"lbs", "dqs", "scape"}) {
    const auto skin = dir / (std::string(method) + ".obj");
    const auto r = run_cli("--json export '" + data(kModel).string() + "' '" + data(kMotion).string() + "' --fit '" +
                           (dir / "body.fit").string() + "' --frame 700 --deform " + method + " -o '" + skin.string() +
                           "' --bones '" + (dir / "bones.obj").string() + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(count_lines_starting(skin, "v "), 13380u) << method;
    EXPECT_EQ(count_lines_starting(skin, "f "), 26756u) << method;
    EXPECT_GT(count_lines_starting(dir / "bones.obj", "o "), 10u);
  }
}

TEST(CliFit, BadInputIsRefusedWithExitTwo) {
  const auto dir = test::scratch_dir("cli-fit-bad");
  auto r = run_cli("fit '" + data("opensim-models/Models/Arm26/arm26.osim").string() + "' -o '" +
                   (dir / "a.fit").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("pelvis or a trunk"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "a.fit"));
  ASSERT_EQ(run_cli("-q fit '" + data(kModel).string() + "' -o '" + (dir / "body.fit").string() + "'").exit_code, 0);
  r = run_cli("export '" + data(kModel).string() + "' '" + data(kMotion).string() + "' --fit '" +
              (dir / "body.fit").string() + "' --frame 99999 -o '" + (dir / "s.obj").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("outside the motion"), std::string::npos) << r.err;
  r = run_cli("export '" + data(kModel).string() + "' '" + data(kMotion).string() + "' --fit '" +
              (dir / "body.fit").string() + "' -o '" + (dir / "missing/s.obj").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  // A fit made for another model is refused.
  r = run_cli("export '" + data("opensim-models/Models/Rajagopal/Rajagopal2016.osim").string() + "' '" +
              data(kMotion).string() + "' --fit '" + (dir / "body.fit").string() + "' -o '" + (dir / "s.obj").string() +
              "'");
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace osimskin

namespace osimskin {
namespace {

TEST(CliQuality, ReportsEveryMeasureForEveryMethod) {
  const auto dir = test::scratch_dir("cli-quality");
  ASSERT_EQ(
      test::run_cli("-q fit '" + test::data(kModel).string() + "' -o '" + (dir / "body.fit").string() + "'").exit_code,
      0);
  const auto r =
      test::run_cli("--json quality '" + test::data(kModel).string() + "' '" + test::data(kMotion).string() +
                    "' --fit '" + (dir / "body.fit").string() + "' --every 300 -o '" + (dir / "q.json").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key :
       {"volume_change_max", "bone_containment_min", "self_intersections_max", "foot_sole_error_max_m"}) {
    EXPECT_TRUE(j[key].is_number()) << key;
  }
  EXPECT_EQ(j["per_frame"].size(), 5u);  // frames 0, 300, ..., 1200
  for (const char* method : {"lbs", "dqs", "scape"}) {
    const auto& s = j["summary"][method];
    EXPECT_LT(s["volume_change_max"].get<double>(), 0.05) << method;
    EXPECT_GT(s["bone_containment_min"].get<double>(), 0.5) << method;  // the femurs and pelvis at least
  }
  // LBS is its own reference for the sole height.
  EXPECT_EQ(j["summary"]["lbs"]["foot_sole_error_max_m"].get<double>(), 0.0);
}

}  // namespace
}  // namespace osimskin

namespace osimskin {
namespace {

TEST(CliMuscles, ActivationsAreMatchedAndLinedUpWithTheMotion) {
  const std::string so =
      "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/OutputReference/ResultsStaticOptimization/"
      "subject01_StaticOptimization_activation.sto";
  auto r = test::run_cli("--json muscles '" + test::data(kModel).string() + "' '" + test::data(kMotion).string() +
                         "' --activations '" + test::data(so).string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["matched_muscles"].size(), 92u);
  EXPECT_EQ(j["motion_frames"], 1500);
  EXPECT_TRUE(j["frames_outside"].is_number());
  r = test::run_cli("muscles '" + test::data("opensim-models/Models/Arm26/arm26.osim").string() + "' --activations '" +
                    test::data(so).string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("another model"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace osimskin

namespace osimskin {
namespace {

TEST(CliMuscles, AreasAreWrittenForEveryMuscle) {
  const auto dir = test::scratch_dir("cli-areas");
  ASSERT_EQ(
      test::run_cli("-q fit '" + test::data(kModel).string() + "' -o '" + (dir / "body.fit").string() + "'").exit_code,
      0);
  const auto r = test::run_cli("muscles '" + test::data(kModel).string() + "' --fit '" + (dir / "body.fit").string() +
                               "' --areas '" + (dir / "areas.json").string() + "' --falloff");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir / "areas.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j["muscles"].size(), 92u);
  const auto& first = j["muscles"][0];
  EXPECT_TRUE(first["name"].is_string());
  EXPECT_TRUE(first["vertices"].is_array());
  EXPECT_TRUE(first["bodies"].is_array());
  EXPECT_EQ(first["weights"].size(), first["vertices"].size());
}

}  // namespace
}  // namespace osimskin
