// The inputs every command that deforms or shows the body reads (render, view, export, quality):
// one set of options, one way to add them to a command, one loader, and what the frame source
// takes from them.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "osimskin/app/app.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/frames/frame_source.hpp"
#include "osimskin/muscle/activations.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::app {

// MODEL MOTION [--activations] [--fit] [--template] [--subdivide] [--deform] [--volume]
// [--contact] [--scale-set] [--degrees] [--radians]. A command's own arguments derive from it.
struct InputArgs {
  std::filesystem::path model, motion, activations, fit, scale_set;
  std::string template_name = "makehuman";
  std::string deform = "dqs", volume = "auto", contact = "auto";
  bool degrees = false, radians = false, subdivide = false;
};

// Which of the input options a command has, and how it words --deform.
struct InputOptionSet {
  bool activations = true;
  bool deform = true;  // false: the command adds its own --deform (quality's "all")
  const char* deform_help = "Skinning: lbs, dqs or scape";
};

// Adds the input options to `cmd` (MODEL and MOTION as its first two arguments).
void add_input_options(CLI::App& cmd, InputArgs& a, const InputOptionSet& set = {});

// The deforming options for the frame source: --deform, --volume, --contact (parts default).
frames::FrameOptions frame_options(const InputArgs& a);

// The activations named by --activations (none when not given), with their warnings said; with
// `summary`, also how many of the model's muscles have no column.
std::optional<muscle::Activations> load_activations(const osim::Model& model, const InputArgs& a,
                                                    const GlobalOptions& g, bool summary);

// Model, motion, activations and the fitted body (read, or fitted and cached, then subdivided
// with --subdivide), in that order, so that a wrong activation file fails before the fit.
struct Inputs {
  osim::Model model;
  osim::Motion motion;
  std::optional<muscle::Activations> activations;
  fit::FittedBody body;
};
Inputs load_inputs(const InputArgs& a, const GlobalOptions& g);

}  // namespace osimskin::app
