// `osimskin muscles MODEL MOTION --lengths OUT.sto`: muscle-tendon path lengths per frame, as
// OpenSim's MuscleAnalysis Length output (wrapped paths: osim/wrapped_path.hpp).
// `--moment-arms COORD[,COORD] -o DIR`: DIR/MomentArm_<coord>.sto per coordinate, as
// MuscleAnalysis writes them (one column per muscle, m; coupled coordinates follow their
// couplers, as OpenSim's MomentArmSolver has them).
#include <chrono>
#include <sstream>

#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/progress.hpp"
#include "osimskin/io/storage.hpp"
#include "osimskin/muscle/activations.hpp"
#include "osimskin/muscle/areas.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/wrapped_path.hpp"

namespace osimskin::app {

namespace {

struct MusclesArgs {
  std::filesystem::path model, motion, scale_set, lengths_out, activations, fit, areas_out, out_dir;
  std::string moment_arms;
  double max_dist = 0.08;
  bool falloff = false;
  bool degrees = false, radians = false;
};

// --activations: which of the model's muscles the file has, in which naming style, and (with a
// motion) how it lines up with the motion's frames.
void report_activations(const MusclesArgs& a, const osim::Model& model, const GlobalOptions& g) {
  const muscle::Activations act = muscle::read_activations(model, a.activations);
  nlohmann::json j{{"file", a.activations.string()},
                   {"source", act.source},
                   {"excitations", act.excitations},
                   {"matched_muscles", act.matched_muscles},
                   {"missing_muscles", act.missing_muscles},
                   {"unmatched_columns", act.unmatched_columns},
                   {"warnings", act.warnings},
                   {"time_start", act.time.empty() ? 0.0 : act.time.front()},
                   {"time_end", act.time.empty() ? 0.0 : act.time.back()}};
  if (!a.motion.empty()) {
    const osim::Motion motion = load_motion(model, a.motion, false, false, g);
    const muscle::ResampledActivations r = muscle::resample_activations(act, motion.time);
    j["motion_frames"] = motion.frames();
    j["frames_outside"] = r.frames_outside;
    j["nan_values"] = r.nan_values;
    j["clamped_values"] = r.clamped_values;
    for (const auto& w : r.warnings) j["warnings"].push_back(w);
  }
  if (g.json) {
    print_json(j);
    return;
  }
  say(g, fmt::format("{}: {} of {} muscles ({}){}", a.activations.string(), act.matched_muscles.size(),
                     model.muscles.size(), act.source, act.excitations ? ", excitations" : ""));
  if (!act.missing_muscles.empty()) {
    std::string list;
    for (const auto& m : act.missing_muscles) list += (list.empty() ? "" : ", ") + m;
    say(g, "  muscles with no column: " + list);
  }
  if (!act.unmatched_columns.empty()) {
    std::string list;
    for (const auto& c : act.unmatched_columns) list += (list.empty() ? "" : ", ") + c;
    say(g, "  columns that match no muscle: " + list);
  }
  for (const auto& w : j["warnings"]) warn(g, w.get<std::string>());
}

// --areas: each muscle's area of influence on the fitted skin (bind pose), as JSON.
void write_areas(const MusclesArgs& a, const osim::Model& model, const GlobalOptions& g) {
  if (!(a.max_dist > 0.0)) throw InputError("", "", "--max-dist must be a positive distance in metres");
  const fit::FittedBody body = load_or_fit(model, a.model, a.scale_set, a.fit, "makehuman", g);
  muscle::AreaOptions options;
  options.max_distance = a.max_dist;
  options.falloff = a.falloff;
  const auto areas = muscle::muscle_areas(model, body, options);
  nlohmann::json list = nlohmann::json::array();
  std::size_t empty = 0;
  for (std::size_t m = 0; m < areas.size(); ++m) {
    nlohmann::json bodies = nlohmann::json::array();
    for (int b : areas[m].bodies) bodies.push_back(model.bodies[b].name);
    nlohmann::json entry{{"name", model.muscles[m].name}, {"vertices", areas[m].vertices}, {"bodies", bodies}};
    if (a.falloff) entry["weights"] = areas[m].weights;
    list.push_back(entry);
    empty += areas[m].vertices.empty() ? 1 : 0;
  }
  const nlohmann::json out{
      {"max_dist_m", a.max_dist}, {"falloff", a.falloff}, {"vertex_count", body.vertex_count()}, {"muscles", list}};
  write_file_atomically(a.areas_out, [&](std::ostream& o) {
    o << out.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  });
  if (g.json) {
    print_json({{"areas", a.areas_out.string()}, {"muscles", areas.size()}, {"empty", empty}});
  } else {
    say(g, fmt::format("wrote {} ({} muscles, {} with no vertex within {:.3f} m)", a.areas_out.string(), areas.size(),
                       empty, a.max_dist));
  }
}

// The coordinates named in --moment-arms (comma-separated), as model indices.
std::vector<int> moment_arm_coordinates(const MusclesArgs& a, const osim::Model& model) {
  std::vector<int> out;
  std::stringstream list(a.moment_arms);
  for (std::string name; std::getline(list, name, ',');) {
    if (name.empty()) continue;
    const int c = model.coordinate_index(name);
    if (c < 0) throw InputError(a.model.string(), "", "--moment-arms: the model has no coordinate \"" + name + "\"");
    if (model.coordinates[static_cast<std::size_t>(c)].coupler >= 0) {
      throw InputError(
          a.model.string(), "",
          "--moment-arms: \"" + name + "\" is set by a coupler constraint; name its independent coordinate");
    }
    out.push_back(c);
  }
  if (out.empty()) throw InputError("", "", "--moment-arms needs at least one coordinate name");
  if (a.out_dir.empty())
    throw InputError("", "", "--moment-arms needs -o DIR, the folder for the MomentArm_<coord>.sto files");
  return out;
}

io::Table muscle_table(const osim::Model& model, const osim::Motion& motion, std::string name) {
  io::Table t;
  t.name = std::move(name);
  t.header_in_degrees = false;
  for (const auto& m : model.muscles) t.labels.push_back(m.name);
  t.time = motion.time;
  t.values.resize(static_cast<Eigen::Index>(motion.frames()), static_cast<Eigen::Index>(model.muscles.size()));
  return t;
}

void run_muscles(const MusclesArgs& a, const GlobalOptions& g) {
  check_output_paths({{"MODEL", a.model},
                      {"MOTION", a.motion},
                      {"--scale-set", a.scale_set},
                      {"--activations", a.activations},
                      {"--fit", a.fit}},
                     {{"--lengths", a.lengths_out}, {"--areas", a.areas_out}});
  const auto t0 = std::chrono::steady_clock::now();
  const osim::Model model = load_model(a.model, a.scale_set);
  if (model.muscles.empty())
    throw InputError(a.model.string(), "", "the model has no muscles (no force with a GeometryPath)");
  if (!a.activations.empty()) {
    report_activations(a, model, g);
    return;
  }
  if (!a.areas_out.empty()) {
    write_areas(a, model, g);
    return;
  }
  if (a.motion.empty()) throw InputError("", "", "muscles: give a MOTION to compute lengths over");
  const std::vector<int> arm_coords = a.moment_arms.empty() ? std::vector<int>{} : moment_arm_coordinates(a, model);
  const osim::Motion motion = load_motion(model, a.motion, a.degrees, a.radians, g);
  io::Table lengths = muscle_table(model, motion, "Length");
  std::vector<io::Table> arms;
  for (int c : arm_coords)
    arms.push_back(muscle_table(model, motion, "MomentArm_" + model.coordinates[static_cast<std::size_t>(c)].name));
  std::vector<RigidTransform> x(model.bodies.size());
  osim::WrappedPath path;
  osim::MomentArmScratch scratch;
  Progress progress(arm_coords.empty() ? "muscle lengths" : "muscle lengths and moment arms", motion.frames(),
                    !g.quiet && !g.json);
  for (std::size_t f = 0; f < motion.frames(); ++f) {
    const double* q = motion.frame(f);
    osim::body_transforms(model, q, x);
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      osim::compute_wrapped_path(model, model.muscles[m], q, x, path);
      const auto row = static_cast<Eigen::Index>(f), col = static_cast<Eigen::Index>(m);
      lengths.values(row, col) = path.length;
      for (std::size_t k = 0; k < arm_coords.size(); ++k) {
        arms[k].values(row, col) = osim::moment_arm(model, model.muscles[m], path, q, arm_coords[k], scratch);
      }
    }
    progress.update(f + 1);
  }
  progress.finish();
  if (!a.lengths_out.empty()) {
    io::write_storage(a.lengths_out, lengths);
    say(g,
        fmt::format("wrote {} ({} muscles, {} frames)", a.lengths_out.string(), model.muscles.size(), motion.frames()));
  }
  std::vector<std::string> arm_files;
  if (!arms.empty()) std::filesystem::create_directories(a.out_dir);
  for (const io::Table& t : arms) {
    arm_files.push_back((a.out_dir / (t.name + ".sto")).string());
    io::write_storage(arm_files.back(), t);
    say(g, fmt::format("wrote {} ({} muscles, {} frames)", arm_files.back(), model.muscles.size(), motion.frames()));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (g.json) {
    nlohmann::json ranges = nlohmann::json::array();
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      const auto col = lengths.values.col(static_cast<Eigen::Index>(m));
      ranges.push_back({{"name", model.muscles[m].name}, {"min_m", col.minCoeff()}, {"max_m", col.maxCoeff()}});
    }
    print_json({{"frames", motion.frames()},
                {"muscles", ranges},
                {"lengths", a.lengths_out.string()},
                {"moment_arms", arm_files},
                {"in_degrees", motion.in_degrees},
                {"units_decision", motion.units_decision},
                {"seconds", seconds}});
  } else if (a.lengths_out.empty() && arms.empty()) {
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      const auto col = lengths.values.col(static_cast<Eigen::Index>(m));
      say(g, fmt::format("  {:<24} {:.4f} .. {:.4f} m", model.muscles[m].name, col.minCoeff(), col.maxCoeff()));
    }
  }
}

}  // namespace

void add_muscles(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("muscles", "Muscle path lengths and moment arms of a model over a motion");
  auto a = std::make_shared<MusclesArgs>();
  cmd->add_option("MODEL", a->model, "OpenSim model (.osim)")->required();
  cmd->add_option("MOTION", a->motion, "Coordinates over time (.mot/.sto)");
  cmd->add_option("--scale-set", a->scale_set, "Apply an OpenSim ScaleSet to the model first");
  cmd->add_option("--lengths", a->lengths_out, "Write one column per muscle: path length (m), wrapping included");
  cmd->add_option("--moment-arms", a->moment_arms,
                  "COORD[,COORD]: write DIR/MomentArm_<coord>.sto per coordinate, one column per muscle (m), as "
                  "OpenSim's MuscleAnalysis (needs -o DIR)");
  cmd->add_option("-o,--output", a->out_dir,
                  "With --moment-arms: the folder to write the MomentArm_<coord>.sto files in");
  cmd->add_option("--areas", a->areas_out,
                  "Write each muscle's area of influence on the fitted skin (JSON); no motion needed");
  cmd->add_option("--fit", a->fit, "With --areas: a fitted body from `osimskin fit` (else the fit runs and is cached)");
  cmd->add_option("--max-dist", a->max_dist, "With --areas: C_maxDist, the area's reach from the muscle path (m)")
      ->capture_default_str();
  cmd->add_flag("--falloff", a->falloff,
                "With --areas: a smooth falloff with distance instead of a hard edge (weights in the JSON)");
  cmd->add_option(
      "--activations", a->activations,
      "Report which muscles an activation file (.sto: Static Optimization, CMC/forward states, Moco, controls) "
      "matches and, with MOTION, how its times line up");
  cmd->add_flag("--degrees", a->degrees, "The motion's angles are degrees, whatever its header says");
  cmd->add_flag("--radians", a->radians, "The motion's angles are radians, whatever its header says");
  cmd->callback([a, &g] { run_muscles(*a, g); });
}

}  // namespace osimskin::app
