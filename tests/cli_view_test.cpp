// End-to-end tests of `osimskin view` under Xvfb (Debian xvfb): the window opens, renders, follows
// a script (playback, layer toggles, a camera preset, reload, screenshots, a recording) and
// --screenshot; with no display it refuses, pointing at `osimskin render`.
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "osimskin/render/image_writer.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

using test::capture;
using test::data;

const std::string kDir = "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/";

std::string walk() {
  return "'" + data(kDir + "subject01_simbody_adjusted_StaticOp.osim").string() + "' '" +
         data(kDir + "subject01_walk1_Kinematics.sto").string() + "' --activations '" +
         data(kDir + "OutputReference/ResultsStaticOptimization/subject01_StaticOptimization_activation.sto").string() +
         "'";
}

bool have_xvfb() { return std::system("command -v xvfb-run >/dev/null 2>&1") == 0; }

// Runs the CLI behind `prefix` (xvfb-run, env -u ...), capturing exit code, stdout and stderr.
test::CliResult run_with(const std::string& prefix, const std::string& arguments) {
  static int counter = 0;
  const auto dir = std::filesystem::temp_directory_path() / "osimskin-cli-run";
  std::filesystem::create_directories(dir);
  const std::string tag = "view-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const auto out = dir / (tag + ".out"), err = dir / (tag + ".err");
  const std::string command =
      prefix + " '" + OSIMSKIN_CLI + "' " + arguments + " >'" + out.string() + "' 2>'" + err.string() + "' </dev/null";
  const int status = std::system(command.c_str());
  test::CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  r.out = test::slurp(out);
  r.err = test::slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

const std::string kXvfb = "xvfb-run -a -s '-screen 0 1280x800x24'";
const std::string kNoDisplay = "env -u DISPLAY -u WAYLAND_DISPLAY";

// Warm skin-coloured pixels (red well over blue), as the render tests count them.
int skin_pixels(const render::Image& image) {
  int skin = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const auto p = image.at(x, y);
      skin += p[0] > p[2] + 35 && p[0] > 120;
    }
  }
  return skin;
}

TEST(CliView, ScriptPlaysTogglesLayersMovesTheCameraAndTakesScreenshots) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (Debian package xvfb)";
  const auto dir = test::scratch_dir("cli-view-script");
  const auto side = dir / "side.png", front = dir / "front.png", window = dir / "window.png";
  const std::string script = "play 10; toggle bones; key 2; screenshot " + side.string() +
                             "; key 1; toggle muscles; key b; " + "stage lbs; reload; select soleus_r; screenshot " +
                             front.string() + "; window-shot " + window.string() + "; quit";
  const auto r = run_with(kXvfb, "--json view " + walk() + " --size 800x500 --no-watch --script '" + script + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GE(j["frames_played"].get<int>(), 9);
  EXPECT_GT(j["frames_per_second"].get<double>(), 0.0);
  EXPECT_EQ(j["width"], 800);
  EXPECT_EQ(j["deform"], "lbs");
  EXPECT_GT(j["last_frame"].get<int>(), 0);  // playback moved on
  EXPECT_EQ(j["screenshots"].size(), 3u);
  EXPECT_FALSE(j["renderer"].get<std::string>().empty());

  for (const auto& file : {side, front}) {
    const render::Image image = render::read_png(file);
    EXPECT_EQ(image.width, 800);
    EXPECT_EQ(image.height, j["height"].get<int>());  // the view above the timeline
    EXPECT_GT(skin_pixels(image), image.width * image.height / 100) << file;
  }
  // The window shot holds the controls too: the whole window.
  const render::Image w = render::read_png(window);
  EXPECT_EQ(w.width, 800);
  EXPECT_EQ(w.height, 500);
  EXPECT_NE(render::read_png(side).rgba, render::read_png(front).rgba);  // the camera moved, layers changed
}

TEST(CliView, WireframeAndNormalsLayersChangeThePicture) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (Debian package xvfb)";
  const auto dir = test::scratch_dir("cli-view-wireframe");
  const auto plain = dir / "plain.png", wire = dir / "wire.png", both = dir / "both.png";
  // Front view, zoomed in on the body, so the edges and the normals cover many pixels.
  const std::string script = "frame 200; key 1; zoom 0.6; screenshot " + plain.string() +
                             "; show wireframe; screenshot " + wire.string() + "; key n; screenshot " + both.string() +
                             "; hide wireframe; hide normals; quit";
  const auto r = run_with(kXvfb, "--json view " + walk() + " --size 640x400 --no-watch --script '" + script + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["screenshots"].size(), 3u);
  const render::Image a = render::read_png(plain), b = render::read_png(wire), c = render::read_png(both);
  const auto changed = [](const render::Image& x, const render::Image& y) {
    int n = 0;
    for (std::size_t k = 0; k + 3 < x.rgba.size(); k += 4) {
      int d = 0;
      for (std::size_t i = k; i < k + 3; ++i) d += std::abs(static_cast<int>(x.rgba[i]) - static_cast<int>(y.rgba[i]));
      n += d > 30;
    }
    return n;
  };
  ASSERT_EQ(a.rgba.size(), b.rgba.size());
  ASSERT_EQ(a.rgba.size(), c.rgba.size());
  const int area = a.width * a.height;
  EXPECT_GT(changed(a, b), area / 200);  // the edges darken the skin
  EXPECT_GT(changed(b, c), area / 200);  // the normals add cyan strokes
  EXPECT_LT(skin_pixels(b), skin_pixels(a));
  for (const auto* image : {&b, &c}) EXPECT_GT(skin_pixels(*image), area / 100);  // the skin still shows through
  // Cyan pixels (blue and green well over red) appear only with the normals.
  const auto cyan = [](const render::Image& x) {
    int n = 0;
    for (std::size_t k = 0; k + 3 < x.rgba.size(); k += 4)
      n += x.rgba[k + 2] > x.rgba[k] + 60 && x.rgba[k + 1] > x.rgba[k] + 40;
    return n;
  };
  EXPECT_GT(cyan(c), cyan(b) + area / 200);
}

TEST(CliView, ScreenshotOptionSavesThatFrameAndExits) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (Debian package xvfb)";
  const auto dir = test::scratch_dir("cli-view-screenshot");
  const auto out = dir / "frame.png";
  const auto r =
      run_with(kXvfb, "--json view " + walk() + " --size 640x360 --frame 400 --screenshot '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["last_frame"], 400);
  const render::Image image = render::read_png(out);
  EXPECT_EQ(image.width, 640);  // no controls: the picture fills the window
  EXPECT_EQ(image.height, 360);
  EXPECT_GT(skin_pixels(image), image.width * image.height / 100);
}

TEST(CliView, RecordsTheViewToAnMp4) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (Debian package xvfb)";
  const auto dir = test::scratch_dir("cli-view-record");
  const auto out = dir / "rec.mp4";
  const auto r = run_with(kXvfb, "-q view " + walk() + " --size 480x300 --no-watch --script 'hide gui; record " +
                                     out.string() + "; play 6; stop; quit'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto probe =
      nlohmann::json::parse(capture("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
                                    "stream=codec_name,width,height,nb_read_frames -of json '" +
                                    out.string() + "'"));
  const auto& s = probe["streams"][0];
  EXPECT_EQ(s["codec_name"], "h264");
  EXPECT_EQ(s["width"], 480);
  EXPECT_EQ(s["height"], 300);
  EXPECT_GE(std::stoi(s["nb_read_frames"].get<std::string>()), 6);
}

TEST(CliView, WithoutADisplayExitsTwoSuggestingRender) {
  const auto r = run_with(kNoDisplay, "view " + walk());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("no display"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("osimskin render"), std::string::npos) << r.err;
}

TEST(CliView, ABadScriptIsRefusedBeforeAnythingOpens) {
  const auto r = run_with(kNoDisplay, "view " + walk() + " --script 'play 3; jump 2'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown command 'jump'"), std::string::npos) << r.err;
  const auto k = run_with(kNoDisplay, "view " + walk() + " --script 'key ctrl+x'");
  EXPECT_EQ(k.exit_code, 2);
  EXPECT_NE(k.err.find("unknown key"), std::string::npos) << k.err;
}

}  // namespace
}  // namespace osimskin
