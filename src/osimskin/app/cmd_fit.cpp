// `osimskin fit MODEL -o FIT`: the body template fitted to a model with no hand work (shape,
// per-segment scale, rest pose by inverse kinematics), written for the later commands.
#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/app/option_error.hpp"
#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/data_dir.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/fit/fit.hpp"
#include "osimskin/fit/fit_file.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::app {

namespace {

struct FitArgs {
  std::filesystem::path model, scale_set, body_map, out, report, obj;
  std::string template_name = "makehuman";
  bool no_shape = false;
  bool no_refine = false;
  int holdout = 0;
};

// The rest skin (object "skin"), then one-vertex objects: "marker:<name>" (the model's marker at
// q0), "skin_marker:<name>" (its point on the skin), "joint:<name>" (the model's centre at q0).
void write_fit_obj(const std::filesystem::path& file, const osim::Model& model, const fit::FitResult& r) {
  const auto x = osim::body_transforms(model, r.body.q0);
  write_file_atomically(file, [&](std::ostream& out) {
    out << "# osimskin fit of " << model.name << " (" << r.body.template_name
        << " template), metres, OpenSim axes\no skin\n";
    for (Eigen::Index v = 0; v < r.body.rest_vertices.rows(); ++v) {
      out << fmt::format("v {:.6f} {:.6f} {:.6f}\n", r.body.rest_vertices(v, 0), r.body.rest_vertices(v, 1),
                         r.body.rest_vertices(v, 2));
    }
    for (Eigen::Index f = 0; f < r.body.triangles.rows(); ++f) {
      out << "f " << r.body.triangles(f, 0) + 1 << ' ' << r.body.triangles(f, 1) + 1 << ' '
          << r.body.triangles(f, 2) + 1 << '\n';
    }
    Eigen::Index next = r.body.rest_vertices.rows() + 1;
    auto point = [&](const std::string& name, const Eigen::Vector3d& p) {
      out << "o " << name << fmt::format("\nv {:.6f} {:.6f} {:.6f}\np {}\n", p.x(), p.y(), p.z(), next++);
    };
    for (std::size_t i = 0; i < model.markers.size(); ++i) {
      point("marker:" + model.markers[i].name, x[model.markers[i].body].apply(model.markers[i].location));
      if (r.internal_markers[i].empty()) point("skin_marker:" + model.markers[i].name, r.virtual_markers[i].second);
    }
    for (const auto& c : r.correspondences) point("joint:" + c.name, x[c.body].apply(c.body_point));
  });
}

void run_fit(const FitArgs& a, const GlobalOptions& g) {
  check_output_paths({{"MODEL", a.model}, {"--scale-set", a.scale_set}, {"--body-map", a.body_map}},
                     {{"-o", a.out}, {"--report", a.report}, {"--obj", a.obj}});
  const osim::Model model = load_model(a.model, a.scale_set);
  fit::FitOptions options;
  options.template_name = a.template_name;
  options.fit_shape = !a.no_shape;
  options.refine_skin = !a.no_refine;
  options.holdout_folds = a.holdout;
  options.data_dir = for_option("--data", [&] { return resolve_data_dir(g.data_dir); });
  if (!a.body_map.empty()) options.body_map_file = a.body_map;
  const fit::FitResult result = fit::fit_body(model, options);
  fit::write_fit(a.out, result.body, result.report);
  if (!a.report.empty()) {
    write_file_atomically(a.report, [&](std::ostream& out) {
      out << result.report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    });
  }
  if (!a.obj.empty()) write_fit_obj(a.obj, model, result);
  const auto& r = result.report;
  if (g.json) {
    nlohmann::json summary = r;
    summary["markers"].erase("per_marker");
    summary["output"] = a.out.string();
    print_json(summary);
    return;
  }
  say(g, fmt::format("fitted the {} template to {} in {:.2f} s -> {}", r["template"].get<std::string>(), model.name,
                     r["seconds"].get<double>(), a.out.string()));
  say(g, fmt::format("  markers: RMSE {:.1f} mm, max {:.1f} mm, skin distance {:.1f} .. {:.1f} mm ({} markers)",
                     1e3 * r["markers"]["rmse_m"].get<double>(), 1e3 * r["markers"]["max_m"].get<double>(),
                     1e3 * r["markers"]["skin_distance_min_m"].get<double>(),
                     1e3 * r["markers"]["skin_distance_max_m"].get<double>(), r["markers"]["count"].get<int>()));
  if (r.contains("skin_refinement")) {
    const auto& sr = r["skin_refinement"];
    say(g,
        fmt::format("  skin refined: moved up to {:.1f} mm (RMS {:.1f} mm), bone samples inside {:.1f} % -> {:.1f} %",
                    1e3 * sr["max_displacement_m"].get<double>(), 1e3 * sr["rms_displacement_m"].get<double>(),
                    100.0 * sr["bones_inside_before"].get<double>(), 100.0 * sr["bones_inside_after"].get<double>()));
    if (sr.contains("holdout")) {
      const auto& h = sr["holdout"];
      say(g, fmt::format("  held-out markers ({} folds): RMS skin distance {:.1f} mm, {:.1f} .. {:.1f} mm",
                         h["folds"].get<int>(), 1e3 * h["rmse_m"].get<double>(),
                         1e3 * h["skin_distance_min_m"].get<double>(), 1e3 * h["skin_distance_max_m"].get<double>()));
    }
  }
  std::string joints;
  for (const auto& j : r["joint_centers"])
    joints += fmt::format(" {} {:.1f}", j["name"].get<std::string>(), 1e3 * j["distance_m"].get<double>());
  say(g, "  joint centres (mm):" + joints);
  say(g, fmt::format("  height {:.3f} m (skeleton {})", r["height_m"].get<double>(),
                     r["skeleton_height_m"].is_null() ? std::string("unknown")
                                                      : fmt::format("{:.3f} m", r["skeleton_height_m"].get<double>())));
  for (const auto& n : r["body_map_notes"]) say(g, "  note: " + n.get<std::string>());
}

}  // namespace

void add_fit(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("fit", "Fit the body template to a model (shape, scale, rest pose)");
  auto a = std::make_shared<FitArgs>();
  cmd->add_option("MODEL", a->model, "OpenSim model (.osim)")->required();
  cmd->add_option("-o,--output", a->out, "The fitted body file to write")->required();
  cmd->add_option("--template", a->template_name, "Body template: makehuman (default) or bash")
      ->check(CLI::IsMember({"makehuman", "bash"}));
  cmd->add_option("--scale-set", a->scale_set, "Apply an OpenSim ScaleSet to the model first");
  cmd->add_option("--body-map", a->body_map,
                  "JSON overrides of the body mapping: {\"bodies\": {\"<body>\": [\"<bone>\", ...]}}");
  cmd->add_flag("--no-shape", a->no_shape, "Keep the template's default shape (no shape-target fit)");
  cmd->add_flag(
      "--no-refine", a->no_refine,
      "Keep the shaped and scaled template's skin (no smooth refinement onto the markers and over the bones)");
  cmd->add_option("--holdout", a->holdout,
                  "Also report where the markers end up when the skin is refined without them (K folds)")
      ->check(CLI::Range(2, 50));
  cmd->add_option("--report", a->report, "Write the fit report (JSON)");
  cmd->add_option(
      "--obj", a->obj,
      "Write the fitted skin in its rest pose as OBJ, with the model's markers, the skin markers and the joint centres as point objects");
  cmd->callback([a, &g] { run_fit(*a, g); });
}

}  // namespace osimskin::app
