// Rendering a motion to pictures and videos, shared by `osimskin render` and `osimskin demo`:
// the inputs are loaded once (RenderInputs) and rendered to one or more outputs (render_output),
// each an .mp4, a .gif, a .png (one frame) or a folder of numbered PNGs.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "osimskin/app/app.hpp"
#include "osimskin/app/input_options.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/frames/frame_source.hpp"
#include "osimskin/muscle/activations.hpp"
#include "osimskin/osim/bone_meshes.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"
#include "osimskin/render/stage.hpp"

namespace osimskin::app {

struct RenderInputs {
  std::filesystem::path model_file, motion_file, activations_file;
  osim::Model model;
  osim::Motion motion;
  fit::FittedBody body;
  std::optional<muscle::Activations> activations;
  osim::BoneMeshes bones;
  std::optional<MatrixX3dR> generic_template;  // for the stages layout
};

struct RenderSettings {
  int width = 1280, height = 720;
  int samples = 4;                                      // multisample antialiasing
  double fps = 30.0;                                    // output frames per second, resampled by time
  double speed = 1.0;                                   // motion seconds per real second
  std::optional<long> frame;                            // one motion row (a PNG)
  std::optional<std::pair<double, double>> time_range;  // s
  std::optional<std::pair<long, long>> frame_range;     // motion rows, inclusive
  int crf = 20;
  render::StageOptions stage;
  frames::FrameOptions animation;  // parts: set by render_output from the layout
};

// Loads the inputs (load_inputs: model, motion, activations, the fit, subdivided with
// --subdivide), the bone meshes and, with need_template, the generic template (subdivided too).
RenderInputs load_render_inputs(const InputArgs& a, bool need_template, const GlobalOptions& g);

// Renders to `out`; returns a JSON summary (file, frames, size, fps, layout, timings).
nlohmann::json render_output(const RenderInputs& inputs, const RenderSettings& settings,
                             const std::filesystem::path& out, const GlobalOptions& g);

// "WxH" -> (W, H); InputError (where "--size") otherwise.
std::pair<int, int> parse_size(const std::string& text);
// "A:B" -> (A, B) as doubles; InputError (where `option`) otherwise.
std::pair<double, double> parse_range(const std::string& text, const char* option);

}  // namespace osimskin::app
