// `osimskin quality MODEL MOTION`: how well each skinning method keeps the body over a motion
// (the measures are frames/quality_report.hpp's); prints the summary, writes the per-frame
// figures.
#include <chrono>

#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/app/input_options.hpp"
#include "osimskin/app/option_error.hpp"
#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/data_dir.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/deform/skin_deformer.hpp"
#include "osimskin/frames/quality_report.hpp"

namespace osimskin::app {

namespace {

struct QualityArgs : InputArgs {
  QualityArgs() { deform = "all"; }
  std::filesystem::path out;
  int every = 10;
};

void run_quality(const QualityArgs& a, const GlobalOptions& g) {
  check_output_paths({{"MODEL", a.model}, {"MOTION", a.motion}, {"--scale-set", a.scale_set}, {"--fit", a.fit}},
                     {{"-o", a.out}});
  const auto t0 = std::chrono::steady_clock::now();
  if (a.every < 1) throw InputError("", "", "--every must be at least 1");
  const Inputs in = load_inputs(a, g);  // no --activations
  const osim::Model& model = in.model;
  const osim::Motion& motion = in.motion;
  const fit::FittedBody& body = in.body;
  std::filesystem::path data_dir;
  try {
    data_dir = resolve_data_dir(g.data_dir);
  } catch (const InputError&) {
    // Bone meshes beside the model still load.
  }
  const frames::QualityBones bones = frames::quality_bones(model, a.model.parent_path(), g.geometry_dirs, data_dir);
  frames::QualityOptions options;
  options.methods =
      a.deform == "all" ? std::vector<std::string>{"lbs", "dqs", "scape"} : std::vector<std::string>{a.deform};
  options.volume = for_option("--volume", [&] { return deform::parse_volume_mode(a.volume); });
  options.contact = for_option("--contact", [&] { return deform::parse_contact_mode(a.contact); });
  options.every = static_cast<std::size_t>(a.every);
  options.model_label = a.model.string();
  options.progress = !g.quiet && !g.json;
  options.say = [&](const std::string& line) { say(g, line); };
  options.warn = [&](const std::string& line) { warn(g, line); };
  const frames::QualityReport report = frames::quality_report(model, body, motion, bones, options);
  const std::vector<std::string>& methods = options.methods;
  const nlohmann::json& summary = report.result["summary"];
  const nlohmann::json& per_frame = report.per_frame;
  nlohmann::json result = report.result;
  result["motion"] = a.motion.string();
  result["subdivided"] = a.subdivide;
  result["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.out.empty()) {
    nlohmann::json full = result;
    full["per_frame"] = per_frame;
    write_file_atomically(a.out, [&](std::ostream& out) {
      out << full.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    });
  }
  if (g.json) {
    nlohmann::json j = result;
    // The flat fields, for the first method asked for.
    for (const char* key :
         {"volume_change_max", "bone_containment_min", "self_intersections_max", "foot_sole_error_max_m",
          "region_volume_change_max", "joint_cross_section_min_ratio", "candy_wrapper_min_ratio"}) {
      j[key] = summary[methods.front()][key];
    }
    j["per_frame"] = per_frame[methods.front()];
    print_json(j);
  }
}

}  // namespace

void add_quality(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("quality", "Measure how each skinning method keeps the body over a motion");
  auto a = std::make_shared<QualityArgs>();
  add_input_options(*cmd, *a, {.activations = false, .deform = false});
  cmd->add_option("--deform", a->deform, "lbs, dqs, scape or all (default)")
      ->check(CLI::IsMember({"lbs", "dqs", "scape", "all"}));
  cmd->add_option("--every", a->every, "Measure every N-th frame")->capture_default_str();
  cmd->add_option("-o,--output", a->out, "Write the per-frame figures of every method (JSON)");
  cmd->callback([a, &g] { run_quality(*a, g); });
}

}  // namespace osimskin::app
