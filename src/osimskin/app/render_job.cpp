#include "osimskin/app/render_job.hpp"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "osimskin/app/common.hpp"
#include "osimskin/core/data_dir.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/core/progress.hpp"
#include "osimskin/fit/fit.hpp"
#include "osimskin/frames/subject_bounds.hpp"
#include "osimskin/geometry/subdivide.hpp"
#include "osimskin/render/gl_context.hpp"
#include "osimskin/render/image_writer.hpp"
#include "osimskin/render/renderer.hpp"
#include "osimskin/render/video_writer.hpp"

namespace osimskin::app {

namespace {

using Clock = std::chrono::steady_clock;

constexpr double kMaxFps = 1000.0, kMinSpeed = 1e-3, kMaxSpeed = 1e3;
constexpr double kMaxOutputFrames = 1e6;  // 9 hours at 30 frames/s

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

enum class OutputKind { mp4, gif, png, folder };

OutputKind output_kind(const std::filesystem::path& out) {
  const std::string ext = out.extension().string();
  if (ext == ".mp4") return OutputKind::mp4;
  if (ext == ".gif") return OutputKind::gif;
  if (ext == ".png") return OutputKind::png;
  if (ext.empty()) return OutputKind::folder;
  throw InputError(out.string(), "", "expected an output ending in .mp4, .gif or .png, or a folder for numbered PNGs");
}

// The motion times to show, from the options: one frame, a range of rows or of seconds, or the
// whole motion, resampled at fps (times speed).
std::vector<double> output_times(const osim::Motion& motion, const RenderSettings& s,
                                 const std::filesystem::path& motion_file) {
  const double first = motion.time.front(), last = motion.time.back();
  const auto row = [&](long r, const char* option) {
    if (r < 0 || static_cast<std::size_t>(r) >= motion.frames()) {
      throw InputError(motion_file.string(), option,
                       fmt::format("frame {} is outside the motion (frames 0 .. {})", r, motion.frames() - 1));
    }
    return motion.time[static_cast<std::size_t>(r)];
  };
  if (s.frame) return {row(*s.frame, "--frame")};
  double start = first, end = last;
  if (s.frame_range) {
    start = row(s.frame_range->first, "--frames");
    end = row(s.frame_range->second, "--frames");
  } else if (s.time_range) {
    start = s.time_range->first;
    end = s.time_range->second;
    if (end < first || start > last) {
      throw InputError(
          motion_file.string(), "--time",
          fmt::format("{:g}:{:g} s does not overlap the motion ({:g} .. {:g} s)", start, end, first, last));
    }
    start = std::max(start, first);
    end = std::min(end, last);
  }
  if (end < start) throw InputError("", s.frame_range ? "--frames" : "--time", "the range ends before it starts");
  // Bounded so that a mistyped rate or speed is refused, not rendered until memory runs out.
  if (!(s.fps > 0.0 && s.fps <= kMaxFps)) {
    throw InputError("", "--fps", fmt::format("{} is not a rate in (0, {:g}] frames per second", s.fps, kMaxFps));
  }
  if (!(s.speed >= kMinSpeed && s.speed <= kMaxSpeed)) {
    throw InputError("", "--speed",
                     fmt::format("{} is not a playback speed in [{:g}, {:g}]", s.speed, kMinSpeed, kMaxSpeed));
  }
  const double frames = std::floor((end - start) * s.fps / s.speed) + 1.0;
  if (frames > kMaxOutputFrames) {
    throw InputError("", "--fps",
                     fmt::format("{:g} s at {:g} frames/s and speed {:g} makes {:.0f} output frames; at most {:g} are "
                                 "rendered (lower --fps, raise --speed or give --time)",
                                 end - start, s.fps, s.speed, frames, kMaxOutputFrames));
  }
  return frames::sample_times(start, end, s.fps, s.speed);
}

}  // namespace

std::pair<int, int> parse_size(const std::string& text) {
  const auto x = text.find_first_of("xX");
  const auto w = x == std::string::npos ? std::nullopt : parse_double(text.substr(0, x));
  const auto h = x == std::string::npos ? std::nullopt : parse_double(text.substr(x + 1));
  if (!w || !h || *w < 16 || *h < 16 || *w > 7680 || *h > 4320 || *w != std::floor(*w) || *h != std::floor(*h)) {
    throw InputError("", "--size",
                     fmt::format("'{}' is not a picture size: expected WIDTHxHEIGHT in pixels, "
                                 "16x16 to 7680x4320, such as 1280x720",
                                 text));
  }
  return {static_cast<int>(*w), static_cast<int>(*h)};
}

std::pair<double, double> parse_range(const std::string& text, const char* option) {
  const auto colon = text.find(':');
  const auto a = colon == std::string::npos ? std::nullopt : parse_double(text.substr(0, colon));
  const auto b = colon == std::string::npos ? std::nullopt : parse_double(text.substr(colon + 1));
  if (!a || !b || !std::isfinite(*a) || !std::isfinite(*b)) {
    throw InputError("", option, fmt::format("'{}' is not a range: expected FROM:TO", text));
  }
  return {*a, *b};
}

RenderInputs load_render_inputs(const InputArgs& a, bool need_template, const GlobalOptions& g) {
  RenderInputs in;
  in.model_file = a.model;
  in.motion_file = a.motion;
  in.activations_file = a.activations;
  Inputs loaded = load_inputs(a, g);
  in.model = std::move(loaded.model);
  in.motion = std::move(loaded.motion);
  in.activations = std::move(loaded.activations);
  in.body = std::move(loaded.body);
  const std::filesystem::path& model_file = a.model;
  const std::string& template_name = a.template_name;
  const bool subdivide = a.subdivide;
  std::filesystem::path data_dir;
  try {
    data_dir = resolve_data_dir(g.data_dir);
  } catch (const InputError&) {
    // Bone meshes beside the model still load.
  }
  in.bones = osim::load_bone_meshes(in.model, model_file.parent_path(), g.geometry_dirs, data_dir);
  if (!in.bones.missing.empty()) {
    warn(g, fmt::format("{} bone mesh(es) not found (first: {}); use --geometry DIR", in.bones.missing.size(),
                        in.bones.missing.front()));
  }
  if (need_template && !data_dir.empty()) {
    fit::FitOptions options;
    options.template_name = template_name;
    options.data_dir = data_dir;
    const body::BodyTemplate t = fit::load_template(options);
    // The stages layout shows it on the body's triangles: subdivided the same way.
    in.generic_template = subdivide ? geometry::loop_subdivide(t.vertices, t.triangles).vertices : t.vertices;
  }
  return in;
}

nlohmann::json render_output(const RenderInputs& in, const RenderSettings& settings, const std::filesystem::path& out,
                             const GlobalOptions& g) {
  const auto started = Clock::now();
  const OutputKind kind = output_kind(out);
  if (kind == OutputKind::folder) {
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) throw InputError(out.string(), "", "cannot create the output folder: " + ec.message());
  } else if (!out.parent_path().empty() && !std::filesystem::is_directory(out.parent_path())) {
    throw InputError(out.string(), "", "the output folder does not exist");
  }
  RenderSettings s = settings;
  std::vector<double> times = output_times(in.motion, s, in.motion_file);
  const bool trail_picture = kind == OutputKind::png && s.stage.layout == render::Layout::trail && !s.frame;
  if (kind == OutputKind::png && times.size() > 1 && !trail_picture) {
    throw InputError(out.string(), "",
                     "a .png holds one frame: give --frame N (or --time T:T), or a folder for numbered PNGs");
  }
  if (trail_picture) {
    // One picture of the whole range: the frames at the trail's interval, superimposed.
    s.stage.trail_ghosts =
        std::clamp(static_cast<int>((times.back() - times.front()) / s.stage.trail_interval) + 1, 2, 24);
  }

  s.animation.parts = {};
  s.animation.parts.stage_skins = s.stage.layout == render::Layout::stages;
  frames::FrameSource animation(in.model, in.body, in.motion, in.activations ? &*in.activations : nullptr, times,
                                s.animation);
  for (const auto& w : animation.activations().warnings) warn(g, w);
  if (animation.has_activations()) s.stage.legend_spec = muscle::legend(s.animation.colours, s.animation.intensity);
  const auto gl = render::GlContext::create_headless();
  render::Renderer renderer(s.width, s.height, s.samples);
  const frames::SubjectBounds bounds = frames::subject_bounds(in.model, in.body, in.motion, times, s.animation.method);
  render::Stage stage(renderer, in.model, in.body, in.bones, bounds, s.stage,
                      in.generic_template ? &*in.generic_template : nullptr);
  const double setup_seconds = seconds_since(started);

  std::optional<render::VideoWriter> video;
  if (kind == OutputKind::mp4 || kind == OutputKind::gif) {
    render::VideoOptions vo;
    vo.crf = s.crf;
    video.emplace(out, s.width, s.height, s.fps, vo);
  }
  frames::Frame frame;
  render::Image image(s.width, s.height);
  const std::size_t count = trail_picture ? 1 : times.size();
  Progress progress("render", count, !g.quiet && !g.json);
  const auto frames_started = Clock::now();
  double evaluate_seconds = 0.0, draw_seconds = 0.0;
  if (trail_picture) {
    for (std::size_t i = 0; i + 1 < times.size(); ++i) {
      animation.evaluate(i, frame);
      stage.add_ghost(frame);
    }
  }
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t i = trail_picture ? times.size() - 1 : k;
    auto t0 = Clock::now();
    animation.evaluate(i, frame);
    evaluate_seconds += seconds_since(t0);
    t0 = Clock::now();
    stage.draw(frame, image);
    draw_seconds += seconds_since(t0);
    switch (kind) {
      case OutputKind::mp4:
      case OutputKind::gif: video->write_frame(image); break;
      case OutputKind::png: render::write_png(out, image); break;
      case OutputKind::folder: render::write_png(out / fmt::format("frame_{:05d}.png", k), image); break;
    }
    progress.update(k + 1);
  }
  if (video) video->finish();
  progress.finish();
  const double frame_seconds = seconds_since(frames_started);

  nlohmann::json j{
      {"output", out.string()},
      {"frames", count},
      {"width", s.width},
      {"height", s.height},
      {"fps", s.fps},
      {"speed", s.speed},
      {"time", {times.front(), times.back()}},
      {"layout", render::layout_name(s.stage.layout)},
      {"camera", render::to_string(s.stage.camera)},
      {"deform", animation.deform_description()},
      {"activations", in.activations ? nlohmann::json(in.activations_file.string()) : nlohmann::json(nullptr)},
      {"renderer", gl->renderer()},
      {"samples", renderer.samples()},
      {"seconds",
       {{"setup", setup_seconds},
        {"frames", frame_seconds},
        {"evaluate", evaluate_seconds},
        {"draw", draw_seconds},
        {"total", seconds_since(started)}}},
      {"frames_per_second", frame_seconds > 0 ? static_cast<double>(count) / frame_seconds : 0.0}};
  say(g, fmt::format("wrote {} ({} frame{}, {}x{}, {}, {:.1f} frames/s)", out.string(), count, count == 1 ? "" : "s",
                     s.width, s.height, render::layout_name(s.stage.layout), j["frames_per_second"].get<double>()));
  return j;
}

}  // namespace osimskin::app
