// End-to-end tests of `osimskin render` on the gait2392 walk with its Static Optimization
// activations: the files it writes (probed with ffprobe), every layout, and its refusals.
#include <cstdio>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "osimskin/render/image_writer.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

using test::capture;
using test::data;
using test::run_cli;

const std::string kDir = "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/";

std::string walk() {
  return "'" + data(kDir + "subject01_simbody_adjusted_StaticOp.osim").string() + "' '" +
         data(kDir + "subject01_walk1_Kinematics.sto").string() + "' --activations '" +
         data(kDir + "OutputReference/ResultsStaticOptimization/subject01_StaticOptimization_activation.sto").string() +
         "'";
}

TEST(CliRender, Mp4HasTheFramesRateAndSizeAsked) {
  const auto dir = test::scratch_dir("cli-render-mp4");
  const auto out = dir / "walk.mp4";
  // 0.5 s of the walk at 24 fps: 13 frames (both ends), 320x180.
  const auto r = run_cli("--json render " + walk() +
                         " --time 0.6:1.1 --fps 24 --size 320x180 --layout side-by-side -o '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 13);
  EXPECT_EQ(j["layout"], "side-by-side");
  const auto probe = nlohmann::json::parse(capture(
      "ffprobe -v error -select_streams v:0 -count_frames -show_entries stream=codec_name,width,height,r_frame_rate,nb_read_frames "
      "-of json '" +
      out.string() + "'"));
  const auto& s = probe["streams"][0];
  EXPECT_EQ(s["codec_name"], "h264");
  EXPECT_EQ(s["width"], 320);
  EXPECT_EQ(s["height"], 180);
  EXPECT_EQ(s["r_frame_rate"], "24/1");
  EXPECT_EQ(s["nb_read_frames"], "13");
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path(), out) << "left behind: " << e.path();
}

TEST(CliRender, EveryLayoutWritesAPictureOfTheBody) {
  const auto dir = test::scratch_dir("cli-render-layouts");
  for (const char* layout : {"skin", "side-by-side", "overlay", "trail", "stages", "front+side"}) {
    const auto out = dir / (std::string(layout) + ".png");
    const auto r = run_cli("render " + walk() + " --time 1.3:1.3 --size 480x270 --layout " + layout + " -o '" +
                           out.string() + "'");
    ASSERT_EQ(r.exit_code, 0) << layout << ": " << r.err;
    const render::Image image = render::read_png(out);
    EXPECT_EQ(image.width, 480);
    EXPECT_EQ(image.height, 270);
    // Skin-coloured pixels (warm: red over blue) cover a good part of the picture.
    int skin = 0;
    for (int y = 0; y < image.height; ++y) {
      for (int x = 0; x < image.width; ++x) {
        const auto p = image.at(x, y);
        skin += p[0] > p[2] + 35 && p[0] > 120;
      }
    }
    EXPECT_GT(skin, image.width * image.height / 100) << layout;
  }
}

TEST(CliRender, AFolderGetsNumberedPngsAndAGifItsFrames) {
  const auto dir = test::scratch_dir("cli-render-seq");
  auto r = run_cli("render " + walk() + " --frames 600:700 --fps 20 --size 160x120 --layout skin -o '" +
                   (dir / "seq").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Rows 600..700 of a 1 kHz motion: 0.1 s at 20 fps is 3 frames.
  EXPECT_TRUE(std::filesystem::exists(dir / "seq" / "frame_00000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "seq" / "frame_00002.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "seq" / "frame_00003.png"));
  r = run_cli("render " + walk() + " --time 1.0:1.2 --fps 10 --size 160x120 -o '" + (dir / "walk.gif").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string probe =
      capture("ffprobe -v error -count_frames -show_entries stream=codec_name,nb_read_frames -of csv=p=0 '" +
              (dir / "walk.gif").string() + "'");
  EXPECT_EQ(probe.substr(0, 5), "gif,3") << probe;
}

TEST(CliRender, BadInputIsRefusedWithExitTwoAndNoFile) {
  const auto dir = test::scratch_dir("cli-render-bad");
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"--layout cubist -o '" + (dir / "a.png").string() + "' --frame 0", "not a layout"},
      {"--camera sideways -o '" + (dir / "a.png").string() + "' --frame 0", "not a camera"},
      {"--size 12x7 -o '" + (dir / "a.png").string() + "' --frame 0", "picture size"},
      {"-o '" + (dir / "a.png").string() + "'", "holds one frame"},
      {"-o '" + (dir / "a.webm").string() + "'", ".mp4, .gif or .png"},
      {"--frame 99999 -o '" + (dir / "a.png").string() + "'", "outside the motion"},
      {"--frame -1 -o '" + (dir / "a.png").string() + "'", "frame -1 is outside the motion"},  // was "give --frame N"
      {"--time 50:60 -o '" + (dir / "a.mp4").string() + "'", "does not overlap"},
      {"--muscles nosuchmuscle -o '" + (dir / "a.mp4").string() + "'", "nosuchmuscle"},
      {"-o '" + (dir / "missing" / "a.mp4").string() + "'", "does not exist"},
      // Regression: these grew memory without bound until the process died (exit 1).
      {"--speed 1e-9 -o '" + (dir / "a.mp4").string() + "'", "not a playback speed"},
      {"--fps 1e9 -o '" + (dir / "a.mp4").string() + "'", "not a rate"},
      {"--fps 1000 --speed 0.001 -o '" + (dir / "a.mp4").string() + "'", "output frames"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli("render " + walk() + " " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << "\n" << r.err;
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(CliRender, NoOpenGLIsAClearErrorWithExitTwo) {
  const auto dir = test::scratch_dir("cli-render-no-gl");
  // libglvnd finds no EGL vendor library: as on a machine without Mesa or a GPU driver.
  const auto r = run_cli("render " + walk() + " --frame 0 -o '" + (dir / "a.png").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;  // it works normally...
  const std::string no_gl = std::string("env __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json '") + OSIMSKIN_CLI +
                            "' render " + walk() + " --frame 0 -o '" + (dir / "b.png").string() +
                            "' 2>&1; echo \"exit=$?\"";
  const std::string out = capture(no_gl);
  EXPECT_NE(out.find("exit=2"), std::string::npos) << out;
  EXPECT_NE(out.find("EGL"), std::string::npos) << out;
  EXPECT_NE(out.find("libegl-mesa0"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir / "b.png"));
}

}  // namespace
}  // namespace osimskin
