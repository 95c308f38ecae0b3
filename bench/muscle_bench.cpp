// Muscle activity on the skin per frame, on the real default demo: gait2392 (92 muscles) walking
// with its Static Optimization activations, on the MakeHuman skin fitted to the model (about
// 13 400 vertices), areas of influence with the paper's C_maxDist = 8 cm. Frames cycle through the
// walk's 1 500 motion frames.
//
//   eq. 5 intensity (force and activation scales), colours (map mode with a prepared ramp, with the
//   ramp built per call from ColourOptions, paper mode), and intensity + colours together, as a
//   renderer does each frame. Target: far under 1 ms per frame for intensity + colours.
//
// The one-off costs (skin_influence, colour_ramp, legend) are measured too.
//
// Muscle paths with wrapping (osim/wrapped_path.hpp) on the Lai-Arnold OpenCap walk (80 muscles,
// 46 path wraps over cylinders, patella couplers), per motion frame: body transforms and every
// muscle's wrapped length; then also each path's drawn points; and the four gastrocnemii alone
// (two wraps each: OpenSim's rounds and tangent-point iterations). Target: 20 000 frames/s.
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "support/gait2392_walk.hpp"
#include "support/test_data.hpp"

#include "osimskin/fit/fit.hpp"
#include "osimskin/muscle/activations.hpp"
#include "osimskin/muscle/areas.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/muscle/intensity.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/motion.hpp"
#include "osimskin/osim/wrapped_path.hpp"

namespace {

using namespace osimskin;
using namespace osimskin::muscle;

struct Walk {
  osim::Model model;
  fit::FittedBody body;
  std::vector<MuscleArea> areas;
  SkinInfluence influence;
  std::vector<std::vector<double>> a;  // per motion frame, per muscle
};

const Walk& walk() {
  static const Walk w = [] {
    const std::string dir = "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/";
    Walk k;
    const test::FittedWalk& fitted = test::fitted_gait2392_walk();
    k.model = fitted.model;
    k.body = fitted.body;
    k.areas = muscle_areas(k.model, k.body);
    k.influence = skin_influence(k.model, k.areas, k.body.vertex_count());
    const osim::Motion& motion = fitted.motion;
    const auto act = read_activations(
        k.model,
        test::data(dir + "OutputReference/ResultsStaticOptimization/subject01_StaticOptimization_activation.sto"));
    const auto r = resample_activations(act, motion.time);
    k.a.resize(motion.frames());
    for (std::size_t f = 0; f < motion.frames(); ++f) {
      k.a[f].resize(k.model.muscles.size());
      for (std::size_t m = 0; m < k.model.muscles.size(); ++m)
        k.a[f][m] = r.a(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(m));
    }
    return k;
  }();
  return w;
}

void set_counters(benchmark::State& state, const Walk& w) {
  state.counters["vertices"] = static_cast<double>(w.body.vertex_count());
  state.counters["entries"] = static_cast<double>(w.influence.muscles.size());
  state.counters["muscles"] = static_cast<double>(w.model.muscles.size());
}

void BM_SkinIntensity(benchmark::State& state) {
  const Walk& w = walk();
  IntensityOptions o;
  o.scale = state.range(0) == 0 ? IntensityScale::force : IntensityScale::activation;
  std::vector<float> intensity(w.body.vertex_count());
  std::size_t f = 0;
  for (auto _ : state) {
    skin_intensity(w.influence, w.a[f], o, intensity);
    benchmark::DoNotOptimize(intensity.data());
    f = (f + 1) % w.a.size();
  }
  set_counters(state, w);
  state.SetLabel(state.range(0) == 0 ? "force (eq. 5)" : "activation (max)");
}
BENCHMARK(BM_SkinIntensity)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// range(0): 0 map with a prepared ramp, 1 map from ColourOptions (ramp built per call), 2 paper.
void BM_SkinColours(benchmark::State& state) {
  const Walk& w = walk();
  std::vector<float> intensity(w.body.vertex_count()), rgb(3 * w.body.vertex_count());
  skin_intensity(w.influence, w.a[800], {}, intensity);  // 1.3 s: push-off, the calf at its peak
  ColourOptions o;
  if (state.range(0) == 2) o.mode = ColourMode::paper;
  const ColourRamp ramp = colour_ramp(o);
  for (auto _ : state) {
    if (state.range(0) == 1) {
      skin_colours(intensity, o, rgb);
    } else {
      skin_colours(intensity, ramp, rgb);
    }
    benchmark::DoNotOptimize(rgb.data());
  }
  set_counters(state, w);
  state.SetLabel(state.range(0) == 0 ? "map, prepared ramp" : state.range(0) == 1 ? "map, ramp per call" : "paper");
}
BENCHMARK(BM_SkinColours)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

// A renderer's frame: intensity (eq. 5) then colours with a prepared ramp.
void BM_IntensityAndColours(benchmark::State& state) {
  const Walk& w = walk();
  std::vector<float> intensity(w.body.vertex_count()), rgb(3 * w.body.vertex_count());
  const ColourRamp ramp = colour_ramp({});
  std::size_t f = 0;
  for (auto _ : state) {
    skin_intensity(w.influence, w.a[f], {}, intensity);
    skin_colours(intensity, ramp, rgb);
    benchmark::DoNotOptimize(rgb.data());
    f = (f + 1) % w.a.size();
  }
  set_counters(state, w);
}
BENCHMARK(BM_IntensityAndColours)->Unit(benchmark::kMicrosecond);

void BM_SkinInfluence(benchmark::State& state) {
  const Walk& w = walk();
  for (auto _ : state) {
    SkinInfluence s = skin_influence(w.model, w.areas, w.body.vertex_count());
    benchmark::DoNotOptimize(s.muscles.data());
  }
  set_counters(state, w);
}
BENCHMARK(BM_SkinInfluence)->Unit(benchmark::kMicrosecond);

void BM_ColourRamp(benchmark::State& state) {
  for (auto _ : state) {
    ColourRamp r = colour_ramp({});
    benchmark::DoNotOptimize(r.table.data());
  }
}
BENCHMARK(BM_ColourRamp)->Unit(benchmark::kMicrosecond);

void BM_Legend(benchmark::State& state) {
  for (auto _ : state) {
    Legend l = legend({}, {});
    benchmark::DoNotOptimize(l.gradient.data());
  }
}
BENCHMARK(BM_Legend)->Unit(benchmark::kMicrosecond);

struct LaiArnoldWalk {
  osim::Model model;
  osim::Motion motion;
};

const LaiArnoldWalk& lai_arnold_walk() {
  static const LaiArnoldWalk w = [] {
    LaiArnoldWalk k;
    k.model = osim::read_model(
        test::data("field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim"));
    k.motion = osim::read_motion(k.model, test::data("field-models/opencap-processing/walk.mot"));
    return k;
  }();
  return w;
}

// range(0): 0 lengths of every muscle, 1 lengths and drawn points of every muscle, 2 lengths of
// the muscles with two or more wraps only.
void BM_WrappedMusclePaths(benchmark::State& state) {
  const LaiArnoldWalk& w = lai_arnold_walk();
  const int mode = static_cast<int>(state.range(0));
  std::vector<RigidTransform> x(w.model.bodies.size());
  osim::WrappedPath path;
  std::vector<Eigen::Vector3d> points;
  std::size_t f = 0, drawn = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const double* q = w.motion.frame(f);
    osim::body_transforms(w.model, q, x);
    for (const auto& m : w.model.muscles) {
      if (mode == 2 && m.wraps.size() < 2) continue;
      osim::compute_wrapped_path(w.model, m, q, x, path);
      sum += path.length;
      if (mode == 1) {
        osim::wrapped_path_points(path, points);
        drawn += points.size();
      }
    }
    benchmark::DoNotOptimize(sum);
    f = (f + 1) % w.motion.frames();
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["muscles"] = static_cast<double>(w.model.muscles.size());
  if (mode == 1)
    state.counters["points_per_frame"] = static_cast<double>(drawn) / static_cast<double>(state.iterations());
  state.SetLabel(mode == 0 ? "lengths" : mode == 1 ? "lengths + drawn points" : "multi-wrap muscles only");
}
BENCHMARK(BM_WrappedMusclePaths)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace
