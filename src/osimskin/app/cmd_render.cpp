// `osimskin render MODEL MOTION [--activations ACT] [--fit FIT] -o OUT`: the skin (and the
// OpenSim-style skeleton) rendered headless to an MP4, a GIF, a PNG or a folder of PNGs.
#include <optional>

#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/app/input_options.hpp"
#include "osimskin/app/option_error.hpp"
#include "osimskin/app/render_job.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/render/camera.hpp"

namespace osimskin::app {

namespace {

struct RenderArgs : InputArgs {
  std::filesystem::path out;
  std::string size = "1280x720", layout = "side-by-side", camera = "follow";
  std::string time, frames, muscles, colour_mode = "map", colour_map = "heat", scale = "force";
  double fps = 30.0, speed = 1.0, max_measure = 14000.0, max_dist = 0.08;
  std::optional<long> frame;  // any value given, negative ones too, is checked against the motion
  int crf = 20, samples = 4;
  bool falloff = false, markers = false, joints = false, no_legend = false, no_caption = false;
};

RenderSettings settings_from(const RenderArgs& a, const osim::Model& model) {
  RenderSettings s;
  std::tie(s.width, s.height) = parse_size(a.size);
  s.fps = a.fps;
  s.speed = a.speed;
  s.crf = a.crf;
  s.samples = a.samples;
  if (a.frame) s.frame = *a.frame;
  if (!a.time.empty()) s.time_range = parse_range(a.time, "--time");
  if (!a.frames.empty()) {
    const auto r = parse_range(a.frames, "--frames");
    s.frame_range = std::pair<long, long>(static_cast<long>(r.first), static_cast<long>(r.second));
  }
  s.stage.layout = for_option("--layout", [&] { return render::parse_layout(a.layout); });
  s.stage.camera = for_option("--camera", [&] { return render::parse_camera_spec(a.camera); });
  s.stage.markers = a.markers;
  s.stage.joint_centres = a.joints;
  s.stage.legend = !a.no_legend;
  s.stage.caption = !a.no_caption;
  s.animation = frame_options(a);
  s.animation.areas.max_distance = a.max_dist;
  s.animation.areas.falloff = a.falloff;
  s.animation.intensity.max_measure = a.max_measure;
  s.animation.intensity.scale =
      a.scale == "activation" ? muscle::IntensityScale::activation : muscle::IntensityScale::force;
  s.animation.colours.mode = a.colour_mode == "paper" ? muscle::ColourMode::paper : muscle::ColourMode::map;
  s.animation.colours.map = a.colour_map;
  muscle::colour_map(a.colour_map);  // an unknown name fails here, before any work
  if (!a.muscles.empty())
    s.animation.shown_muscles = for_option("--muscles", [&] { return muscle::select_muscles(model, a.muscles); });
  return s;
}

void run_render(const RenderArgs& a, const GlobalOptions& g) {
  check_output_paths({{"MODEL", a.model},
                      {"MOTION", a.motion},
                      {"--activations", a.activations},
                      {"--fit", a.fit},
                      {"--scale-set", a.scale_set}},
                     {{"-o", a.out}});
  if (a.max_measure <= 0.0) throw InputError("", "--max-measure", "C_maxMeasure must be a positive force in N");
  if (a.max_dist <= 0.0) throw InputError("", "--max-dist", "C_maxDist must be a positive distance in m");
  // Options are checked before the (slower) loading.
  (void)for_option("--layout", [&] { return render::parse_layout(a.layout); });
  (void)for_option("--camera", [&] { return render::parse_camera_spec(a.camera); });
  (void)parse_size(a.size);
  const bool stages = a.layout == "stages";
  const RenderInputs in = load_render_inputs(a, stages, g);
  const RenderSettings s = settings_from(a, in.model);
  const nlohmann::json j = render_output(in, s, a.out, g);
  if (g.json) print_json(j);
}

}  // namespace

void add_render(CLI::App& app, GlobalOptions& g) {
  auto* cmd =
      app.add_subcommand("render", "Render the skin (and skeleton) headless to .mp4, .gif, .png or a folder of PNGs");
  auto a = std::make_shared<RenderArgs>();
  add_input_options(*cmd, *a);
  cmd->add_option("-o,--output", a->out, "Output: .mp4 (H.264), .gif, .png (one frame), or a folder for numbered PNGs")
      ->required();
  cmd->add_option("--layout", a->layout, "skin, side-by-side, overlay, trail, stages or front+side")
      ->capture_default_str();
  cmd->add_option("--camera", a->camera, "front, side, back, top, follow, or AZ,EL[,DIST] (deg, deg, m)")
      ->capture_default_str();
  cmd->add_option("--size", a->size, "Picture size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--fps", a->fps, "Output frames per second (the motion is resampled by time)")->capture_default_str();
  cmd->add_option("--speed", a->speed, "Playback speed (2 = twice as fast)")->capture_default_str();
  cmd->add_option("--frame", a->frame, "One motion row (0-based), for a .png");
  cmd->add_option("--frames", a->frames, "Motion rows FROM:TO (inclusive)");
  cmd->add_option("--time", a->time, "Motion time FROM:TO in seconds");
  cmd->add_option("--crf", a->crf, "MP4 quality: x264 constant rate factor (0 lossless .. 51; 18-23 look good)")
      ->check(CLI::Range(0, 51))
      ->capture_default_str();
  cmd->add_option("--samples", a->samples, "Multisample antialiasing samples (1 = off)")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  add_muscle_colour_options(*cmd, *a);
  cmd->add_flag("--markers", a->markers, "Draw the model's markers");
  cmd->add_flag("--joints", a->joints, "Draw the joint centres");
  cmd->add_flag("--no-legend", a->no_legend, "No colour legend");
  cmd->add_flag("--no-caption", a->no_caption, "No time caption");
  cmd->callback([a, &g] { run_render(*a, g); });
}

}  // namespace osimskin::app
