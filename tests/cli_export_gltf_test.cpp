// End-to-end tests of `osimskin export` to glTF 2.0 (.glb, .gltf) and the web page (.html), on
// the gait2392 walk with its Static Optimization activations. The Khronos validator and the
// browser checks run in web/test (scripts/web-test.sh).
#include <cstdlib>
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "osimskin/osim/model.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

using test::data;
using test::run_cli;

const std::string kModel =
    "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_simbody_adjusted_StaticOp.osim";
const std::string kMotion = "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_walk1_Kinematics.sto";
const std::string kActivations =
    "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/OutputReference/ResultsStaticOptimization/"
    "subject01_StaticOptimization_activation.sto";

std::uint32_t u32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

// The JSON chunk of a .glb, after checking the container is whole and consistent.
nlohmann::json glb_json(const std::filesystem::path& file) {
  const std::string b = test::slurp(file);
  EXPECT_GE(b.size(), 28u);
  EXPECT_EQ(u32(b, 0), 0x46546C67u);  // "glTF"
  EXPECT_EQ(u32(b, 4), 2u);
  EXPECT_EQ(u32(b, 8), b.size());  // written whole
  const std::uint32_t json_len = u32(b, 12);
  EXPECT_EQ(u32(b, 16), 0x4E4F534Au);  // "JSON"
  EXPECT_EQ(json_len % 4, 0u);
  const std::uint32_t bin_len = u32(b, 20 + json_len);
  EXPECT_EQ(u32(b, 24 + json_len), 0x004E4942u);  // "BIN"
  EXPECT_EQ(28 + json_len + bin_len, b.size());
  auto j = nlohmann::json::parse(b.substr(20, json_len));
  EXPECT_EQ(j["buffers"][0]["byteLength"].get<std::size_t>(), bin_len);
  return j;
}

double animation_duration(const nlohmann::json& j) {
  double d = 0;
  for (const auto& s : j["animations"][0]["samplers"])
    d = std::max(d, j["accessors"][s["input"].get<std::size_t>()]["max"][0].get<double>());
  return d;
}

class CliExportGltf : public ::testing::Test {
 protected:
  // A folder and a fit per test: CTest runs each test in its own process, in parallel, so a
  // folder shared by the suite would be emptied under another test's feet.
  void SetUp() override {
    dir_ = test::scratch_dir(std::string("cli-export-gltf-") +
                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const auto r = run_cli("-q fit '" + data(kModel).string() + "' -o '" + (dir_ / "body.fit").string() + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static std::string common() {
    return "export '" + data(kModel).string() + "' '" + data(kMotion).string() + "' --fit '" +
           (dir_ / "body.fit").string() + "' ";
  }
  static std::filesystem::path dir_;
};
std::filesystem::path CliExportGltf::dir_;

TEST_F(CliExportGltf, SkinnedGlbHasOneJointPerBodyAndTheMotionsDuration) {
  const osim::Model model = osim::read_model(data(kModel));
  const auto out = dir_ / "skinned.glb";
  const auto r = run_cli("--json " + common() + "--activations '" + data(kActivations).string() +
                         "' --bones --muscle-lines -o '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["form"], "skinned");
  EXPECT_EQ(summary["bytes"].get<std::size_t>(), std::filesystem::file_size(out));
  const auto j = glb_json(out);
  ASSERT_EQ(j["skins"].size(), 1u);
  EXPECT_EQ(j["skins"][0]["joints"].size(), model.bodies.size());
  for (std::size_t b = 0; b < model.bodies.size(); ++b) EXPECT_EQ(j["nodes"][b]["name"], model.bodies[b].name);
  EXPECT_NEAR(animation_duration(j), 1.999 - 0.5, 1e-6);
  EXPECT_NEAR(j["scenes"][0]["extras"]["osimskin"]["timeOffset"].get<double>(), 0.5, 1e-9);
  // 30 fps over 1.499 s: 45 intervals and the last sample at the end.
  EXPECT_EQ(summary["samples"], 46);
  const auto& ext = j["extensions"]["OSIMSKIN_muscle_activity"];
  EXPECT_EQ(ext["muscles"].size(), model.muscles.size());
  EXPECT_EQ(j["accessors"][ext["activations"].get<std::size_t>()]["count"].get<std::size_t>(),
            46 * model.muscles.size());
  EXPECT_EQ(j["accessors"][ext["influence"]["offsets"].get<std::size_t>()]["count"], 13380 + 1);
  EXPECT_EQ(j["accessors"][ext["colour"]["ramp"].get<std::size_t>()]["count"], 256);
  EXPECT_GT(j["scenes"][0]["extras"]["osimskin"]["boneNodes"].size(), 10u);
  EXPECT_TRUE(j["scenes"][0]["extras"]["osimskin"]["muscleLinesNode"].is_number());
  // The portable fallback: one COLOR_0 target per sample on the skin.
  const auto& prim =
      j["meshes"][j["nodes"][ext["node"].get<std::size_t>()]["mesh"].get<std::size_t>()]["primitives"][0];
  EXPECT_EQ(prim["targets"].size(), 46u);
  EXPECT_TRUE(prim["attributes"].contains("JOINTS_0"));
}

TEST_F(CliExportGltf, BakedGlbIsQuantizedMeshoptAndSmall) {
  const auto out = dir_ / "baked.glb";
  const auto r = run_cli("--json " + common() + "--gltf baked --deform scape --activations '" +
                         data(kActivations).string() + "' --fps 60 -o '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = glb_json(out);
  const auto req = j["extensionsRequired"];
  EXPECT_NE(std::find(req.begin(), req.end(), "KHR_mesh_quantization"), req.end());
  EXPECT_NE(std::find(req.begin(), req.end(), "EXT_meshopt_compression"), req.end());
  const auto& info = j["scenes"][0]["extras"]["osimskin"];
  EXPECT_EQ(info["form"], "baked");
  EXPECT_NE(info["deform"].get<std::string>().find("scape"), std::string::npos);
  const auto& mesh = j["meshes"][j["nodes"][info["skinNode"].get<std::size_t>()]["mesh"].get<std::size_t>()];
  EXPECT_EQ(mesh["primitives"][0]["targets"].size(), info["samples"].get<std::size_t>());
  EXPECT_NEAR(animation_duration(j), 1.499, 1e-6);
  EXPECT_LT(std::filesystem::file_size(out), 10'000'000u);
}

TEST_F(CliExportGltf, FramesRangeAndMaxFramesLimitTheSamples) {
  const auto out = dir_ / "part.gltf";
  const auto r =
      run_cli("--json " + common() + "--gltf baked --frames 300:800 --max-frames 20 -o '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_LE(summary["samples"].get<int>(), 20);
  EXPECT_NEAR(summary["duration"].get<double>(), 0.5, 1e-9);
  std::ifstream in(out);
  const auto j = nlohmann::json::parse(in);  // a .gltf: JSON with the buffer as a data URI
  EXPECT_EQ(j["buffers"][0]["uri"].get<std::string>().rfind("data:application/octet-stream;base64,", 0), 0u);
  EXPECT_NEAR(j["scenes"][0]["extras"]["osimskin"]["timeOffset"].get<double>(), 0.8, 1e-9);
}

TEST_F(CliExportGltf, HtmlEmbedsTheGlbInTheTemplate) {
  const auto tmpl = dir_ / "template.html";
  {
    std::ofstream t(tmpl);
    t << "<title>@@OSIMSKIN_TITLE@@</title><script id=\"osimskin-glb\" type=\"application/octet-stream\">@@OSIMSKIN_GLB_BASE64@@</script>";
  }
  const auto out = dir_ / "page.html";
  const auto r = run_cli(common() + "--gltf skinned --title 'walk <1>' --page-template '" + tmpl.string() + "' -o '" +
                         out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string page = test::slurp(out);
  EXPECT_NE(page.find("<title>walk &lt;1&gt;</title>"), std::string::npos);
  EXPECT_NE(page.find(">Z2xURg"), std::string::npos);  // base64 of "glTF"
  EXPECT_EQ(page.find("@@OSIMSKIN"), std::string::npos);
}

TEST_F(CliExportGltf, BadInputExitsTwoWithAClearMessage) {
  auto r = run_cli(common() + "--gltf morphed -o '" + (dir_ / "x.glb").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("skinned or baked"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "x.glb"));

  ::setenv("OSIMSKIN_WEB_PAGE", (dir_ / "no-such-template.html").c_str(), 1);
  r = run_cli(common() + "-o '" + (dir_ / "x.html").string() + "'");
  ::unsetenv("OSIMSKIN_WEB_PAGE");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("not built"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "x.html"));

  r = run_cli(common() + "-o '" + (dir_ / "missing" / "x.glb").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("output folder does not exist"), std::string::npos) << r.err;

  r = run_cli(common() + "--frames 100:99999 -o '" + (dir_ / "x.glb").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("outside the motion"), std::string::npos) << r.err;

  r = run_cli(common() + "--frames 10-20 -o '" + (dir_ / "x.glb").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("FROM:TO"), std::string::npos) << r.err;

  r = run_cli(common() + "--fps 0 -o '" + (dir_ / "x.glb").string() + "'");
  EXPECT_EQ(r.exit_code, 2);

  r = run_cli(common() + "-o '" + (dir_ / "x.fbx").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(".glb"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace osimskin
