// Headless rendering speed on the gait2392 walk with its Static Optimization activations: one
// frame of each layout at 1280x720 (and the skin layout at 1920x1080), from the motion to the
// finished RGBA picture (coordinates, deformation, normals, muscle colours, drawing, read-back,
// legend). items_per_second is frames per second. On this project's 2-core machine the
// renderer is Mesa's llvmpipe.
#include <ctime>
#include <memory>

#include <benchmark/benchmark.h>

#include "osimskin/fit/fit.hpp"
#include "osimskin/frames/frame_source.hpp"
#include "osimskin/frames/subject_bounds.hpp"
#include "osimskin/muscle/activations.hpp"
#include "osimskin/osim/bone_meshes.hpp"
#include "osimskin/osim/motion.hpp"
#include "osimskin/render/gl_context.hpp"
#include "osimskin/render/renderer.hpp"
#include "osimskin/render/stage.hpp"
#include "support/gait2392_walk.hpp"
#include "support/test_data.hpp"

namespace {

using namespace osimskin;

struct Walk {
  std::filesystem::path model_file;
  osim::Model model;
  osim::Motion motion;
  muscle::Activations activations;
  fit::FittedBody body;
  osim::BoneMeshes bones;
};

const Walk& walk() {
  static const Walk w = [] {
    Walk out;
    const std::string dir = "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/";
    const test::FittedWalk& fitted = test::fitted_gait2392_walk();
    out.model_file = fitted.model_file;
    out.model = fitted.model;
    out.motion = fitted.motion;
    out.activations = muscle::read_activations(
        out.model,
        test::data(dir + "OutputReference/ResultsStaticOptimization/subject01_StaticOptimization_activation.sto"));
    out.body = fitted.body;
    out.bones = osim::load_bone_meshes(out.model, out.model_file.parent_path(), {}, test::data_dir());
    return out;
  }();
  return w;
}

void render_layout(benchmark::State& state, render::Layout layout, int width, int height) {
  const Walk& w = walk();
  const auto gl = render::GlContext::create_headless();
  const std::vector<double> times = osim::frame_times(w.motion.time.front(), w.motion.time.back(), 30.0);
  frames::FrameOptions animation_options;
  animation_options.parts.stage_skins = layout == render::Layout::stages;
  frames::FrameSource animation(w.model, w.body, w.motion, &w.activations, times, animation_options);
  render::Renderer renderer(width, height, 4);
  render::StageOptions options;
  options.layout = layout;
  options.legend_spec = muscle::legend(animation_options.colours, animation_options.intensity);
  const frames::SubjectBounds bounds =
      frames::subject_bounds(w.model, w.body, w.motion, times, animation_options.method);
  render::Stage stage(renderer, w.model, w.body, w.bones, bounds, options);
  frames::Frame frame;
  render::Image image(width, height);
  std::size_t i = 0;
  // The first frames compile the shaders' variants: warm up outside the timing.
  for (int k = 0; k < 3; ++k) {
    animation.evaluate(k, frame);
    stage.draw(frame, image);
  }
  const auto process_cpu = [] {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  };
  const double cpu_start = process_cpu();
  for (auto _ : state) {
    animation.evaluate(i, frame);
    stage.draw(frame, image);
    benchmark::DoNotOptimize(image.rgba.data());
    i = (i + 1) % animation.frames();
  }
  state.SetItemsProcessed(state.iterations());
  // All threads' CPU time (llvmpipe's rasterizer threads included) per frame: less disturbed
  // than the wall time when the machine is shared.
  state.counters["cpu_ms"] = 1e3 * (process_cpu() - cpu_start) / static_cast<double>(state.iterations());
  state.SetLabel(gl->renderer());
}

void BM_RenderSkin720p(benchmark::State& s) { render_layout(s, render::Layout::skin, 1280, 720); }
void BM_RenderSideBySide720p(benchmark::State& s) { render_layout(s, render::Layout::side_by_side, 1280, 720); }
void BM_RenderOverlay720p(benchmark::State& s) { render_layout(s, render::Layout::overlay, 1280, 720); }
void BM_RenderTrail720p(benchmark::State& s) { render_layout(s, render::Layout::trail, 1280, 720); }
void BM_RenderStages720p(benchmark::State& s) { render_layout(s, render::Layout::stages, 1280, 720); }
void BM_RenderFrontSide720p(benchmark::State& s) { render_layout(s, render::Layout::front_side, 1280, 720); }
void BM_RenderSkin1080p(benchmark::State& s) { render_layout(s, render::Layout::skin, 1920, 1080); }

BENCHMARK(BM_RenderSkin720p)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_RenderSideBySide720p)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_RenderOverlay720p)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_RenderTrail720p)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_RenderStages720p)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_RenderFrontSide720p)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_RenderSkin1080p)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

}  // namespace
