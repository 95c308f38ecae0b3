// End-to-end tests of the osimskin command line on real data: exit codes, JSON summaries, output
// files against OpenSim's reference outputs, and bad input.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "osimskin/io/storage.hpp"
#include "osimskin/render/image_writer.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

using test::data;
using test::run_cli;

TEST(Cli, InfoModelJsonHasEveryArrayWithNames) {
  const auto r =
      run_cli("--json info '" + data("opensim-models/Models/Gait2392_Simbody/subject01.osim").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["version"], 40000);
  for (const char* key : {"bodies", "joints", "coordinates", "markers", "muscles", "wrap_objects"}) {
    ASSERT_TRUE(j[key].is_array()) << key;
    for (const auto& e : j[key]) EXPECT_TRUE(e["name"].is_string()) << key;
  }
  EXPECT_EQ(j["bodies"].size(), 13u);
  EXPECT_EQ(j["coordinates"].size(), 23u);
  EXPECT_EQ(j["muscles"].size(), 92u);
  EXPECT_EQ(j["joints"][1]["type"], "CustomJoint");
  EXPECT_EQ(j["missing_geometry"].size(), 0u) << j["missing_geometry"].dump();
}

TEST(Cli, InfoMotionReportsRowsColumnsTimesAndUnits) {
  const auto r = run_cli(
      "--json info '" +
      data("opensim-models/Pipelines/Gait2392_Simbody/OutputReference/ResultsForward/subject01_walk1_Kinematics_q.sto")
          .string() +
      "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rows"], 175);
  EXPECT_EQ(j["columns"].size(), 23u);
  EXPECT_EQ(j["columns"][0], "pelvis_tx");
  EXPECT_NEAR(j["time_start"].get<double>(), 0.8, 1e-9);
  EXPECT_NEAR(j["time_end"].get<double>(), 1.18, 1e-9);
  EXPECT_TRUE(j["in_degrees"].get<bool>());  // the header says no; the values say degrees
}

// A Moco solution and CMC states hold speeds beyond a full turn per second; info, which has no
// model, and kinematics, which has one, both read them as the radians their headers say.
TEST(Cli, InfoCallsMocoSolutionsAndCmcStatesWhatKinematicsReadsThemAs) {
  const std::pair<const char*, const char*> pairs[] = {
      {"field-models/opensim-core-moco-test-running/running_solution_full_stride.sto",
       "field-models/opensim-core-moco-test-running/subject_20dof18musc_running.osim"},
      {"opensim-models/Tutorials/Design_to_Reduce_Metabolic_Cost/CMC/ResultsCMC/walk_subject_states.sto",
       "opensim-models/Tutorials/Working_with_Static_Optimization/subject01.osim"},
  };
  for (const auto& [motion, model] : pairs) {
    const auto info = run_cli("--json info '" + data(motion).string() + "'");
    ASSERT_EQ(info.exit_code, 0) << info.err;
    const auto kin = run_cli("--json kinematics '" + data(model).string() + "' '" + data(motion).string() + "'");
    ASSERT_EQ(kin.exit_code, 0) << kin.err;
    const auto i = nlohmann::json::parse(info.out), k = nlohmann::json::parse(kin.out);
    EXPECT_FALSE(i["in_degrees"].get<bool>()) << motion << ": " << i["units_decision"];
    EXPECT_FALSE(k["in_degrees"].get<bool>()) << motion << ": " << k["units_decision"];
  }
}

// Geometry the model hides (OpenCap's phantom scapula blocks) is listed as hidden, not missing.
TEST(Cli, InfoModelListsHiddenGeometry) {
  const auto r = run_cli(
      "--json info '" +
      data("field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["hidden_geometry"].size(), 2u) << j["hidden_geometry"].dump();
  for (const auto& h : j["hidden_geometry"]) EXPECT_EQ(h["mesh_file"], "block.vtp");
  for (const auto& m : j["missing_geometry"]) EXPECT_NE(m["mesh_file"], "block.vtp");
  for (const auto& b : j["bodies"]) {
    for (const auto& geo : b["geometry"]) {
      EXPECT_EQ(geo["visible"].get<bool>(), b["name"].get<std::string>().find("scapulaPhantom") == std::string::npos)
          << b["name"];
    }
  }
}

TEST(Cli, InfoTrcReportsFramesMarkersUnitsRate) {
  const auto r =
      run_cli("--json info '" + data("opensim-models/Pipelines/Gait2354_Simbody/subject01_walk1.trc").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["frames"].get<int>(), 100);
  EXPECT_GT(j["markers"].size(), 10u);
  EXPECT_EQ(j["units"], "mm");
  EXPECT_NEAR(j["rate_hz"].get<double>(), 60.0, 1e-9);
}

TEST(Cli, KinematicsBodiesFileMatchesOpenSimBodyKinematics) {
  const auto dir = data("opensim-models/Pipelines/Gait2354_Simbody/OutputReference");
  const auto out = test::scratch_dir("cli-kinematics") / "bodies.sto";
  const auto r =
      run_cli("--json kinematics '" + (dir / "subject01_simbody_adjusted.osim").string() + "' '" +
              (dir / "ResultsForward/subject01_walk1_Kinematics_q.sto").string() + "' --bodies '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 29);
  const io::Table ours = io::read_storage(out);
  const io::Table oracle = io::read_storage(dir / "ResultsForward/subject01_walk1_BodyKinematics_pos_global.sto");
  ASSERT_EQ(ours.rows(), oracle.rows());
  double worst = 0.0;
  for (const char* body : {"pelvis", "femur_r", "tibia_l", "calcn_r", "toes_l"}) {
    for (const char* s : {"_X", "_Y", "_Z"}) {
      const int a = ours.column(std::string(body) + s), b = oracle.column(std::string(body) + s);
      ASSERT_GE(a, 0);
      ASSERT_GE(b, 0);
      worst = std::max(worst, (ours.values.col(a) - oracle.values.col(b)).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LE(worst, 1e-6);  // positions within 1e-6 m (torso excluded: see the oracle's notes)
}

TEST(Cli, MusclesLengthsFileMatchesOpenSim) {
  const auto out = test::scratch_dir("cli-muscles") / "lengths.sto";
  const auto r = run_cli("muscles '" + data("opensim-core/OpenSim/Moco/Test/walk_gait1018_subject01.osim").string() +
                         "' '" + data("opensim-core/OpenSim/Moco/Test/walk_gait1018_state_reference.mot").string() +
                         "' --lengths '" + out.string() + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << "--quiet printed: " << r.out;
  const io::Table ours = io::read_storage(out);
  const io::Table oracle = io::read_storage(
      data("opensim-core/OpenSim/Tests/Wrapping/std_testGeometryPathWrapping_walk_gait1018_muscle_lengths.sto"));
  ASSERT_EQ(ours.rows(), oracle.rows());
  double worst = 0.0;
  for (std::size_t c = 0; c < oracle.labels.size(); ++c) {
    const std::string name = oracle.labels[c].substr(10, oracle.labels[c].find('|') - 10);
    const int k = ours.column(name);
    ASSERT_GE(k, 0) << name;
    worst =
        std::max(worst, (ours.values.col(k) - oracle.values.col(static_cast<Eigen::Index>(c))).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(worst, 1e-6);
}

TEST(Cli, DemoWritesItsOutputs) {
  const auto dir = test::scratch_dir("cli-demo");
  const auto r = run_cli("--json demo -o '" + dir.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 1500);
  EXPECT_EQ(io::read_storage(dir / "demo_BodyKinematics_pos.sto").rows(), 1500u);
  EXPECT_EQ(io::read_storage(dir / "demo_muscle_lengths.sto").labels.size(), 92u);
  for (const char* skin : {"demo_skin_stance.obj", "demo_skin_swing.obj"}) {
    ASSERT_TRUE(std::filesystem::exists(dir / skin)) << skin;
    EXPECT_GT(std::filesystem::file_size(dir / skin), 500000u) << skin;  // 13 380 vertices, 26 756 triangles
  }
  EXPECT_TRUE(j["outputs"]["fit"].is_string());
  // The pictures: the side-by-side MP4 (the whole walk at 30 fps), the GIF,
  // the glTF and the page, and front+side PNGs in which the right calf is lit at push-off and
  // not in swing (pixels well redder than the skin, in the side view, left of the legend).
  const auto& pictures = j["outputs"]["pictures"];
  EXPECT_EQ(pictures["mp4"]["frames"], 45);  // 0.5 .. 1.999 s
  EXPECT_EQ(pictures["mp4"]["layout"], "side-by-side");
  for (const char* file : {"demo_side_by_side.mp4", "demo_walk.gif", "demo_walk.glb", "demo_walk.html"}) {
    EXPECT_GT(std::filesystem::file_size(dir / file), 100000u) << file;
  }
  int lit[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const render::Image image =
        render::read_png(dir / (k == 0 ? "demo_front_side_stance.png" : "demo_front_side_swing.png"));
    ASSERT_EQ(image.width, 1280);
    for (int y = 0; y < image.height; ++y) {
      for (int x = image.width / 2; x < 1100; ++x) lit[k] += image.at(x, y)[0] - image.at(x, y)[2] > 110;
    }
  }
  EXPECT_GT(lit[0], 1000);
  EXPECT_LT(lit[1], 300);
}

TEST(Cli, BadInputExitsTwoWithTheFileAndLine) {
  const auto dir = test::scratch_dir("cli-bad");
  { std::ofstream(dir / "broken.osim") << "<OpenSimDocument Version=\"40000\">\n<Model name=\"x\">\n<BodySet>\n"; }
  auto r = run_cli("info '" + (dir / "broken.osim").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("broken.osim:"), std::string::npos) << r.err;
  r = run_cli("info '" + (dir / "missing.osim").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing.osim"), std::string::npos) << r.err;
  r = run_cli("info '" + (dir / "x.docx").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  r = run_cli("frobnicate");
  EXPECT_EQ(r.exit_code, 2);
  // A motion for another model: no column matches.
  r = run_cli("kinematics '" + data("opensim-models/Models/Arm26/arm26.osim").string() + "' '" +
              data("opensim-models/Tutorials/Intro_to_Musculoskeletal_Modeling/normal.mot").string() + "' --bodies '" +
              (dir / "b.sto").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no column names a coordinate"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "b.sto"));
  // An output folder that does not exist: exit 2, nothing written.
  r = run_cli("kinematics '" + data("opensim-models/Models/Gait2392_Simbody/subject01.osim").string() + "' '" +
              data("opensim-models/Tutorials/Intro_to_Musculoskeletal_Modeling/normal.mot").string() + "' --bodies '" +
              (dir / "no/such/folder/b.sto").string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("no/such/folder"), std::string::npos) << r.err;
  // A missing data folder is a clear error.
  r = run_cli("--data '" + (dir / "nodata").string() + "' demo -o '" + dir.string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nodata"), std::string::npos) << r.err;
}

// A bad value that the library reads is reported with the option that carried it: the library
// names the value ("muscle list", "data folder"), the command line names the option.
TEST(Cli, ABadValueIsReportedWithItsOption) {
  const auto dir = test::scratch_dir("cli-option-values");
  const std::string model = "'" + data("opensim-models/Models/Gait2392_Simbody/subject01.osim").string() + "'";
  const std::string motion =
      "'" + data("opensim-models/Tutorials/Intro_to_Musculoskeletal_Modeling/normal.mot").string() + "'";
  auto r = run_cli("export " + model + " " + motion + " --muscles nosuchmuscle -o '" + (dir / "a.gltf").string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--muscles: no muscle of model"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'nosuchmuscle'"), std::string::npos) << r.err;
  r = run_cli("--data '" + (dir / "nodata").string() + "' fit " + model + " -o '" + (dir / "a.fit").string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("nodata: --data: not a folder"), std::string::npos) << r.err;
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

// Every model, motion and marker file in the shared data goes through `info`: it loads (0) or is
// refused with a message (2); nothing crashes.
TEST(Cli, InfoOnEveryFileInTheSharedDataLoadsOrRefuses) {
  std::size_t files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(test::data_dir())) {
    const auto ext = e.path().extension().string();
    if (ext != ".osim" && ext != ".mot" && ext != ".sto" && ext != ".trc") continue;
    ++files;
    const auto r = run_cli("-q info '" + e.path().string() + "'");
    EXPECT_TRUE(r.exit_code == 0 || (r.exit_code == 2 && !r.err.empty()))
        << e.path() << " exit " << r.exit_code << ": " << r.err;
  }
  EXPECT_GT(files, 80u);
}

}  // namespace
}  // namespace osimskin
