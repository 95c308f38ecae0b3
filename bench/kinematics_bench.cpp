// Forward kinematics on one core: body transforms per frame for gait2392 (23 coordinates,
// 14 bodies) and the Hamner running model (37 coordinates, 21 bodies), and the active path
// points of all 92 gait2392 muscles per frame. Frames cycle through the real motions.
#include <filesystem>

#include <benchmark/benchmark.h>

#include "support/test_data.hpp"

#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace {

namespace fs = std::filesystem;
using namespace osimskin;

using osimskin::test::data;  // $OSIMSKIN_DATA or ../shared/data

struct Case {
  osim::Model model;
  osim::Motion motion;
};

const Case& gait2392() {
  static const Case c = [] {
    Case k{osim::read_model(data(
               "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_simbody_adjusted_StaticOp.osim")),
           {}};
    k.motion = osim::read_motion(
        k.model, data("opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_walk1_Kinematics.sto"));
    return k;
  }();
  return c;
}

const Case& hamner() {
  static const Case c = [] {
    Case k{osim::read_model(data("opensim-models/Pipelines/Hamner/outputReference/subject02_registered.osim")), {}};
    k.motion = osim::read_motion(
        k.model, data("opensim-models/Pipelines/Hamner/outputReference/ResultsIK/subject02_running_ik.mot"));
    return k;
  }();
  return c;
}

void body_transforms(benchmark::State& state, const Case& c) {
  std::vector<RigidTransform> x(c.model.bodies.size());
  std::size_t f = 0;
  for (auto _ : state) {
    osim::body_transforms(c.model, c.motion.frame(f), x);
    benchmark::DoNotOptimize(x.data());
    benchmark::ClobberMemory();
    if (++f == c.motion.frames()) f = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_BodyTransforms_Gait2392(benchmark::State& state) { body_transforms(state, gait2392()); }
void BM_BodyTransforms_Hamner(benchmark::State& state) { body_transforms(state, hamner()); }

void BM_MusclePathPoints_Gait2392_AllMuscles(benchmark::State& state) {
  const Case& c = gait2392();
  std::vector<RigidTransform> x(c.model.bodies.size());
  std::vector<Eigen::Vector3d> points;
  points.reserve(64);
  std::size_t f = 0, total_points = 0;
  for (auto _ : state) {
    const double* q = c.motion.frame(f);
    osim::body_transforms(c.model, q, x);
    for (const auto& m : c.model.muscles) total_points += osim::muscle_path_points(c.model, m, q, x, points);
    benchmark::DoNotOptimize(points.data());
    if (++f == c.motion.frames()) f = 0;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["points_per_frame"] = static_cast<double>(total_points) / static_cast<double>(state.iterations());
}

void BM_MuscleLengths_Gait2392_AllMuscles(benchmark::State& state) {
  const Case& c = gait2392();
  std::vector<RigidTransform> x(c.model.bodies.size());
  std::size_t f = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const double* q = c.motion.frame(f);
    osim::body_transforms(c.model, q, x);
    for (const auto& m : c.model.muscles) sum += osim::muscle_length(c.model, m, q, x);
    benchmark::DoNotOptimize(sum);
    if (++f == c.motion.frames()) f = 0;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_ReadModel_Gait2392(benchmark::State& state) {
  const auto file =
      data("opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_simbody_adjusted_StaticOp.osim");
  for (auto _ : state) benchmark::DoNotOptimize(osim::read_model(file));
}

BENCHMARK(BM_BodyTransforms_Gait2392);
BENCHMARK(BM_BodyTransforms_Hamner);
BENCHMARK(BM_MusclePathPoints_Gait2392_AllMuscles);
BENCHMARK(BM_MuscleLengths_Gait2392_AllMuscles);
BENCHMARK(BM_ReadModel_Gait2392)->Unit(benchmark::kMillisecond);

}  // namespace
