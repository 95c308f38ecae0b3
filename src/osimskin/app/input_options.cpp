#include "osimskin/app/input_options.hpp"

#include <fmt/format.h>

#include "osimskin/app/common.hpp"
#include "osimskin/app/option_error.hpp"
#include "osimskin/deform/skin_deformer.hpp"

namespace osimskin::app {

void add_input_options(CLI::App& cmd, InputArgs& a, const InputOptionSet& set) {
  cmd.add_option("MODEL", a.model, "OpenSim model (.osim)")->required();
  cmd.add_option("MOTION", a.motion, "Coordinates over time (.mot/.sto)")->required();
  if (set.activations) {
    cmd.add_option("--activations", a.activations, "Muscle activations (.sto: Static Optimization, CMC, Moco, states)");
  }
  cmd.add_option("--fit", a.fit, "A fitted body from `osimskin fit` (else the fit runs and is cached)");
  cmd.add_option("--template", a.template_name, "Template for the fit when --fit is not given")
      ->check(CLI::IsMember({"makehuman", "bash"}));
  add_subdivide_flag(cmd, a.subdivide);
  if (set.deform) {
    cmd.add_option("--deform", a.deform, set.deform_help)
        ->check(CLI::IsMember({"lbs", "dqs", "scape"}))
        ->capture_default_str();
  }
  add_volume_option(cmd, a.volume);
  add_contact_option(cmd, a.contact);
  add_model_reading_options(cmd, a);
}

frames::FrameOptions frame_options(const InputArgs& a) {
  frames::FrameOptions o;
  o.method = for_option("--deform", [&] { return deform::parse_method(a.deform); });
  o.volume = for_option("--volume", [&] { return deform::parse_volume_mode(a.volume); });
  o.contact = for_option("--contact", [&] { return deform::parse_contact_mode(a.contact); });
  return o;
}

std::optional<muscle::Activations> load_activations(const osim::Model& model, const InputArgs& a,
                                                    const GlobalOptions& g, bool summary) {
  if (a.activations.empty()) return std::nullopt;
  muscle::Activations act = muscle::read_activations(model, a.activations);
  for (const auto& w : act.warnings) warn(g, summary ? w : a.activations.string() + ": " + w);
  if (summary && !act.missing_muscles.empty()) {
    warn(g, fmt::format("{}: {} of the model's {} muscles have no column and show no activity", a.activations.string(),
                        act.missing_muscles.size(), model.muscles.size()));
  }
  return act;
}

Inputs load_inputs(const InputArgs& a, const GlobalOptions& g) {
  Inputs in;
  in.model = load_model(a.model, a.scale_set);
  in.motion = load_motion(in.model, a.motion, a.degrees, a.radians, g);
  in.activations = load_activations(in.model, a, g, true);
  in.body = load_or_fit(in.model, a.model, a.scale_set, a.fit, a.template_name, g, a.subdivide);
  return in;
}

}  // namespace osimskin::app
