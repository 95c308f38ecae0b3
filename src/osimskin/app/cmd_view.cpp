// `osimskin view MODEL MOTION [--activations ACT] [--fit FIT]`: the interactive desktop viewer. A
// GLFW window shows the renderer's picture (viewer_scene.hpp) with Dear ImGui controls on top;
// frames are computed on the fly (frames::FrameSource over the motion's own rows), the one
// nearest the wall-clock playback time each window frame. Input files are watched and reloaded.
// --script (viewer_script.hpp) and --screenshot drive it without a user, for tests and scripts.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <deque>
#include <iostream>
#include <optional>

// libepoxy before GLFW, and GLFW without its own GL header.
#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wextra"
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#pragma GCC diagnostic pop
#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/app/render_job.hpp"
#include "osimskin/app/viewer_scene.hpp"
#include "osimskin/app/viewer_script.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/render/image_writer.hpp"
#include "osimskin/render/legend_overlay.hpp"
#include "osimskin/render/video_writer.hpp"

namespace osimskin::app {

namespace {

using Clock = std::chrono::steady_clock;
using viewer::Preset;
using viewer::SkinStage;
using viewer::ViewLayout;

double seconds_between(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

constexpr double kRecordFps = 30.0;
constexpr float kTimelineHeight = 150.0f;  // GUI pixels at the bottom of the window

struct ViewArgs {
  std::filesystem::path model, motion, activations, fit, scale_set, screenshot, output_dir = ".";
  std::string template_name = "makehuman";
  std::string size = "1280x720", layout = "skin", camera = "side", deform = "dqs", volume = "auto", contact = "auto";
  std::string muscles, colour_mode = "map", colour_map = "heat", scale = "force", script;
  double speed = 1.0, max_measure = 14000.0, max_dist = 0.08;
  long frame = -1;
  int samples = 4;
  bool falloff = false, markers = false, joints = false, bones = false, lines = false, no_follow = false;
  bool no_watch = false, degrees = false, radians = false, subdivide = false;
};

const char* key_help[][2] = {
    {"Space", "play / pause"},
    {"Left / Right", "one frame back / forward (Shift: 10)"},
    {"Home / End", "first / last frame"},
    {"[ / ]  (- / +)", "slower / faster"},
    {"L", "loop on / off"},
    {"1 2 3 4", "camera front / side / back / top"},
    {"F", "follow the pelvis on / off"},
    {"0 or C", "reset the camera"},
    {"S B M K J G", "skin, bones, muscle lines, markers, joint centres, floor"},
    {"W N", "wireframe, vertex normals"},
    {"T", "next skin stage: template, fitted, LBS, DQS, SCAPE"},
    {"V", "next layout: skin, overlay, side-by-side"},
    {"P", "screenshot (PNG)"},
    {"R", "start / stop recording (MP4)"},
    {"Tab", "hide / show the controls"},
    {"H or F1", "this help"},
    {"Q or Esc", "quit (Esc first closes this help)"},
    {"mouse: left drag", "orbit"},
    {"right / middle drag, Shift+left", "pan"},
    {"wheel", "zoom"},
    {"click the skin", "select the muscle colouring it most"},
};

std::string timestamp() {
  const std::time_t now = std::time(nullptr);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y%m%d-%H%M%S", std::localtime(&now));
  return buffer;
}

bool has_display() {
  const char* x = std::getenv("DISPLAY");
  const char* w = std::getenv("WAYLAND_DISPLAY");
  return (x != nullptr && *x != '\0') || (w != nullptr && *w != '\0');
}

std::string glfw_error_text;
void on_glfw_error(int code, const char* text) { glfw_error_text = fmt::format("GLFW error 0x{:x}: {}", code, text); }

class Viewer {
 public:
  Viewer(const ViewArgs& a, const GlobalOptions& g) : a_(a), g_(g) {}
  ~Viewer() { close(); }
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  void run(std::vector<viewer::ScriptCommand> script);

 private:
  // Setup and rebuilding.
  void load_inputs();
  void open_window();
  void close();
  void rebuild_animation();
  void rebuild_scene();
  std::pair<int, int> view_size() const;
  void present(int fb_w, int fb_h);
  void set_stage(SkinStage stage, std::optional<deform::Method> method);
  void set_layout(ViewLayout layout);
  void reload_files();
  void poll_files();

  // One window frame.
  void handle_key(int key, int mods);
  void handle_mouse();
  void draw_gui();
  void draw_timeline();
  void draw_controls();
  void draw_help();
  void draw_legend();
  void draw_hover();
  bool run_script();
  void run_command(const viewer::ScriptCommand& c);
  void advance_time(double dt);
  void go_to_frame(std::size_t index);
  void capture();
  void save_window(int width, int height);

  std::size_t nearest_frame(double t) const;
  void toggle_layer(const std::string& name, std::optional<bool> on);
  void start_recording(std::filesystem::path path);
  void stop_recording();
  std::filesystem::path output_path(const char* extension);
  void set_status(std::string text, bool error = false);
  void update_curve();

  ViewArgs a_;
  const GlobalOptions& g_;
  std::unique_ptr<RenderInputs> in_;
  frames::FrameOptions options_;
  std::unique_ptr<frames::FrameSource> animation_;
  frames::SubjectBounds bounds_;
  std::unique_ptr<viewer::Scene> scene_;
  viewer::SceneState state_;
  std::optional<muscle::Legend> legend_;

  GLFWwindow* window_ = nullptr;
  unsigned present_fbo_ = 0, present_rbo_ = 0;
  int present_w_ = 0, present_h_ = 0;
  bool imgui_ = false;
  std::string gl_renderer_;

  frames::Frame frame_;
  std::size_t frame_index_ = 0;
  std::size_t evaluated_ = static_cast<std::size_t>(-1);  // the frame in frame_
  bool frame_dirty_ = true;
  double time_ = 0.0;
  bool playing_ = false, loop_ = true;
  double speed_ = 1.0;

  // Requests made during a frame, carried out between frames (the GUI may hold references).
  bool rebuild_animation_ = false, reload_ = false, quit_ = false;
  std::optional<std::filesystem::path> screenshot_, window_shot_;

  // GUI state.
  bool show_gui_ = true, show_help_ = false, hover_ = true;
  char search_[128] = "";
  int selected_ = -1;               // muscle whose curve is plotted
  std::vector<bool> shown_;         // per muscle, the isolation
  std::vector<float> curve_;        // selected muscle's activation per frame
  std::string status_;
  bool status_error_ = false;
  std::optional<ImVec2> virtual_mouse_;  // framebuffer pixels, from the script's hover
  int hovered_vertex_ = -1;
  bool dragged_ = false;

  std::deque<std::pair<int, int>> keys_;  // pressed keys and modifiers, from the callback

  std::optional<render::VideoWriter> video_;
  render::Image image_;

  // Watched files and their modification times.
  std::vector<std::pair<std::filesystem::path, std::filesystem::file_time_type>> watched_;
  Clock::time_point last_poll_ = Clock::now();

  // Script.
  std::deque<viewer::ScriptCommand> script_;
  bool scripted_ = false;
  long wait_frames_ = 0;
  bool pause_after_wait_ = false;

  // Statistics for --json and `stats`.
  long frames_drawn_ = 0, play_frames_ = 0;
  double play_seconds_ = 0.0, evaluate_seconds_ = 0.0, draw_seconds_ = 0.0, all_seconds_ = 0.0;
  long evaluations_ = 0;
  std::vector<std::string> screenshots_written_, recordings_written_;
  std::vector<std::string> script_log_;

  friend void key_callback(GLFWwindow*, int, int, int, int);
};

void key_callback(GLFWwindow* window, int key, int /*scancode*/, int action, int mods) {
  auto* v = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
  if (v != nullptr && (action == GLFW_PRESS || action == GLFW_REPEAT)) v->keys_.emplace_back(key, mods);
}

// ---------------------------------------------------------------------------------------------
// Setup

void Viewer::load_inputs() {
  in_ = std::make_unique<RenderInputs>(load_render_inputs(a_.model, a_.motion, a_.activations, a_.fit, a_.scale_set,
                                                          a_.template_name, a_.degrees, a_.radians, true, g_, a_.subdivide));
  bounds_ = frames::subject_bounds(in_->model, in_->body, in_->motion, in_->motion.time, options_.method);
  shown_.assign(in_->model.muscles.size(), true);
  if (!options_.shown_muscles.empty()) shown_ = options_.shown_muscles;
  watched_.clear();
  for (const auto& f : {a_.model, a_.motion, a_.activations, a_.fit}) {
    std::error_code ec;
    if (!f.empty()) watched_.emplace_back(f, std::filesystem::last_write_time(f, ec));
  }
}

void Viewer::rebuild_animation() {
  const bool all = std::all_of(shown_.begin(), shown_.end(), [](bool b) { return b; });
  options_.shown_muscles = all ? std::vector<bool>{} : shown_;
  animation_ = std::make_unique<frames::FrameSource>(in_->model, in_->body, in_->motion,
                                                       in_->activations ? &*in_->activations : nullptr, in_->motion.time, options_);
  legend_.reset();
  if (animation_->has_activations()) legend_ = muscle::legend(options_.colours, options_.intensity);
  frame_index_ = nearest_frame(time_);
  frame_dirty_ = true;
  update_curve();
}

// The 3D view fills the window above the timeline (all of it with the controls hidden), so the
// camera frames the body where it can be seen.
std::pair<int, int> Viewer::view_size() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  float scale = 1.0f;
  if (imgui_) scale = ImGui::GetIO().DisplayFramebufferScale.y > 0 ? ImGui::GetIO().DisplayFramebufferScale.y : 1.0f;
  const int bottom = show_gui_ ? static_cast<int>(std::lround(kTimelineHeight * scale)) : 0;
  return {std::max(w, 16), std::max(h - bottom, 16)};
}

void Viewer::rebuild_scene() {
  const auto [w, h] = view_size();
  scene_.reset();
  scene_ = std::make_unique<viewer::Scene>(*in_, bounds_, w, h, a_.samples);
}

// The picture into the window's framebuffer, at its top. Renderer::present draws at the origin
// (the bottom in OpenGL), so a view shorter than the window goes through a framebuffer of ours.
void Viewer::present(int fb_w, int fb_h) {
  render::Renderer& r = scene_->renderer();
  if (r.height() >= fb_h) {
    r.present(0, fb_w, fb_h);
    return;
  }
  if (present_fbo_ == 0 || present_w_ != r.width() || present_h_ != r.height()) {
    if (present_fbo_ == 0) {
      glGenFramebuffers(1, &present_fbo_);
      glGenRenderbuffers(1, &present_rbo_);
    }
    glBindRenderbuffer(GL_RENDERBUFFER, present_rbo_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, r.width(), r.height());
    glBindFramebuffer(GL_FRAMEBUFFER, present_fbo_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, present_rbo_);
    present_w_ = r.width();
    present_h_ = r.height();
  }
  r.present(present_fbo_, r.width(), r.height());
  glBindFramebuffer(GL_READ_FRAMEBUFFER, present_fbo_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glDisable(GL_SCISSOR_TEST);
  glClearColor(0.10f, 0.11f, 0.13f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  glBlitFramebuffer(0, 0, r.width(), r.height(), 0, fb_h - r.height(), r.width(), fb_h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, fb_w, fb_h);
}

void Viewer::open_window() {
  if (!has_display()) {
    throw InputError("", "", "there is no display (neither DISPLAY nor WAYLAND_DISPLAY is set), so the viewer cannot open "
                             "a window; use `osimskin render` to render pictures and videos headless (or run the viewer "
                             "under xvfb-run)");
  }
  glfwSetErrorCallback(on_glfw_error);
  if (glfwInit() != GLFW_TRUE) {
    throw InputError("", "", fmt::format("cannot open the display ({}); use `osimskin render` to render headless", glfw_error_text));
  }
  const auto [w, h] = parse_size(a_.size);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_SAMPLES, 0);  // the renderer multisamples its own framebuffer
  window_ = glfwCreateWindow(w, h, fmt::format("osimskin view - {}", a_.motion.filename().string()).c_str(), nullptr, nullptr);
  if (window_ == nullptr) {
    throw InputError("", "", fmt::format("cannot open an OpenGL 3.3 core window ({}); use `osimskin render` to render headless",
                                         glfw_error_text));
  }
  glfwMakeContextCurrent(window_);
  // Scripts and screenshots run as fast as they can (and measure that); a user gets vsync.
  glfwSwapInterval(scripted_ ? 0 : 1);
  glfwSetWindowUserPointer(window_, this);
  glfwSetKeyCallback(window_, key_callback);  // before ImGui, which chains to it

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini left in the working folder
  ImGui::StyleColorsDark();
  ImGui::GetStyle().WindowRounding = 4.0f;
  ImGui_ImplGlfw_InitForOpenGL(window_, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  imgui_ = true;
  if (const auto* r = glGetString(GL_RENDERER)) gl_renderer_ = reinterpret_cast<const char*>(r);
}

void Viewer::close() {
  if (window_ != nullptr) glfwMakeContextCurrent(window_);
  video_.reset();  // unfinished: its temporary file is removed
  scene_.reset();  // GL objects, while the context lives
  if (present_fbo_ != 0) {
    glDeleteFramebuffers(1, &present_fbo_);
    glDeleteRenderbuffers(1, &present_rbo_);
    present_fbo_ = 0;
  }
  if (imgui_) {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    imgui_ = false;
  }
  if (window_ != nullptr) {
    glfwDestroyWindow(window_);
    window_ = nullptr;
    glfwTerminate();
  }
}

void Viewer::set_layout(ViewLayout layout) {
  // Side by side halves the view: the camera backs off to keep the body in frame.
  const bool reframe = (layout == ViewLayout::side_by_side) != (state_.layout == ViewLayout::side_by_side);
  state_.layout = layout;
  if (reframe) scene_->reframe(state_);
}

void Viewer::set_stage(SkinStage stage, std::optional<deform::Method> method) {
  if ((stage == SkinStage::posed) != (state_.stage == SkinStage::posed)) state_.camera.offset.setZero();  // the rest poses stand elsewhere
  state_.stage = stage;
  if (method && *method != options_.method) {
    options_.method = *method;
    rebuild_animation_ = true;
  }
}

void Viewer::reload_files() {
  try {
    auto fresh = std::make_unique<RenderInputs>(load_render_inputs(a_.model, a_.motion, a_.activations, a_.fit, a_.scale_set,
                                                                   a_.template_name, a_.degrees, a_.radians, true, g_,
                                                                   a_.subdivide));
    // The animation and scene point into the inputs: drop them first.
    std::string selected_name = selected_ >= 0 ? in_->model.muscles[static_cast<std::size_t>(selected_)].name : "";
    animation_.reset();
    scene_.reset();
    in_ = std::move(fresh);
    bounds_ = frames::subject_bounds(in_->model, in_->body, in_->motion, in_->motion.time, options_.method);
    shown_.assign(in_->model.muscles.size(), true);
    selected_ = -1;
    for (std::size_t m = 0; m < in_->model.muscles.size(); ++m) {
      if (in_->model.muscles[m].name == selected_name) selected_ = static_cast<int>(m);
    }
    time_ = std::clamp(time_, in_->motion.time.front(), in_->motion.time.back());
    rebuild_animation();
    rebuild_scene();
    set_status(fmt::format("reloaded {} ({} frames)", a_.motion.filename().string(), in_->motion.frames()));
    say(g_, "reloaded the input files");
  } catch (const InputError& e) {
    // A half-written file: keep showing the old inputs and try again on the next change.
    set_status(std::string("reload failed: ") + e.what(), true);
    warn(g_, std::string("reload failed: ") + e.what());
  }
  for (auto& [file, stamp] : watched_) {
    std::error_code ec;
    stamp = std::filesystem::last_write_time(file, ec);
  }
}

void Viewer::poll_files() {
  if (a_.no_watch) return;
  const auto now = Clock::now();
  if (seconds_between(last_poll_, now) < 1.0) return;
  last_poll_ = now;
  for (const auto& [file, stamp] : watched_) {
    std::error_code ec;
    const auto t = std::filesystem::last_write_time(file, ec);
    if (!ec && t != stamp) {
      reload_ = true;
      break;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Time

std::size_t Viewer::nearest_frame(double t) const {
  const auto& times = in_->motion.time;
  const auto it = std::lower_bound(times.begin(), times.end(), t);
  if (it == times.begin()) return 0;
  if (it == times.end()) return times.size() - 1;
  const auto i = static_cast<std::size_t>(it - times.begin());
  return t - times[i - 1] <= times[i] - t ? i - 1 : i;
}

void Viewer::go_to_frame(std::size_t index) {
  const auto& times = in_->motion.time;
  frame_index_ = std::min(index, times.size() - 1);
  time_ = times[frame_index_];
}

void Viewer::advance_time(double dt) {
  if (!playing_) return;
  const double first = in_->motion.time.front(), last = in_->motion.time.back();
  time_ += dt * speed_;
  if (speed_ >= 0 ? time_ > last : time_ < first) {
    if (loop_ && last > first) {
      time_ = first + std::fmod(std::fmod(time_ - first, last - first) + (last - first), last - first);
    } else {
      time_ = std::clamp(time_, first, last);
      playing_ = false;
    }
  }
  frame_index_ = nearest_frame(time_);
}

// ---------------------------------------------------------------------------------------------
// Input

void Viewer::toggle_layer(const std::string& name, std::optional<bool> on) {
  const auto flip = [&](bool& b) { b = on ? *on : !b; };
  viewer::Layers& L = state_.layers;
  if (name == "skin") flip(L.skin);
  else if (name == "bones") flip(L.bones);
  else if (name == "muscles" || name == "lines") flip(L.muscle_lines);
  else if (name == "markers") flip(L.markers);
  else if (name == "joints") flip(L.joints);
  else if (name == "floor") flip(L.floor);
  else if (name == "wireframe") flip(L.wireframe);
  else if (name == "normals") flip(L.normals);
  else if (name == "gui") flip(show_gui_);
  else if (name == "help") flip(show_help_);
  else if (name == "hover") flip(hover_);
  else if (name == "follow") {
    bool f = state_.camera.follow;
    flip(f);
    scene_->set_follow(state_.camera, f, frame_, state_.stage);
  } else {
    throw InputError("", "--script", fmt::format("'{}' is not a layer: expected skin, bones, muscles, markers, joints, floor, "
                                                 "wireframe, normals, follow, gui, help or hover", name));
  }
}

void Viewer::handle_key(int key, int mods) {
  const bool shift = (mods & GLFW_MOD_SHIFT) != 0;
  const std::size_t n = in_->motion.frames();
  switch (key) {
    case GLFW_KEY_SPACE:
      if (!playing_ && frame_index_ + 1 >= n && !loop_) go_to_frame(0);  // play again from the start
      playing_ = !playing_;
      break;
    case GLFW_KEY_RIGHT: playing_ = false; go_to_frame(frame_index_ + (shift ? 10 : 1)); break;
    case GLFW_KEY_LEFT: playing_ = false; go_to_frame(frame_index_ >= (shift ? 10u : 1u) ? frame_index_ - (shift ? 10 : 1) : 0); break;
    case GLFW_KEY_HOME: go_to_frame(0); break;
    case GLFW_KEY_END: go_to_frame(n - 1); break;
    case GLFW_KEY_LEFT_BRACKET: case GLFW_KEY_MINUS: case GLFW_KEY_KP_SUBTRACT: speed_ = std::max(0.05, speed_ / 1.25); break;
    case GLFW_KEY_RIGHT_BRACKET: case GLFW_KEY_EQUAL: case GLFW_KEY_KP_ADD: speed_ = std::min(8.0, speed_ * 1.25); break;
    case GLFW_KEY_L: loop_ = !loop_; break;
    case GLFW_KEY_1: scene_->apply_preset(state_, Preset::front); break;
    case GLFW_KEY_2: scene_->apply_preset(state_, Preset::side); break;
    case GLFW_KEY_3: scene_->apply_preset(state_, Preset::back); break;
    case GLFW_KEY_4: scene_->apply_preset(state_, Preset::top); break;
    case GLFW_KEY_F: toggle_layer("follow", std::nullopt); break;
    case GLFW_KEY_0: case GLFW_KEY_C: scene_->reset_camera(state_); break;
    case GLFW_KEY_S: toggle_layer("skin", std::nullopt); break;
    case GLFW_KEY_B: toggle_layer("bones", std::nullopt); break;
    case GLFW_KEY_M: toggle_layer("muscles", std::nullopt); break;
    case GLFW_KEY_K: toggle_layer("markers", std::nullopt); break;
    case GLFW_KEY_J: toggle_layer("joints", std::nullopt); break;
    case GLFW_KEY_G: toggle_layer("floor", std::nullopt); break;
    case GLFW_KEY_W: toggle_layer("wireframe", std::nullopt); break;
    case GLFW_KEY_N: toggle_layer("normals", std::nullopt); break;
    case GLFW_KEY_T: {
      // template -> fitted -> LBS -> DQS -> SCAPE -> template
      using M = deform::Method;
      if (state_.stage == SkinStage::template_rest) set_stage(SkinStage::fitted_rest, std::nullopt);
      else if (state_.stage == SkinStage::fitted_rest) set_stage(SkinStage::posed, M::lbs);
      else if (options_.method == M::lbs) set_stage(SkinStage::posed, M::dqs);
      else if (options_.method == M::dqs) set_stage(SkinStage::posed, M::scape);
      else set_stage(scene_->has_template() ? SkinStage::template_rest : SkinStage::fitted_rest, std::nullopt);
      break;
    }
    case GLFW_KEY_V:
      set_layout(state_.layout == ViewLayout::skin ? ViewLayout::overlay
                 : state_.layout == ViewLayout::overlay ? ViewLayout::side_by_side : ViewLayout::skin);
      break;
    case GLFW_KEY_P: screenshot_ = output_path(".png"); break;
    case GLFW_KEY_R:
      if (video_) stop_recording();
      else start_recording(output_path(".mp4"));
      break;
    case GLFW_KEY_TAB: show_gui_ = !show_gui_; break;
    case GLFW_KEY_H: case GLFW_KEY_F1: show_help_ = !show_help_; break;
    case GLFW_KEY_ESCAPE:
      if (show_help_) show_help_ = false;
      else quit_ = true;
      break;
    case GLFW_KEY_Q: quit_ = true; break;
    default: break;
  }
}

void Viewer::handle_mouse() {
  ImGuiIO& io = ImGui::GetIO();
  if (io.WantCaptureMouse) return;
  const int height = std::max(1, scene_->height());
  const float scale_y = io.DisplayFramebufferScale.y;
  // Degrees per framebuffer pixel: half a turn across the window height.
  const float dx = io.MouseDelta.x * io.DisplayFramebufferScale.x / static_cast<float>(height);
  const float dy = io.MouseDelta.y * scale_y / static_cast<float>(height);
  const bool pan = ImGui::IsMouseDown(ImGuiMouseButton_Right) || ImGui::IsMouseDown(ImGuiMouseButton_Middle) ||
                   (ImGui::IsMouseDown(ImGuiMouseButton_Left) && io.KeyShift);
  if (ImGui::IsMouseClicked(ImGuiMouseButton_Left)) dragged_ = false;
  if (pan && (dx != 0.0f || dy != 0.0f)) {
    state_.camera.pan(dx, dy);
    dragged_ = true;
  } else if (ImGui::IsMouseDown(ImGuiMouseButton_Left) && (dx != 0.0f || dy != 0.0f)) {
    state_.camera.orbit(-180.0f * dx, 180.0f * dy);
    dragged_ = true;
  }
  if (io.MouseWheel != 0.0f) state_.camera.zoom(std::pow(0.88f, io.MouseWheel));
  if (ImGui::IsMouseReleased(ImGuiMouseButton_Left) && !dragged_ && hovered_vertex_ >= 0 && animation_) {
    // A click on the skin selects the muscle that colours it most there.
    const auto& inf = animation_->influence();
    const auto v = static_cast<std::size_t>(hovered_vertex_);
    double best = -1.0;
    for (int k = inf.offsets[v]; k < inf.offsets[v + 1]; ++k) {
      const auto m = static_cast<std::size_t>(inf.muscles[static_cast<std::size_t>(k)]);
      const double term = inf.weights[static_cast<std::size_t>(k)] * frame_.activation[m] * inf.max_force[m];
      if (term > best) {
        best = term;
        selected_ = static_cast<int>(m);
      }
    }
    update_curve();
  }
}

// ---------------------------------------------------------------------------------------------
// GUI

void Viewer::set_status(std::string text, bool error) {
  status_ = std::move(text);
  status_error_ = error;
}

void Viewer::update_curve() {
  curve_.clear();
  if (!animation_ || selected_ < 0) return;
  const auto& act = animation_->activations().a;
  curve_.resize(static_cast<std::size_t>(act.rows()));
  for (Eigen::Index i = 0; i < act.rows(); ++i) curve_[static_cast<std::size_t>(i)] = static_cast<float>(act(i, selected_));
}

void Viewer::draw_timeline() {
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  const float h = kTimelineHeight;
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x, vp->WorkPos.y + vp->WorkSize.y - h));
  ImGui::SetNextWindowSize(ImVec2(vp->WorkSize.x, h));
  ImGui::SetNextWindowBgAlpha(1.0f);
  ImGui::Begin("timeline", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings);
  if (ImGui::Button(playing_ ? "pause" : "play", ImVec2(60, 0))) handle_key(GLFW_KEY_SPACE, 0);
  ImGui::SameLine();
  if (ImGui::ArrowButton("##back", ImGuiDir_Left)) handle_key(GLFW_KEY_LEFT, 0);
  ImGui::SameLine();
  if (ImGui::ArrowButton("##fwd", ImGuiDir_Right)) handle_key(GLFW_KEY_RIGHT, 0);
  ImGui::SameLine();
  ImGui::Checkbox("loop", &loop_);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(110);
  float speed = static_cast<float>(speed_);
  if (ImGui::SliderFloat("speed", &speed, 0.05f, 4.0f, "%.2fx", ImGuiSliderFlags_Logarithmic)) speed_ = speed;
  ImGui::SameLine();
  const auto& times = in_->motion.time;
  float t = static_cast<float>(time_);
  ImGui::SetNextItemWidth(-220);
  if (ImGui::SliderFloat("##time", &t, static_cast<float>(times.front()), static_cast<float>(times.back()), "t = %.3f s")) {
    time_ = t;
    frame_index_ = nearest_frame(time_);
  }
  ImGui::SameLine();
  ImGui::Text("frame %zu / %zu   %s", frame_index_, times.size() - 1, video_ ? "REC" : "");
  if (selected_ >= 0 && !curve_.empty()) {
    const std::string name = in_->model.muscles[static_cast<std::size_t>(selected_)].name;
    const std::string overlay = fmt::format("{}: activation {:.2f}", name, frame_.activation.empty() ? 0.0 : frame_.activation[static_cast<std::size_t>(selected_)]);
    ImGui::PlotLines("##curve", curve_.data(), static_cast<int>(curve_.size()), 0, overlay.c_str(), 0.0f, 1.0f,
                     ImVec2(ImGui::GetContentRegionAvail().x, ImGui::GetContentRegionAvail().y));
    // The current frame, marked on the curve.
    const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
    const ImVec2 pad = ImGui::GetStyle().FramePadding;
    const float f = curve_.size() > 1 ? static_cast<float>(frame_index_) / static_cast<float>(curve_.size() - 1) : 0.0f;
    const float x = lo.x + pad.x + f * (hi.x - lo.x - 2 * pad.x);
    ImGui::GetWindowDrawList()->AddLine(ImVec2(x, lo.y), ImVec2(x, hi.y), IM_COL32(255, 80, 60, 255), 2.0f);
    if (ImGui::IsItemHovered() && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) {
      // Clicking the curve seeks there.
      const float u = (ImGui::GetIO().MousePos.x - lo.x - pad.x) / std::max(1.0f, hi.x - lo.x - 2 * pad.x);
      go_to_frame(static_cast<std::size_t>(std::lround(std::clamp(u, 0.0f, 1.0f) * static_cast<float>(curve_.size() - 1))));
    }
  } else {
    ImGui::TextDisabled(animation_ && animation_->has_activations()
                            ? "select a muscle in the list (or click the skin) to plot its activation here"
                            : "no activations (--activations): no curves");
  }
  ImGui::End();
}

void Viewer::draw_controls() {
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + 8, vp->WorkPos.y + 8), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(310, std::min(640.0f, vp->WorkSize.y - kTimelineHeight - 16)), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowBgAlpha(0.8f);
  ImGui::Begin("osimskin view");
  ImGui::Text("%.0f fps  %dx%d  (H: keys)", ImGui::GetIO().Framerate, scene_->width(), scene_->height());
  if (!status_.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, status_error_ ? IM_COL32(255, 110, 90, 255) : IM_COL32(150, 220, 150, 255));
    ImGui::TextWrapped("%s", status_.c_str());
    ImGui::PopStyleColor();
  }
  if (ImGui::CollapsingHeader("Camera", ImGuiTreeNodeFlags_DefaultOpen)) {
    if (ImGui::Button("front")) scene_->apply_preset(state_, Preset::front);
    ImGui::SameLine();
    if (ImGui::Button("side")) scene_->apply_preset(state_, Preset::side);
    ImGui::SameLine();
    if (ImGui::Button("back")) scene_->apply_preset(state_, Preset::back);
    ImGui::SameLine();
    if (ImGui::Button("top")) scene_->apply_preset(state_, Preset::top);
    ImGui::SameLine();
    if (ImGui::Button("reset")) scene_->reset_camera(state_);
    bool follow = state_.camera.follow;
    if (ImGui::Checkbox("follow the pelvis", &follow)) scene_->set_follow(state_.camera, follow, frame_, state_.stage);
  }
  if (ImGui::CollapsingHeader("Show", ImGuiTreeNodeFlags_DefaultOpen)) {
    viewer::Layers& L = state_.layers;
    ImGui::Checkbox("skin", &L.skin);
    ImGui::SameLine(100);
    ImGui::Checkbox("bones", &L.bones);
    ImGui::SameLine(200);
    ImGui::Checkbox("muscles", &L.muscle_lines);
    ImGui::Checkbox("markers", &L.markers);
    ImGui::SameLine(100);
    ImGui::Checkbox("joints", &L.joints);
    ImGui::SameLine(200);
    ImGui::Checkbox("floor", &L.floor);
    ImGui::Checkbox("wireframe", &L.wireframe);
    ImGui::SameLine(100);
    ImGui::Checkbox("normals", &L.normals);
    ImGui::SliderFloat("skin opacity", &L.skin_opacity, 0.05f, 1.0f, "%.2f");
    const char* layouts[] = {"skin", "overlay", "side-by-side"};
    int layout = static_cast<int>(state_.layout);
    if (ImGui::Combo("layout", &layout, layouts, 3)) set_layout(static_cast<ViewLayout>(layout));
    // Stage: template, fitted, LBS, DQS, SCAPE.
    const char* stages[] = {"generic template", "fitted (rest)", "posed: LBS", "posed: DQS", "posed: SCAPE"};
    int stage = state_.stage == SkinStage::template_rest ? 0 : state_.stage == SkinStage::fitted_rest ? 1 : 2 + static_cast<int>(options_.method);
    if (ImGui::Combo("skin stage", &stage, stages, 5)) {
      if (stage == 0 && !scene_->has_template()) set_status("the generic template is not available (no data folder)", true);
      else if (stage == 0) set_stage(SkinStage::template_rest, std::nullopt);
      else if (stage == 1) set_stage(SkinStage::fitted_rest, std::nullopt);
      else set_stage(SkinStage::posed, static_cast<deform::Method>(stage - 2));
    }
    if (animation_) ImGui::TextDisabled("deform: %s", animation_->deform_description().c_str());
  }
  if (ImGui::CollapsingHeader("Muscle activity", ImGuiTreeNodeFlags_DefaultOpen)) {
    if (!animation_ || !animation_->has_activations()) ImGui::TextDisabled("no --activations: skin colour only");
    int mode = options_.colours.mode == muscle::ColourMode::map ? 0 : 1;
    const char* modes[] = {"colour map", "paper (red channel)"};
    if (ImGui::Combo("colour mode", &mode, modes, 2)) {
      options_.colours.mode = mode == 0 ? muscle::ColourMode::map : muscle::ColourMode::paper;
      rebuild_animation_ = true;
    }
    if (ImGui::BeginCombo("colour map", options_.colours.map.c_str())) {
      for (const auto& name : muscle::colour_map_names()) {
        if (ImGui::Selectable(name.c_str(), name == options_.colours.map)) {
          options_.colours.map = name;
          rebuild_animation_ = true;
        }
      }
      ImGui::EndCombo();
    }
    int scale = options_.intensity.scale == muscle::IntensityScale::force ? 0 : 1;
    const char* scales[] = {"force (eq. 5)", "activation"};
    if (ImGui::Combo("scale", &scale, scales, 2)) {
      options_.intensity.scale = scale == 0 ? muscle::IntensityScale::force : muscle::IntensityScale::activation;
      rebuild_animation_ = true;
    }
    // Applied when the drag ends: a change rebuilds the muscles' areas or the colour ramp.
    float measure = static_cast<float>(options_.intensity.max_measure);
    if (ImGui::DragFloat("C_maxMeasure", &measure, 50.0f, 100.0f, 100000.0f, "%.0f N", ImGuiSliderFlags_Logarithmic)) {
      options_.intensity.max_measure = std::max(1.0f, measure);
    }
    if (ImGui::IsItemDeactivatedAfterEdit()) rebuild_animation_ = true;
    float dist = static_cast<float>(options_.areas.max_distance);
    if (ImGui::SliderFloat("C_maxDist", &dist, 0.01f, 0.25f, "%.3f m")) options_.areas.max_distance = dist;
    if (ImGui::IsItemDeactivatedAfterEdit()) rebuild_animation_ = true;
    if (ImGui::Checkbox("smooth falloff", &options_.areas.falloff)) rebuild_animation_ = true;
    ImGui::Checkbox("hover lists muscles", &hover_);
  }
  if (ImGui::CollapsingHeader("Muscles", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::InputTextWithHint("##search", "search muscles", search_, sizeof search_);
    const std::string needle = ascii_lower(search_);
    const auto matches = [&](const std::string& name) { return needle.empty() || ascii_lower(name).find(needle) != std::string::npos; };
    if (ImGui::Button("isolate matches")) {
      for (std::size_t m = 0; m < shown_.size(); ++m) shown_[m] = matches(in_->model.muscles[m].name);
      rebuild_animation_ = true;
    }
    ImGui::SameLine();
    if (ImGui::Button("show all")) {
      shown_.assign(shown_.size(), true);
      rebuild_animation_ = true;
    }
    ImGui::BeginChild("muscle list", ImVec2(0, 180), true);
    for (std::size_t m = 0; m < in_->model.muscles.size(); ++m) {
      const std::string& name = in_->model.muscles[m].name;
      if (!matches(name)) continue;
      ImGui::PushID(static_cast<int>(m));
      bool shown = shown_[m];
      if (ImGui::Checkbox("##shown", &shown)) {
        shown_[m] = shown;
        rebuild_animation_ = true;
      }
      ImGui::SameLine();
      const double activation = m < frame_.activation.size() ? frame_.activation[m] : 0.0;
      if (ImGui::Selectable(fmt::format("{:<14} {:.2f}", name, activation).c_str(), selected_ == static_cast<int>(m))) {
        selected_ = selected_ == static_cast<int>(m) ? -1 : static_cast<int>(m);
        update_curve();
      }
      ImGui::PopID();
    }
    ImGui::EndChild();
  }
  if (ImGui::CollapsingHeader("Output")) {
    if (ImGui::Button("screenshot (P)")) screenshot_ = output_path(".png");
    ImGui::SameLine();
    if (ImGui::Button(video_ ? "stop recording (R)" : "record MP4 (R)")) handle_key(GLFW_KEY_R, 0);
    ImGui::TextDisabled("to %s", a_.output_dir.string().c_str());
    bool watch = !a_.no_watch;
    if (ImGui::Checkbox("reload files when they change", &watch)) a_.no_watch = !watch;
    if (ImGui::Button("reload now")) reload_ = true;
  }
  ImGui::End();
}

void Viewer::draw_help() {
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x * 0.5f, vp->WorkPos.y + vp->WorkSize.y * 0.45f), ImGuiCond_Always,
                          ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowBgAlpha(0.92f);
  ImGui::Begin("keys", &show_help_, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse);
  if (ImGui::BeginTable("keys", 2)) {
    for (const auto& [key, what] : key_help) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextColored(ImVec4(1.0f, 0.85f, 0.55f, 1.0f), "%s", key);
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(what);
    }
    ImGui::EndTable();
  }
  ImGui::End();
}

void Viewer::draw_legend() {
  if (!legend_) return;
  const muscle::Legend& l = *legend_;
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImDrawList* d = ImGui::GetBackgroundDrawList();
  const float bar_w = 18.0f, bar_h = 200.0f;
  const float x0 = vp->WorkPos.x + vp->WorkSize.x - 110.0f, y0 = vp->WorkPos.y + 40.0f;
  d->AddRectFilled(ImVec2(x0 - 12, y0 - 30), ImVec2(x0 + 100, y0 + bar_h + 14), IM_COL32(255, 255, 255, 170), 6.0f);
  d->AddText(ImVec2(x0 - 4, y0 - 24), IM_COL32(30, 34, 40, 255), l.title.c_str());
  const std::size_t n = l.gradient.size();
  const auto col = [](const muscle::Rgb& c) {
    return IM_COL32(static_cast<int>(c[0] * 255.0f), static_cast<int>(c[1] * 255.0f), static_cast<int>(c[2] * 255.0f), 255);
  };
  for (std::size_t k = 0; k + 1 < n; ++k) {
    // Stop 0 at the bottom.
    const float ya = y0 + bar_h * (1.0f - static_cast<float>(k + 1) / static_cast<float>(n - 1));
    const float yb = y0 + bar_h * (1.0f - static_cast<float>(k) / static_cast<float>(n - 1));
    d->AddRectFilledMultiColor(ImVec2(x0, ya), ImVec2(x0 + bar_w, yb), col(l.gradient[k + 1]), col(l.gradient[k + 1]),
                               col(l.gradient[k]), col(l.gradient[k]));
  }
  for (const auto& [pos, label] : l.ticks) {
    const float y = y0 + bar_h * (1.0f - pos);
    d->AddLine(ImVec2(x0 + bar_w, y), ImVec2(x0 + bar_w + 4, y), IM_COL32(30, 34, 40, 255));
    d->AddText(ImVec2(x0 + bar_w + 7, y - 7), IM_COL32(30, 34, 40, 255), label.c_str());
  }
}

void Viewer::draw_hover() {
  ImGuiIO& io = ImGui::GetIO();
  hovered_vertex_ = -1;
  if (!hover_ || !animation_ || !animation_->has_activations()) return;
  ImVec2 mouse;
  if (virtual_mouse_) {
    mouse = *virtual_mouse_;
  } else {
    if (io.WantCaptureMouse || ImGui::IsMouseDown(ImGuiMouseButton_Left) || ImGui::IsMouseDown(ImGuiMouseButton_Right) ||
        !ImGui::IsMousePosValid()) {
      return;
    }
    mouse = ImVec2(io.MousePos.x * io.DisplayFramebufferScale.x, io.MousePos.y * io.DisplayFramebufferScale.y);
  }
  hovered_vertex_ = scene_->pick(mouse.x, mouse.y);
  if (hovered_vertex_ < 0) return;
  const auto& inf = animation_->influence();
  const auto v = static_cast<std::size_t>(hovered_vertex_);
  struct Entry {
    std::size_t muscle;
    double activation, term;
  };
  std::vector<Entry> entries;
  for (int k = inf.offsets[v]; k < inf.offsets[v + 1]; ++k) {
    const auto m = static_cast<std::size_t>(inf.muscles[static_cast<std::size_t>(k)]);
    const double a = frame_.activation[m];
    const double w = inf.weights[static_cast<std::size_t>(k)];
    entries.push_back({m, a, options_.intensity.scale == muscle::IntensityScale::force ? w * a * inf.max_force[m] : w * a});
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& x, const Entry& y) { return x.term > y.term; });
  if (virtual_mouse_) {
    ImGui::SetNextWindowPos(ImVec2(mouse.x / io.DisplayFramebufferScale.x + 16, mouse.y / io.DisplayFramebufferScale.y + 8));
    ImGui::Begin("##hover", nullptr, ImGuiWindowFlags_Tooltip | ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize);
  } else {
    ImGui::BeginTooltip();
  }
  if (entries.empty()) {
    ImGui::TextDisabled("no muscle colours the skin here");
  } else {
    ImGui::Text("muscles colouring the skin here (intensity %.2f):", frame_.intensity.empty() ? 0.0f : frame_.intensity[v]);
    for (std::size_t k = 0; k < std::min<std::size_t>(entries.size(), 10); ++k) {
      const auto& e = entries[k];
      if (options_.intensity.scale == muscle::IntensityScale::force) {
        ImGui::Text("  %-14s a = %.2f   %6.0f N", in_->model.muscles[e.muscle].name.c_str(), e.activation, e.term);
      } else {
        ImGui::Text("  %-14s a = %.2f", in_->model.muscles[e.muscle].name.c_str(), e.activation);
      }
    }
    if (entries.size() > 10) ImGui::TextDisabled("  and %zu more", entries.size() - 10);
  }
  if (virtual_mouse_) ImGui::End();
  else ImGui::EndTooltip();
}

void Viewer::draw_gui() {
  if (!show_gui_) return;
  draw_legend();
  draw_controls();
  draw_timeline();
  draw_hover();
}

// ---------------------------------------------------------------------------------------------
// Output

std::filesystem::path Viewer::output_path(const char* extension) {
  static int counter = 0;
  return a_.output_dir / fmt::format("osimskin-view-{}-{}{}", timestamp(), ++counter, extension);
}

void Viewer::start_recording(std::filesystem::path path) {
  if (video_) stop_recording();
  try {
    const auto [w, h] = view_size();  // the size the next frames have (the controls may just have been hidden)
    video_.emplace(path, w, h, kRecordFps);
    set_status("recording " + path.string());
  } catch (const InputError& e) {
    if (scripted_) throw;
    set_status(std::string("cannot record: ") + e.what(), true);
  }
}

void Viewer::stop_recording() {
  if (!video_) return;
  const std::string path = video_->path().string();
  const int frames = video_->frames_written();
  if (frames > 0) {
    video_->finish();
    recordings_written_.push_back(path);
    set_status(fmt::format("wrote {} ({} frames)", path, frames));
    say(g_, fmt::format("wrote {} ({} frames at {:g} fps)", path, frames, kRecordFps));
  }
  video_.reset();
}

// The picture as `render` makes it (legend, time caption), without the controls.
void Viewer::capture() {
  if (!screenshot_ && !video_) return;
  if (image_.width != scene_->width() || image_.height != scene_->height()) image_ = render::Image(scene_->width(), scene_->height());
  scene_->renderer().read_pixels(image_.rgba);
  if (legend_) {
    render::LegendSpec spec{legend_->title, {}, legend_->ticks};
    spec.gradient.assign(legend_->gradient.begin(), legend_->gradient.end());
    render::draw_legend(image_, spec, render::Corner::TopRight);
  }
  render::draw_label(image_, render::Corner::BottomLeft, fmt::format("t = {:.2f} s", frame_.time));
  if (screenshot_) {
    try {
      render::write_png(*screenshot_, image_);
      screenshots_written_.push_back(screenshot_->string());
      set_status("wrote " + screenshot_->string());
      say(g_, fmt::format("wrote {} ({}x{}, frame {}, t = {:.3f} s)", screenshot_->string(), image_.width, image_.height,
                          frame_index_, frame_.time));
    } catch (const InputError& e) {
      if (scripted_) throw;
      set_status(std::string("cannot write the screenshot: ") + e.what(), true);
    }
    screenshot_.reset();
  }
  if (video_) video_->write_frame(image_);
}

// The window as shown, controls included: the back buffer before the swap.
void Viewer::save_window(int width, int height) {
  render::Image shot(width, height);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, shot.rgba.data());
  render::flip_rows(shot);
  for (std::size_t k = 3; k < shot.rgba.size(); k += 4) shot.rgba[k] = 255;  // the window's alpha means nothing
  render::write_png(*window_shot_, shot);
  screenshots_written_.push_back(window_shot_->string());
  say(g_, fmt::format("wrote {} ({}x{}, the window)", window_shot_->string(), width, height));
  window_shot_.reset();
}

// ---------------------------------------------------------------------------------------------
// Script

void Viewer::run_command(const viewer::ScriptCommand& c) {
  const auto number = [&](std::size_t k) { return std::stod(c.args[k]); };
  const auto bad = [&](const std::string& why) { throw InputError("", "--script", fmt::format("'{}': {}", c.text, why)); };
  const std::string& v = c.verb;
  const std::string arg = c.args.empty() ? "" : ascii_lower(c.args[0]);
  if (v == "play") {
    playing_ = true;
    wait_frames_ = c.args.empty() ? 30 : std::max(1L, std::lround(number(0)));
    pause_after_wait_ = true;
  } else if (v == "wait") {
    wait_frames_ = c.args.empty() ? 1 : std::max(1L, std::lround(number(0)));
  } else if (v == "pause") {
    playing_ = false;
  } else if (v == "resume") {
    playing_ = true;
  } else if (v == "frame") {
    const long f = std::lround(number(0));
    if (f < 0 || static_cast<std::size_t>(f) >= in_->motion.frames()) {
      bad(fmt::format("frame {} is outside the motion (frames 0 .. {})", f, in_->motion.frames() - 1));
    }
    playing_ = false;
    go_to_frame(static_cast<std::size_t>(f));
  } else if (v == "time") {
    playing_ = false;
    time_ = std::clamp(number(0), in_->motion.time.front(), in_->motion.time.back());
    frame_index_ = nearest_frame(time_);
  } else if (v == "step") {
    const long n = c.args.empty() ? 1 : std::lround(number(0));
    playing_ = false;
    go_to_frame(static_cast<std::size_t>(std::max(0L, static_cast<long>(frame_index_) + n)));
  } else if (v == "speed") {
    if (!(number(0) > 0.0)) bad("the speed must be positive");
    speed_ = number(0);
  } else if (v == "loop") {
    loop_ = arg == "on" || arg == "yes" || arg == "1";
  } else if (v == "toggle" || v == "show" || v == "hide") {
    toggle_layer(arg, v == "toggle" ? std::nullopt : std::optional<bool>(v == "show"));
  } else if (v == "key") {
    int key = 0, mods = 0;
    viewer::key_from_name(c.args[0], key, mods);
    handle_key(key, mods);
  } else if (v == "camera") {
    if (arg == "front") scene_->apply_preset(state_, Preset::front);
    else if (arg == "side") scene_->apply_preset(state_, Preset::side);
    else if (arg == "back") scene_->apply_preset(state_, Preset::back);
    else if (arg == "top") scene_->apply_preset(state_, Preset::top);
    else if (arg == "reset") scene_->reset_camera(state_);
    else bad("expected front, side, back, top or reset");
  } else if (v == "orbit") {
    state_.camera.orbit(static_cast<float>(number(0)), static_cast<float>(number(1)));
  } else if (v == "zoom") {
    if (!(number(0) > 0.0)) bad("the zoom factor must be positive");
    state_.camera.zoom(static_cast<float>(number(0)));
  } else if (v == "pan") {
    state_.camera.pan(static_cast<float>(number(0)), static_cast<float>(number(1)));
  } else if (v == "stage") {
    if (arg == "template") {
      if (!scene_->has_template()) bad("the generic template is not available (no data folder)");
      set_stage(SkinStage::template_rest, std::nullopt);
    } else if (arg == "fitted") {
      set_stage(SkinStage::fitted_rest, std::nullopt);
    } else {
      set_stage(SkinStage::posed, deform::parse_method(arg));
    }
  } else if (v == "layout") {
    set_layout(viewer::parse_view_layout(arg));
  } else if (v == "set") {
    const std::string& value = c.args[1];
    const auto positive = [&] {
      const auto x = parse_double(value);
      if (!x || !(*x > 0.0)) bad("expected a positive number");
      return *x;
    };
    if (arg == "max-measure") options_.intensity.max_measure = positive();
    else if (arg == "max-dist") options_.areas.max_distance = positive();
    else if (arg == "colour-mode" || arg == "color-mode") {
      if (value != "map" && value != "paper") bad("expected map or paper");
      options_.colours.mode = value == "map" ? muscle::ColourMode::map : muscle::ColourMode::paper;
    } else if (arg == "colour-map" || arg == "color-map") {
      muscle::colour_map(value);  // InputError for an unknown map
      options_.colours.map = value;
    } else if (arg == "scale") {
      if (value != "force" && value != "activation") bad("expected force or activation");
      options_.intensity.scale = value == "force" ? muscle::IntensityScale::force : muscle::IntensityScale::activation;
    } else if (arg == "opacity") {
      state_.layers.skin_opacity = static_cast<float>(std::clamp(positive(), 0.05, 1.0));
    } else if (arg == "falloff") {
      options_.areas.falloff = value == "on" || value == "yes" || value == "1";
    } else {
      bad("expected max-measure, max-dist, colour-mode, colour-map, scale, opacity or falloff");
    }
    rebuild_animation_ = arg != "opacity";
  } else if (v == "muscles") {
    if (arg == "all") shown_.assign(shown_.size(), true);
    else shown_ = muscle::select_muscles(in_->model, c.args[0]);
    rebuild_animation_ = true;
  } else if (v == "select") {
    selected_ = -1;
    for (std::size_t m = 0; m < in_->model.muscles.size(); ++m) {
      if (in_->model.muscles[m].name == c.args[0]) selected_ = static_cast<int>(m);
    }
    if (selected_ < 0) bad("no muscle of the model has that name");
    update_curve();
  } else if (v == "hover") {
    virtual_mouse_ = ImVec2(static_cast<float>(number(0)), static_cast<float>(number(1)));
  } else if (v == "screenshot") {
    screenshot_ = c.args[0];
    wait_frames_ = 1;
  } else if (v == "window-shot") {
    window_shot_ = c.args[0];
    wait_frames_ = 1;
  } else if (v == "record") {
    start_recording(c.args[0]);
  } else if (v == "stop") {
    stop_recording();
  } else if (v == "reload") {
    reload_ = true;
  } else if (v == "stats") {
    std::cerr << fmt::format("view: {} frames, {:.1f} frames/s while playing ({} frames)\n", frames_drawn_,
                             play_seconds_ > 0 ? static_cast<double>(play_frames_) / play_seconds_ : 0.0, play_frames_);
  } else if (v == "quit") {
    quit_ = true;
  }
}

// Runs commands until one waits for frames; false when the script has ended.
bool Viewer::run_script() {
  if (wait_frames_ > 0) {
    if (--wait_frames_ > 0) return true;
    if (pause_after_wait_) {
      playing_ = false;
      pause_after_wait_ = false;
    }
  }
  while (!script_.empty() && wait_frames_ == 0 && !quit_) {
    const viewer::ScriptCommand c = script_.front();
    script_.pop_front();
    script_log_.push_back(c.text);
    run_command(c);
  }
  return !script_.empty() || wait_frames_ > 0;
}

// ---------------------------------------------------------------------------------------------
// The loop

void Viewer::run(std::vector<viewer::ScriptCommand> script) {
  script_.assign(script.begin(), script.end());
  scripted_ = !script_.empty();
  speed_ = a_.speed;
  // Everything that can be checked is checked before the window opens.
  options_.method = deform::parse_method(a_.deform);
  options_.volume = deform::parse_volume_mode(a_.volume);
  options_.contact = deform::parse_contact_mode(a_.contact);
  options_.areas.max_distance = a_.max_dist;
  options_.areas.falloff = a_.falloff;
  options_.intensity.max_measure = a_.max_measure;
  options_.intensity.scale = a_.scale == "activation" ? muscle::IntensityScale::activation : muscle::IntensityScale::force;
  options_.colours.mode = a_.colour_mode == "paper" ? muscle::ColourMode::paper : muscle::ColourMode::map;
  options_.colours.map = a_.colour_map;
  muscle::colour_map(a_.colour_map);
  state_.layout = parse_option("--layout", [&] { return viewer::parse_view_layout(a_.layout); });
  const render::CameraSpec camera = parse_option("--camera", [&] { return render::parse_camera_spec(a_.camera); });
  (void)parse_size(a_.size);
  if (!has_display()) open_window();  // the no-display message, before the slow loading

  const auto started = Clock::now();
  load_inputs();
  if (!a_.muscles.empty()) shown_ = muscle::select_muscles(in_->model, a_.muscles);
  if (a_.frame >= 0) {
    if (static_cast<std::size_t>(a_.frame) >= in_->motion.frames()) {
      throw InputError(a_.motion.string(), "--frame", fmt::format("frame {} is outside the motion (frames 0 .. {})", a_.frame,
                                                                   in_->motion.frames() - 1));
    }
    go_to_frame(static_cast<std::size_t>(a_.frame));
  } else {
    time_ = in_->motion.time.front();
  }
  rebuild_animation();
  show_gui_ = a_.screenshot.empty();  // --screenshot: the picture alone fills the window
  open_window();
  rebuild_scene();
  state_.layers.markers = a_.markers;
  state_.layers.joints = a_.joints;
  state_.layers.bones = a_.bones;
  state_.layers.muscle_lines = a_.lines;
  scene_->reset_camera(state_);
  switch (camera.kind) {
    case render::CameraSpec::Kind::front: scene_->apply_preset(state_, Preset::front); break;
    case render::CameraSpec::Kind::back: scene_->apply_preset(state_, Preset::back); break;
    case render::CameraSpec::Kind::top: scene_->apply_preset(state_, Preset::top); break;
    case render::CameraSpec::Kind::orbit:
      state_.camera.azimuth = camera.azimuth_degrees;
      state_.camera.elevation = camera.elevation_degrees;
      if (camera.distance > 0) state_.camera.distance = camera.distance;
      break;
    default: break;
  }
  state_.camera.follow = !a_.no_follow;
  if (!state_.camera.follow) state_.camera.anchor = bounds_.world.center();
  const double setup_seconds = seconds_between(started, Clock::now());
  say(g_, fmt::format("view: {} ({}), {} frames; press H for the keys", a_.motion.filename().string(), gl_renderer_,
                      in_->motion.frames()));

  auto last = Clock::now();
  const auto loop_started = last;
  int idle_frames = 0;
  while (!quit_ && glfwWindowShouldClose(window_) == GLFW_FALSE) {
    // An idle, paused viewer sleeps until something happens (and wakes for the file watch).
    const bool busy = playing_ || scripted_ || video_ || rebuild_animation_ || reload_ || screenshot_ || window_shot_;
    if (!busy && idle_frames > 3) {
      glfwWaitEventsTimeout(0.5);
      idle_frames = 0;
    } else {
      glfwPollEvents();
    }
    ++idle_frames;
    const auto frame_start = Clock::now();
    const double dt = std::min(0.25, seconds_between(last, frame_start));  // a stall does not skip the motion
    last = frame_start;

    int fb_w = 0, fb_h = 0;
    glfwGetFramebufferSize(window_, &fb_w, &fb_h);
    if (fb_w <= 0 || fb_h <= 0) continue;  // minimised
    poll_files();

    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    while (!keys_.empty()) {
      const auto [key, mods] = keys_.front();
      keys_.pop_front();
      if (!ImGui::GetIO().WantTextInput) {
        handle_key(key, mods);
        idle_frames = 0;
      }
    }
    handle_mouse();
    if (scripted_ && !run_script() && !quit_) {
      scripted_ = false;  // the script ended without quit: the user takes over
      glfwSwapInterval(1);
    }
    const bool was_playing = playing_;
    if (reload_) {
      reload_ = false;
      reload_files();
    }
    if (rebuild_animation_) {
      rebuild_animation_ = false;
      rebuild_animation();
    }
    if (const auto [w, h] = view_size(); w != scene_->width() || h != scene_->height()) {
      if (video_ && (video_->width() != w || video_->height() != h)) stop_recording();  // a video keeps one size
      rebuild_scene();
    }
    // Recording advances exactly one video frame of playback per window frame.
    advance_time(video_ ? 1.0 / kRecordFps : dt);
    if (frame_dirty_ || evaluated_ != frame_index_) {
      const auto t0 = Clock::now();
      animation_->evaluate(frame_index_, frame_);
      evaluate_seconds_ += seconds_between(t0, Clock::now());
      ++evaluations_;
      evaluated_ = frame_index_;
      frame_dirty_ = false;
    }
    const auto t1 = Clock::now();
    scene_->draw(frame_, state_);
    capture();
    present(fb_w, fb_h);
    draw_gui();
    if (show_help_) draw_help();
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    if (window_shot_) save_window(fb_w, fb_h);
    glfwSwapBuffers(window_);
    draw_seconds_ += seconds_between(t1, Clock::now());
    ++frames_drawn_;
    const double frame_seconds = seconds_between(frame_start, Clock::now());
    all_seconds_ += frame_seconds;
    if (was_playing && playing_) {
      ++play_frames_;
      play_seconds_ += frame_seconds;
    }
  }
  stop_recording();
  const double loop_seconds = seconds_between(loop_started, Clock::now());
  const double fps = play_seconds_ > 0 ? static_cast<double>(play_frames_) / play_seconds_
                     : all_seconds_ > 0 ? static_cast<double>(frames_drawn_) / all_seconds_ : 0.0;
  say(g_, fmt::format("view: {} frames drawn in {:.1f} s, {:.1f} frames/s{}", frames_drawn_, loop_seconds, fps,
                      play_frames_ > 0 ? " while playing" : ""));
  if (g_.json) {
    print_json({{"model", a_.model.string()},
                {"motion", a_.motion.string()},
                {"activations", a_.activations.empty() ? nlohmann::json(nullptr) : nlohmann::json(a_.activations.string())},
                {"renderer", gl_renderer_},
                {"width", scene_->width()},
                {"height", scene_->height()},
                {"samples", scene_->renderer().samples()},
                {"frames_drawn", frames_drawn_},
                {"frames_played", play_frames_},
                {"frames_per_second", fps},
                {"frames_per_second_all", all_seconds_ > 0 ? static_cast<double>(frames_drawn_) / all_seconds_ : 0.0},
                {"milliseconds_per_frame", {{"evaluate", evaluations_ > 0 ? 1e3 * evaluate_seconds_ / static_cast<double>(evaluations_) : 0.0},
                                            {"draw_and_show", frames_drawn_ > 0 ? 1e3 * draw_seconds_ / static_cast<double>(frames_drawn_) : 0.0}}},
                {"last_frame", frame_index_},
                {"time", time_},
                {"layout", viewer::view_layout_name(state_.layout)},
                {"deform", animation_->deform_description()},
                {"screenshots", screenshots_written_},
                {"recordings", recordings_written_},
                {"script", script_log_},
                {"seconds", {{"setup", setup_seconds}, {"loop", loop_seconds}}}});
  }
}

void run_view(const ViewArgs& a, const GlobalOptions& g) {
  if (a.max_measure <= 0.0) throw InputError("", "--max-measure", "C_maxMeasure must be a positive force in N");
  if (a.max_dist <= 0.0) throw InputError("", "--max-dist", "C_maxDist must be a positive distance in m");
  std::vector<viewer::ScriptCommand> script = viewer::parse_script(a.script);
  if (!a.screenshot.empty()) {
    // --screenshot: that frame, saved, then the window closes.
    if (!a.screenshot.parent_path().empty() && !std::filesystem::is_directory(a.screenshot.parent_path())) {
      throw InputError(a.screenshot.string(), "--screenshot", "the output folder does not exist");
    }
    script.push_back({"screenshot", {a.screenshot.string()}, "screenshot " + a.screenshot.string()});
    script.push_back({"quit", {}, "quit"});
  }
  Viewer viewer(a, g);
  viewer.run(std::move(script));
}

}  // namespace

void add_view(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("view", "Interactive viewer: play the motion as skin in a window (GLFW + Dear ImGui)");
  auto a = std::make_shared<ViewArgs>();
  cmd->add_option("MODEL", a->model, "OpenSim model (.osim)")->required();
  cmd->add_option("MOTION", a->motion, "Coordinates over time (.mot/.sto)")->required();
  add_body_source_options(*cmd, *a);
  cmd->add_option("--layout", a->layout, "skin, overlay or side-by-side (switchable in the window)")->capture_default_str();
  cmd->add_option("--camera", a->camera, "Starting camera: front, side, back, top, or AZ,EL[,DIST]")->capture_default_str();
  cmd->add_flag("--no-follow", a->no_follow, "Do not follow the pelvis (F in the window)");
  cmd->add_option("--size", a->size, "Window size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--speed", a->speed, "Playback speed (2 = twice as fast)")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--frame", a->frame, "Start at this motion row (0-based); with --screenshot, the frame saved");
  cmd->add_option("--deform", a->deform, "Skinning: lbs, dqs or scape")->check(CLI::IsMember({"lbs", "dqs", "scape"}))->capture_default_str();
  add_volume_option(*cmd, a->volume);
  add_contact_option(*cmd, a->contact);
  cmd->add_option("--samples", a->samples, "Multisample antialiasing samples (1 = off)")->check(CLI::Range(1, 16))->capture_default_str();
  add_muscle_colour_options(*cmd, *a);
  cmd->add_flag("--markers", a->markers, "Show the model's markers (K)");
  cmd->add_flag("--joints", a->joints, "Show the joint centres (J)");
  cmd->add_flag("--bones", a->bones, "Show the bones (B)");
  cmd->add_flag("--lines", a->lines, "Show the muscle lines (M)");
  cmd->add_option("--output-dir", a->output_dir, "Folder for screenshots (P) and recordings (R)")->capture_default_str();
  cmd->add_option("--screenshot", a->screenshot, "Open the window, render --frame N (default: the first), save it as a PNG, exit");
  cmd->add_option("--script", a->script,
                  "Scripted input: commands separated by ';' (play N, toggle LAYER, key K, camera P, screenshot FILE, "
                  "quit, ...; @FILE reads them from a file)");
  cmd->add_flag("--no-watch", a->no_watch, "Do not reload the input files when they change");
  add_model_reading_options(*cmd, *a);
  cmd->callback([a, &g] { run_view(*a, g); });
}

}  // namespace osimskin::app
