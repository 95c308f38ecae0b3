// Inverse kinematics on one core, as `osimskin ik` runs it: every frame of a setup's time range,
// the first from the default pose and each next one warm-started from the previous solution.
// gait2354 walking (OpenSim's Gait2354 pipeline: 23 coordinates, 31 marker tasks, 73 frames)
// and the Hamner running capture (37 coordinates, 29 free, 37 markers, 600 frames). For scale,
// OpenSim takes about 2.9 ms per frame on the first and 17.9 ms on the second.
// Also the analytic marker Jacobians alone (every marker, one pose).
#include <filesystem>

#include <benchmark/benchmark.h>

#include "support/test_data.hpp"

#include "osimskin/io/trc.hpp"
#include "osimskin/osim/ik.hpp"
#include "osimskin/osim/jacobian.hpp"
#include "osimskin/osim/model.hpp"

namespace {

namespace fs = std::filesystem;
using namespace osimskin;

using osimskin::test::data;  // $OSIMSKIN_DATA or ../shared/data

struct IKCase {
  osim::IKSetup setup;
  osim::Model model;
  io::MarkerTable trc;
};

IKCase load_case(const char* setup, const char* model) {
  IKCase k;
  k.setup = osim::read_ik_setup(data(setup));
  k.model = osim::read_model(data(model));
  k.trc = io::read_trc(k.setup.marker_file);
  return k;
}

const IKCase& gait2354() {
  static const IKCase c = load_case("opensim-models/Pipelines/Gait2354_Simbody/subject01_Setup_IK.xml",
                                    "opensim-models/Pipelines/Gait2354_Simbody/OutputReference/subject01_simbody.osim");
  return c;
}

const IKCase& hamner() {
  static const IKCase c = load_case("opensim-models/Pipelines/Hamner/Setup_IK.xml",
                                    "opensim-models/Pipelines/Hamner/outputReference/subject02_registered.osim");
  return c;
}

// The Rajagopal pipeline's walk (patella couplers, 29 free coordinates, 39 markers, 238 frames)
// on OpenSim 4.6's scaled model; OpenSim's IK tool takes 10.78 s (45 ms a frame) on this machine.
const IKCase& rajagopal_walk() {
  static const IKCase c = load_case("opensim-models/Pipelines/Rajagopal/IK/ik_setup_walk.xml",
                                    "opensim-live/scale_rajagopal_walk/subject_scaled_walk.osim");
  return c;
}

void solve_range(benchmark::State& state, const IKCase& c, bool bound_restart = true) {
  osim::IKOptions options;
  options.bound_restart = bound_restart;
  osim::IKSolver solver(c.model, c.trc, c.setup, options);
  const auto [first, last] = solver.frame_range(c.setup.time_start, c.setup.time_end);
  const std::size_t frames = last - first + 1;
  double iterations = 0.0, rms = 0.0;
  for (auto _ : state) {
    const osim::IKRun run = osim::solve_range(solver, c.setup.time_start, c.setup.time_end);
    for (const auto& f : run.frames) {
      iterations += f.iterations;
      rms += f.rms_error;
    }
    benchmark::DoNotOptimize(run.frames.data());
  }
  const double solved = static_cast<double>(frames) * static_cast<double>(state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(solved));
  state.counters["frames_per_s"] = benchmark::Counter(solved, benchmark::Counter::kIsRate);
  state.counters["time_per_frame"] =
      benchmark::Counter(solved, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["iterations_per_frame"] = iterations / solved;
  state.counters["rms_error_mm"] = 1e3 * rms / solved;
}

void BM_IK_Gait2354(benchmark::State& state) { solve_range(state, gait2354()); }
void BM_IK_HamnerRunning(benchmark::State& state) { solve_range(state, hamner()); }
void BM_IK_RajagopalWalk(benchmark::State& state) { solve_range(state, rajagopal_walk()); }
// Without the bound restart: what it costs (it solves again every frame with a coordinate at a bound).
void BM_IK_HamnerRunning_NoBoundRestart(benchmark::State& state) { solve_range(state, hamner(), false); }
void BM_IK_RajagopalWalk_NoBoundRestart(benchmark::State& state) { solve_range(state, rajagopal_walk(), false); }

void BM_MarkerJacobians_Hamner(benchmark::State& state) {
  const IKCase& c = hamner();
  osim::JacobianWorkspace ws(c.model);
  const Eigen::VectorXd q = osim::default_coordinates(c.model);
  Eigen::MatrixXd j(3, static_cast<Eigen::Index>(c.model.dof()));
  for (auto _ : state) {
    ws.update(q.data());
    for (const auto& m : c.model.markers) {
      const Eigen::Vector3d p = ws.body_transforms()[static_cast<std::size_t>(m.body)].apply(m.location);
      osim::point_jacobian(ws, m.body, p, j);
      benchmark::DoNotOptimize(j.data());
    }
  }
  state.counters["markers"] = static_cast<double>(c.model.markers.size());
}

BENCHMARK(BM_IK_Gait2354)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IK_HamnerRunning)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IK_HamnerRunning_NoBoundRestart)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IK_RajagopalWalk)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IK_RajagopalWalk_NoBoundRestart)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MarkerJacobians_Hamner);

}  // namespace
