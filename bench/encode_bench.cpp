// Output-layer throughput: frames per second of MP4 (H.264, crf 20, veryfast) at 1280x720 and
// GIF (per-frame palettes) at 640x360 from synthetic frames with motion (a drifting gradient
// and a moving shaded ball), each clip including encoder start-up and the final flush; the per-frame
// cost of drawing a legend and a caption at 1280x720; and a 1280x720 PNG.
// Wall-clock time: the encoders run on their own threads.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include <benchmark/benchmark.h>

#include "osimskin/render/image_writer.hpp"
#include "osimskin/render/legend_overlay.hpp"
#include "osimskin/render/video_writer.hpp"

namespace {

namespace fs = std::filesystem;
using namespace osimskin::render;

fs::path scratch(const char* name) {
  const fs::path dir = fs::temp_directory_path() / "osimskin-bench";
  fs::create_directories(dir);
  return dir / name;
}

// A short loop of distinct frames looking roughly like a render: a drifting vertical
// background gradient and a Lambert-shaded skin-coloured ball moving across it.
std::vector<Image> moving_frames(int w, int h, int count) {
  std::vector<Image> frames;
  for (int k = 0; k < count; ++k) {
    Image image(w, h);
    const double cx = w * (0.2 + 0.6 * k / count), cy = h * (0.5 + 0.05 * std::sin(k)), r = h * 0.3;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        std::uint8_t* p = image.pixel(x, y);
        const double dx = (x - cx) / r, dy = (y - cy) / r, d2 = dx * dx + dy * dy;
        if (d2 < 1.0) {
          // Normal (dx, dy, nz) lit from the upper left.
          const double nz = std::sqrt(1.0 - d2);
          const double lambert = std::max(0.0, -0.4 * dx - 0.5 * dy + 0.77 * nz);
          const double shade = 0.15 + 0.85 * lambert;
          p[0] = static_cast<std::uint8_t>(225 * shade), p[1] = static_cast<std::uint8_t>(172 * shade),
          p[2] = static_cast<std::uint8_t>(145 * shade);
        } else {
          const double t = std::fmod(static_cast<double>(y) / h + 0.01 * k, 1.0);
          p[0] = static_cast<std::uint8_t>(40 + 60 * t), p[1] = static_cast<std::uint8_t>(44 + 62 * t),
          p[2] = static_cast<std::uint8_t>(52 + 70 * t);
        }
      }
    frames.push_back(std::move(image));
  }
  return frames;
}

void encode_clip(benchmark::State& state, const char* name, int w, int h, int frames_per_clip) {
  const std::vector<Image> frames = moving_frames(w, h, 8);
  const fs::path out = scratch(name);
  std::int64_t encoded = 0;
  for (auto _ : state) {
    VideoWriter writer(out, w, h, 30.0);
    for (int i = 0; i < frames_per_clip; ++i) writer.write_frame(frames[static_cast<std::size_t>(i) % frames.size()]);
    writer.finish();
    encoded += frames_per_clip;
  }
  state.SetItemsProcessed(encoded);
  state.counters["fps"] = benchmark::Counter(static_cast<double>(encoded), benchmark::Counter::kIsRate);
  fs::remove(out);
}

void BM_EncodeMp4_1280x720(benchmark::State& state) { encode_clip(state, "bench.mp4", 1280, 720, 60); }
BENCHMARK(BM_EncodeMp4_1280x720)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EncodeGif_640x360(benchmark::State& state) { encode_clip(state, "bench.gif", 640, 360, 30); }
BENCHMARK(BM_EncodeGif_640x360)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LegendAndLabel_1280x720(benchmark::State& state) {
  Image image = moving_frames(1280, 720, 1).front();
  const LegendSpec spec{"activation",
                        {{0.0f, 0.0f, 1.0f}, {0.0f, 1.0f, 0.0f}, {1.0f, 1.0f, 0.0f}, {1.0f, 0.0f, 0.0f}},
                        {{0.0f, "0"}, {0.25f, "0.25"}, {0.5f, "0.5"}, {0.75f, "0.75"}, {1.0f, "1"}}};
  draw_legend(image, spec, Corner::TopRight);  // warm the glyph cache, as after the first frame
  draw_label(image, Corner::BottomLeft, "t = 1.23 s");
  for (auto _ : state) {
    draw_legend(image, spec, Corner::TopRight);
    draw_label(image, Corner::BottomLeft, "t = 1.23 s");
    benchmark::DoNotOptimize(image.rgba.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LegendAndLabel_1280x720)->Unit(benchmark::kMicrosecond);

void BM_WritePng_1280x720(benchmark::State& state) {
  const Image image = moving_frames(1280, 720, 1).front();
  const fs::path out = scratch("bench.png");
  for (auto _ : state) write_png(out, image);
  state.SetItemsProcessed(state.iterations());
  fs::remove(out);
}
BENCHMARK(BM_WritePng_1280x720)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
