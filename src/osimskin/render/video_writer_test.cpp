// Tests for MP4/GIF writing, checked from outside with the ffprobe and ffmpeg command lines:
// codec, size, exact frame rate, frame count, colours and orientation after decoding, and that
// no partial or temporary file is ever left behind.
#include "osimskin/render/video_writer.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "osimskin/core/error.hpp"
#include "support/test_data.hpp"

namespace osimskin::render {
namespace {

namespace fs = std::filesystem;

// Runs a shell command and returns its standard output; fails the test on a non-zero exit.
std::string run(const std::string& command) {
  std::string output;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) {
    ADD_FAILURE() << "popen failed: " << command;
    return output;
  }
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
  const int status = ::pclose(pipe);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << command << "\n" << output;
  return output;
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

nlohmann::json probe_stream(const fs::path& file) {
  const std::string out =
      run("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
          "stream=codec_name,width,height,r_frame_rate,nb_read_frames,nb_frames -of json " +
          quoted(file));
  const auto json = nlohmann::json::parse(out);
  EXPECT_EQ(json.at("streams").size(), 1u) << out;
  return json.at("streams").at(0);
}

// Frame `index` of a video as decoded by the ffmpeg command line (its default YUV -> RGB).
Image decode_frame(const fs::path& video, int index) {
  const fs::path png = video.parent_path() / ("frame" + std::to_string(index) + ".png");
  run("ffmpeg -v error -y -i " + quoted(video) + " -vf 'select=eq(n\\," + std::to_string(index) +
      ")' -vsync 0 -frames:v 1 -pix_fmt rgba " + quoted(png));
  Image image = read_png(png);
  fs::remove(png);
  return image;
}

// Mean RGB over a rectangle.
std::array<double, 3> mean(const Image& image, int x0, int y0, int x1, int y1) {
  std::array<double, 3> sum{};
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x)
      for (int c = 0; c < 3; ++c) sum[c] += image.at(x, y)[c];
  for (auto& s : sum) s /= static_cast<double>((x1 - x0) * (y1 - y0));
  return sum;
}

// yuv420p at crf 20 plus rounding in two colour conversions: a flat colour comes back within
// a few levels; 10 of 255 is well below any channel swap or flip (which moves a mean by ~255).
constexpr double kVideoTolerance = 10.0;

void expect_colour(const std::array<double, 3>& got, Rgba8 want, double tolerance, const std::string& what) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], tolerance) << what << " channel " << c;
}

// Red top half, blue bottom half (alpha 255), top row first; with motion-free content x264
// produces skip blocks, so a moving stripe keeps the encoder honest.
Image split_frame(int w, int h, int frame) {
  Image image(w, h, {0, 0, 255, 255});
  for (int y = 0; y < h / 2; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = image.pixel(x, y);
      p[0] = 255, p[1] = 0, p[2] = 0;
    }
  // A small green square moving along the split line (away from the measured areas).
  for (int y = h / 2 - 2; y < h / 2 + 2; ++y)
    for (int x = (frame * 4) % (w - 4); x < (frame * 4) % (w - 4) + 4; ++x) image.pixel(x, y)[1] = 255;
  return image;
}

std::size_t files_in(const fs::path& dir) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(VideoWriter, Mp4ProbesAsH264WithExactRateAndFrameCount) {
  const fs::path dir = test::scratch_dir("video_mp4_probe");
  const fs::path file = dir / "clip.mp4";
  VideoWriter writer(file, 320, 240, 30.0);
  for (int i = 0; i < 30; ++i) writer.write_frame(split_frame(320, 240, i));
  EXPECT_EQ(writer.frames_written(), 30);
  EXPECT_FALSE(fs::exists(file));  // nothing under the real name before finish()
  writer.finish();
  ASSERT_TRUE(fs::exists(file));
  EXPECT_EQ(files_in(dir), 1u);  // and no temporary left
  const auto s = probe_stream(file);
  EXPECT_EQ(s.at("codec_name"), "h264");
  EXPECT_EQ(s.at("width"), 320);
  EXPECT_EQ(s.at("height"), 240);
  EXPECT_EQ(s.at("r_frame_rate"), "30/1");
  EXPECT_EQ(s.at("nb_read_frames"), "30");  // decoded
  EXPECT_EQ(s.at("nb_frames"), "30");       // as the container's index says
}

TEST(VideoWriter, Mp4MoovAtomIsBeforeMdat) {
  const fs::path dir = test::scratch_dir("video_mp4_faststart");
  const fs::path file = dir / "clip.mp4";
  VideoWriter writer(file, 64, 48, 25.0);
  for (int i = 0; i < 5; ++i) writer.write_frame(split_frame(64, 48, i));
  writer.finish();
  std::ifstream in(file, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto moov = bytes.find("moov"), mdat = bytes.find("mdat");
  ASSERT_NE(moov, std::string::npos);
  ASSERT_NE(mdat, std::string::npos);
  EXPECT_LT(moov, mdat);
}

// Catches RGBA/BGRA swaps and upside-down output: the decoded top must be red, the bottom blue.
TEST(VideoWriter, Mp4KeepsColoursAndOrientation) {
  const fs::path dir = test::scratch_dir("video_mp4_colours");
  const fs::path top_down = dir / "top_down.mp4", bottom_up = dir / "bottom_up.mp4";
  {
    VideoWriter a(top_down, 320, 240, 30.0);
    VideoWriter b(bottom_up, 320, 240, 30.0);
    for (int i = 0; i < 10; ++i) {
      Image frame = split_frame(320, 240, i);
      a.write_frame(frame.rgba.data(), frame.stride(), false);
      flip_rows(frame);  // as glReadPixels would give it
      b.write_frame(frame.rgba.data(), frame.stride(), true);
    }
    a.finish();
    b.finish();
  }
  for (const auto& file : {top_down, bottom_up}) {
    const Image frame = decode_frame(file, 5);
    ASSERT_EQ(frame.width, 320);
    ASSERT_EQ(frame.height, 240);
    // Interior of each half, clear of the split line and the chroma blocks that straddle it.
    expect_colour(mean(frame, 8, 8, 312, 104), {255, 0, 0, 255}, kVideoTolerance, file.string() + " top");
    expect_colour(mean(frame, 8, 136, 312, 232), {0, 0, 255, 255}, kVideoTolerance, file.string() + " bottom");
  }
}

TEST(VideoWriter, Mp4RowStrideLargerThanWidth) {
  const fs::path dir = test::scratch_dir("video_mp4_stride");
  const fs::path file = dir / "clip.mp4";
  const int w = 64, h = 48, stride = w * 4 + 32;
  std::vector<std::uint8_t> buffer(static_cast<std::size_t>(stride) * h, 0);  // padding bytes black
  const Image frame = split_frame(w, h, 0);
  for (int y = 0; y < h; ++y) std::copy_n(frame.pixel(0, y), w * 4, buffer.begin() + y * stride);
  VideoWriter writer(file, w, h, 30.0);
  for (int i = 0; i < 3; ++i) writer.write_frame(buffer.data(), stride);
  writer.finish();
  const Image back = decode_frame(file, 1);
  expect_colour(mean(back, 4, 4, 60, 18), {255, 0, 0, 255}, kVideoTolerance, "top");
  expect_colour(mean(back, 4, 30, 60, 44), {0, 0, 255, 255}, kVideoTolerance, "bottom");
}

TEST(VideoWriter, Mp4NonIntegerAndFilmFrameRates) {
  const fs::path dir = test::scratch_dir("video_mp4_rates");
  const std::vector<std::pair<double, std::string>> cases{{29.97, "30000/1001"}, {24.0, "24/1"}, {12.5, "25/2"}};
  for (const auto& [fps, expected] : cases) {
    const fs::path file = dir / ("clip" + std::to_string(fps) + ".mp4");
    VideoWriter writer(file, 96, 64, fps);
    for (int i = 0; i < 20; ++i) writer.write_frame(split_frame(96, 64, i));
    writer.finish();
    const auto s = probe_stream(file);
    EXPECT_EQ(s.at("r_frame_rate"), expected) << fps;
    EXPECT_EQ(s.at("nb_read_frames"), "20") << fps;
    // Duration of 20 frames at that rate.
    const auto format =
        nlohmann::json::parse(run("ffprobe -v error -show_entries format=duration -of json " + quoted(file)));
    EXPECT_NEAR(std::stod(format.at("format").at("duration").get<std::string>()), 20.0 / fps, 0.01) << fps;
  }
}

TEST(VideoWriter, Mp4OddSizeIsPaddedToEvenByRepeatingTheEdge) {
  const fs::path dir = test::scratch_dir("video_mp4_odd");
  const fs::path file = dir / "odd.mp4";
  VideoWriter writer(file, 161, 121, 30.0);
  EXPECT_EQ(writer.width(), 161);
  for (int i = 0; i < 5; ++i) writer.write_frame(split_frame(161, 121, i));
  writer.finish();
  const auto s = probe_stream(file);
  EXPECT_EQ(s.at("width"), 162);
  EXPECT_EQ(s.at("height"), 122);
  EXPECT_EQ(s.at("nb_read_frames"), "5");
  const Image frame = decode_frame(file, 2);
  // The padded bottom row repeats the blue bottom, the padded column the image's edge.
  expect_colour(mean(frame, 4, 118, 158, 122), {0, 0, 255, 255}, kVideoTolerance, "bottom rows");
  expect_colour(mean(frame, 158, 4, 162, 50), {255, 0, 0, 255}, kVideoTolerance, "right columns");
}

TEST(VideoWriter, GifProbesWithFrameCountColoursAndLoop) {
  const fs::path dir = test::scratch_dir("video_gif");
  const fs::path file = dir / "clip.GIF";  // the extension is case-insensitive
  VideoWriter writer(file, 160, 120, 10.0);
  for (int i = 0; i < 12; ++i) writer.write_frame(split_frame(160, 120, i));
  writer.finish();
  EXPECT_EQ(files_in(dir), 1u);
  const auto s = probe_stream(file);
  EXPECT_EQ(s.at("codec_name"), "gif");
  EXPECT_EQ(s.at("width"), 160);
  EXPECT_EQ(s.at("height"), 120);
  EXPECT_EQ(s.at("nb_read_frames"), "12");
  const auto format =
      nlohmann::json::parse(run("ffprobe -v error -show_entries format=duration -of json " + quoted(file)));
  EXPECT_NEAR(std::stod(format.at("format").at("duration").get<std::string>()), 1.2, 0.011);
  const Image frame = decode_frame(file, 6);
  // A palette per frame holds pure red and blue exactly.
  expect_colour(mean(frame, 4, 4, 156, 54), {255, 0, 0, 255}, 2.0, "top");
  expect_colour(mean(frame, 4, 66, 156, 116), {0, 0, 255, 255}, 2.0, "bottom");
  // NETSCAPE2.0 application extension with loop count 0 = forever.
  std::ifstream in(file, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto netscape = bytes.find("NETSCAPE2.0");
  ASSERT_NE(netscape, std::string::npos);
  ASSERT_GT(bytes.size(), netscape + 15);
  EXPECT_EQ(bytes[netscape + 13], 0);
  EXPECT_EQ(bytes[netscape + 14], 0);
}

TEST(VideoWriter, GifDelaysFollowFpsInHundredthsAndOddSizesStay) {
  const fs::path dir = test::scratch_dir("video_gif_delays");
  const fs::path file = dir / "clip.gif";
  VideoWriter writer(file, 33, 25, 30.0);  // GIF takes odd sizes as they are
  for (int i = 0; i < 9; ++i) writer.write_frame(split_frame(33, 25, i));
  writer.finish();
  EXPECT_EQ(probe_stream(file).at("width"), 33);
  EXPECT_EQ(probe_stream(file).at("height"), 25);
  // 9 frames at 30 fps = 0.30 s: delays 3,4,3,3,4,3,3,4,3 cs (times round(100 k / 30)).
  const auto json =
      nlohmann::json::parse(run("ffprobe -v error -show_entries packet=pts,duration -of json " + quoted(file)));
  const auto& packets = json.at("packets");
  ASSERT_EQ(packets.size(), 9u);
  for (std::size_t k = 0; k < packets.size(); ++k) {
    EXPECT_EQ(packets[k].at("pts").get<long>(), std::lround(100.0 * static_cast<double>(k) / 30.0)) << k;
  }
}

TEST(VideoWriter, DestroyedWithoutFinishLeavesNothing) {
  const fs::path dir = test::scratch_dir("video_abandoned");
  for (const char* name : {"a.mp4", "b.gif"}) {
    {
      VideoWriter writer(dir / name, 64, 48, 30.0);
      for (int i = 0; i < 4; ++i) writer.write_frame(split_frame(64, 48, i));
      EXPECT_EQ(files_in(dir), 1u);  // the temporary, under another name
      EXPECT_FALSE(fs::exists(dir / name));
    }
    EXPECT_EQ(files_in(dir), 0u) << name;
  }
}

TEST(VideoWriter, ReplacesAnExistingFileOnlyAtFinish) {
  const fs::path dir = test::scratch_dir("video_replace");
  const fs::path file = dir / "clip.mp4";
  std::ofstream(file) << "old";
  {
    VideoWriter writer(file, 64, 48, 30.0);
    writer.write_frame(split_frame(64, 48, 0));
    EXPECT_EQ(fs::file_size(file), 3u);
  }
  EXPECT_EQ(fs::file_size(file), 3u);  // abandoned: the old file is untouched
  VideoWriter writer(file, 64, 48, 30.0);
  writer.write_frame(split_frame(64, 48, 0));
  writer.finish();
  EXPECT_GT(fs::file_size(file), 3u);
  EXPECT_EQ(files_in(dir), 1u);
}

TEST(VideoWriter, FinishWithoutFramesThrowsAndLeavesNothing) {
  const fs::path dir = test::scratch_dir("video_no_frames");
  VideoWriter writer(dir / "empty.mp4", 64, 48, 30.0);
  EXPECT_THROW(writer.finish(), std::runtime_error);
  EXPECT_EQ(files_in(dir), 0u);
  EXPECT_THROW(writer.write_frame(split_frame(64, 48, 0)), std::logic_error);
}

TEST(VideoWriter, UserErrorsAreInputErrors) {
  const fs::path dir = test::scratch_dir("video_user_errors");
  const auto message_of = [](auto&& make) -> std::string {
    try {
      make();
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no InputError";
    return {};
  };
  const std::string unknown = message_of([&] { VideoWriter(dir / "clip.avi", 64, 48, 30.0); });
  EXPECT_NE(unknown.find(".mp4"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find(".gif"), std::string::npos) << unknown;
  EXPECT_NE(message_of([&] { VideoWriter(dir / "missing" / "clip.mp4", 64, 48, 30.0); }).find("does not exist"),
            std::string::npos);
  std::ofstream(dir / "a_file") << "x";
  message_of([&] { VideoWriter(dir / "a_file" / "clip.mp4", 64, 48, 30.0); });
  message_of([&] { VideoWriter(dir / "clip.mp4", 0, 48, 30.0); });
  message_of([&] { VideoWriter(dir / "clip.mp4", 64, 48, 0.0); });
  message_of([&] { VideoWriter(dir / "clip.gif", 64, 48, 60.0); });
  message_of([&] { VideoWriter(dir / "clip.mp4", 64, 48, 30.0, {.crf = 60}); });
  message_of([&] { VideoWriter(dir / "clip.mp4", 64, 48, 30.0, {.preset = "quick"}); });
  EXPECT_EQ(files_in(dir), 1u);  // just a_file
}

TEST(VideoWriter, UnwritableFolderIsInputError) {
  if (::geteuid() == 0) GTEST_SKIP() << "root can write into read-only folders";
  const fs::path dir = test::scratch_dir("video_read_only");
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec, fs::perm_options::replace);
  EXPECT_THROW(VideoWriter(dir / "clip.mp4", 64, 48, 30.0), InputError);
  fs::permissions(dir, fs::perms::owner_all, fs::perm_options::replace);
  EXPECT_EQ(files_in(dir), 0u);
}

TEST(VideoWriter, MovedWriterKeepsWorking) {
  const fs::path dir = test::scratch_dir("video_moved");
  VideoWriter first(dir / "clip.mp4", 64, 48, 30.0);
  first.write_frame(split_frame(64, 48, 0));
  VideoWriter second = std::move(first);
  second.write_frame(split_frame(64, 48, 1));
  second.finish();
  EXPECT_EQ(probe_stream(dir / "clip.mp4").at("nb_read_frames"), "2");
}

}  // namespace
}  // namespace osimskin::render
