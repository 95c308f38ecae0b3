// `osimskin ik MODEL MARKERS.trc [--setup SETUP.xml] -o OUT.mot [--errors ERRORS.sto]
// [--time FROM:TO]`: inverse kinematics as OpenSim's InverseKinematicsTool computes it (weighted
// least squares of marker errors, coordinate tasks, locked/clamped/coupled coordinates), written
// in OpenSim's IK output format.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <tuple>

#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/core/progress.hpp"
#include "osimskin/io/storage.hpp"
#include "osimskin/io/trc.hpp"
#include "osimskin/osim/ik.hpp"

namespace osimskin::app {

namespace {

struct IKArgs {
  std::filesystem::path model, markers, setup, motion_out, errors_out;
  std::string time;
};

// "FROM:TO" in seconds; either side may be empty (open).
std::pair<double, double> parse_time_range(const std::string& text, double start, double end) {
  const auto colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos) {
    throw InputError("", "--time", fmt::format("expected FROM:TO in seconds (e.g. 0.4:1.6), got \"{}\"", text));
  }
  const std::string_view from = trim(std::string_view(text).substr(0, colon));
  const std::string_view to = trim(std::string_view(text).substr(colon + 1));
  if (!from.empty()) {
    const auto v = parse_double(from);
    if (!v || !std::isfinite(*v)) throw InputError("", "--time", fmt::format("FROM is not a number: \"{}\"", from));
    start = *v;
  }
  if (!to.empty()) {
    const auto v = parse_double(to);
    if (!v || !std::isfinite(*v)) throw InputError("", "--time", fmt::format("TO is not a number: \"{}\"", to));
    end = *v;
  }
  if (!(start <= end)) throw InputError("", "--time", fmt::format("FROM ({}) is after TO ({})", start, end));
  return {start, end};
}

void run_ik(const IKArgs& a, const GlobalOptions& g) {
  check_output_paths({{"MODEL", a.model}, {"MARKERS", a.markers}, {"--setup", a.setup}},
                     {{"-o", a.motion_out}, {"--errors", a.errors_out}});
  const auto t0 = std::chrono::steady_clock::now();
  osim::IKSetup setup;
  if (!a.setup.empty()) {
    setup = osim::read_ik_setup(a.setup);
    if (!setup.marker_file.empty() &&
        std::filesystem::weakly_canonical(setup.marker_file) != std::filesystem::weakly_canonical(a.markers)) {
      say(g, fmt::format("note: the setup names marker_file {}; solving {} as given", setup.marker_file.string(),
                         a.markers.string()));
    }
  }
  if (!a.time.empty())
    std::tie(setup.time_start, setup.time_end) = parse_time_range(a.time, setup.time_start, setup.time_end);

  const osim::Model model = load_model(a.model, {});
  const io::MarkerTable trc = io::read_trc(a.markers);
  for (const auto& w : trc.warnings) warn(g, a.markers.string() + ": " + w);
  if (trc.frames() == 0) throw InputError(a.markers.string(), "", "the marker file has no frames");

  osim::IKSolver solver(model, trc, setup);
  for (const auto& w : solver.warnings()) warn(g, w);
  const auto [first, last] = solver.frame_range(setup.time_start, setup.time_end);
  say(g, fmt::format("{}: {} markers tracked, {} of {} coordinates free, {} coordinate task(s); frames {}..{} "
                     "({:.4g} .. {:.4g} s)",
                     model.name.empty() ? a.model.string() : model.name, solver.markers().size(),
                     solver.free_coordinates().size(), model.dof(), solver.coordinate_goals().size(), first, last,
                     trc.time[first], trc.time[last]));

  Progress progress("ik", last - first + 1, !g.quiet && !g.json);
  const osim::IKRun run = osim::solve_range(solver, setup.time_start, setup.time_end, &progress);
  progress.finish();

  io::write_storage(a.motion_out, osim::ik_motion_table(model, run));
  say(g, fmt::format("wrote {} ({} frames, {} coordinates, degrees)", a.motion_out.string(), run.frames.size(),
                     model.dof()));
  if (!a.errors_out.empty()) {
    io::write_storage(a.errors_out, osim::ik_errors_table(run));
    say(g, fmt::format("wrote {} (total_squared_error, marker_error_RMS, marker_error_max; m)", a.errors_out.string()));
  }

  double rms_sum = 0.0, rms_max = 0.0, max_max = 0.0, iterations = 0.0;
  std::size_t worst = 0, unconverged = 0, restarted = 0;
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    const auto& r = run.frames[f];
    rms_sum += r.rms_error;
    rms_max = std::max(rms_max, r.rms_error);
    if (r.max_error > max_max) {
      max_max = r.max_error;
      worst = f;
    }
    iterations += r.iterations;
    unconverged += r.converged ? 0 : 1;
    restarted += r.restarted ? 1 : 0;
  }
  const double frames = static_cast<double>(run.frames.size());
  const auto& worst_frame = run.frames[worst];
  const std::string worst_marker =
      worst_frame.max_marker >= 0 ? solver.markers()[static_cast<std::size_t>(worst_frame.max_marker)].name : "";
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double fps = run.seconds > 0 ? frames / run.seconds : 0.0;
  if (unconverged) warn(g, fmt::format("{} frame(s) stopped at the iteration limit before converging", unconverged));
  say(g, fmt::format("marker error RMS: mean {:.4g} m, max {:.4g} m; largest marker error {:.4g} m ({} at {:.4g} s); "
                     "{:.0f} frames/s",
                     rms_sum / frames, rms_max, max_max, worst_marker, run.time[worst], fps));
  if (g.json) {
    nlohmann::json markers = nlohmann::json::array();
    for (const auto& m : solver.markers()) markers.push_back({{"name", m.name}, {"weight", m.weight}});
    nlohmann::json outputs = {{"motion", a.motion_out.string()}};
    if (!a.errors_out.empty()) outputs["errors"] = a.errors_out.string();
    print_json({{"model", model.name},
                {"markers_file", a.markers.string()},
                {"setup", a.setup.string()},
                {"frames", run.frames.size()},
                {"time_start", run.time.front()},
                {"time_end", run.time.back()},
                {"markers", markers},
                {"coordinates", model.dof()},
                {"free_coordinates", solver.free_coordinates().size()},
                {"coordinate_tasks", solver.coordinate_goals().size()},
                {"rms_error_mean", rms_sum / frames},
                {"rms_error_max", rms_max},
                {"max_error_max", max_max},
                {"max_error_marker", worst_marker},
                {"max_error_time", run.time[worst]},
                {"iterations_mean", iterations / frames},
                {"unconverged_frames", unconverged},
                {"restarted_frames", restarted},  // a bound restart found a lower minimum (osim/pose_solver.hpp)
                {"warnings", solver.warnings()},
                {"outputs", outputs},
                {"seconds", seconds},
                {"solve_seconds", run.seconds},
                {"frames_per_second", fps}});
  }
}

}  // namespace

void add_ik(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("ik", "Inverse kinematics from marker trajectories, as OpenSim's IK tool computes it");
  auto a = std::make_shared<IKArgs>();
  cmd->add_option("MODEL", a->model, "OpenSim model with markers (.osim)")->required();
  cmd->add_option("MARKERS", a->markers, "Marker trajectories (.trc, mm or m)")->required();
  cmd->add_option("--setup", a->setup,
                  "OpenSim IK setup (Setup_IK.xml): marker weights, coordinate tasks, coordinate_file, time_range");
  cmd->add_option("-o,--output", a->motion_out, "Write the coordinates here (.mot, OpenSim's IK format, degrees)")
      ->required();
  cmd->add_option("--errors", a->errors_out,
                  "Write OpenSim's marker errors here (.sto: total_squared_error, marker_error_RMS, marker_error_max)");
  cmd->add_option("--time", a->time, "Time range FROM:TO in seconds (either may be empty); overrides the setup's");
  cmd->callback([a, &g] { run_ik(*a, g); });
}

}  // namespace osimskin::app
