// `osimskin muscles MODEL MOTION --lengths OUT.sto`: muscle-tendon path lengths per frame, as
// OpenSim's MuscleAnalysis Length output (straight segments between the active path points).
#include <chrono>

#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/progress.hpp"
#include "osimskin/io/storage.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::app {

namespace {

struct MusclesArgs {
  std::filesystem::path model, motion, scale_set, lengths_out;
  bool degrees = false, radians = false;
};

void run_muscles(const MusclesArgs& a, const GlobalOptions& g) {
  const auto t0 = std::chrono::steady_clock::now();
  const osim::Model model = load_model(a.model, a.scale_set);
  if (model.muscles.empty()) throw InputError(a.model.string(), "", "the model has no muscles (no force with a GeometryPath)");
  if (a.motion.empty()) throw InputError("", "", "muscles: give a MOTION to compute lengths over");
  const osim::Motion motion = load_motion(model, a.motion, a.degrees, a.radians, g);
  io::Table lengths;
  lengths.name = "Length";
  lengths.header_in_degrees = false;
  for (const auto& m : model.muscles) lengths.labels.push_back(m.name);
  lengths.time = motion.time;
  lengths.values.resize(static_cast<Eigen::Index>(motion.frames()), static_cast<Eigen::Index>(model.muscles.size()));
  std::vector<RigidTransform> x(model.bodies.size());
  Progress progress("muscle lengths", motion.frames(), !g.quiet && !g.json);
  for (std::size_t f = 0; f < motion.frames(); ++f) {
    osim::body_transforms(model, motion.frame(f), x);
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      lengths.values(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(m)) =
          osim::muscle_length(model, model.muscles[m], motion.frame(f), x);
    }
    progress.update(f + 1);
  }
  progress.finish();
  if (!a.lengths_out.empty()) {
    io::write_storage(a.lengths_out, lengths);
    say(g, fmt::format("wrote {} ({} muscles, {} frames)", a.lengths_out.string(), model.muscles.size(), motion.frames()));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (g.json) {
    nlohmann::json ranges = nlohmann::json::array();
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      const auto col = lengths.values.col(static_cast<Eigen::Index>(m));
      ranges.push_back({{"name", model.muscles[m].name}, {"min_m", col.minCoeff()}, {"max_m", col.maxCoeff()}});
    }
    print_json({{"frames", motion.frames()}, {"muscles", ranges}, {"lengths", a.lengths_out.string()},
                {"in_degrees", motion.in_degrees}, {"units_decision", motion.units_decision}, {"seconds", seconds}});
  } else if (a.lengths_out.empty()) {
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      const auto col = lengths.values.col(static_cast<Eigen::Index>(m));
      say(g, fmt::format("  {:<24} {:.4f} .. {:.4f} m", model.muscles[m].name, col.minCoeff(), col.maxCoeff()));
    }
  }
}

}  // namespace

void add_muscles(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("muscles", "Muscle path lengths of a model over a motion");
  auto a = std::make_shared<MusclesArgs>();
  cmd->add_option("MODEL", a->model, "OpenSim model (.osim)")->required();
  cmd->add_option("MOTION", a->motion, "Coordinates over time (.mot/.sto)");
  cmd->add_option("--scale-set", a->scale_set, "Apply an OpenSim ScaleSet to the model first");
  cmd->add_option("--lengths", a->lengths_out, "Write one column per muscle: path length (m)");
  cmd->add_flag("--degrees", a->degrees, "The motion's angles are degrees, whatever its header says");
  cmd->add_flag("--radians", a->radians, "The motion's angles are radians, whatever its header says");
  cmd->callback([a, &g] { run_muscles(*a, g); });
}

}  // namespace osimskin::app
