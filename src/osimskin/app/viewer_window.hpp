// The window of `osimskin view` (cmd_view.cpp): the Viewer class shared by its files:
//   cmd_view.cpp          the command, setup (inputs, window, scene), time, the loop
//   viewer_input.cpp      keys, mouse, the layer switches, the script's command table, output
//   viewer_panels.cpp     the Dear ImGui panels (timeline, controls, help, legend, hover)
// Not a library: it lives in the app layer with its window and GUI.
#pragma once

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
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>
#pragma GCC diagnostic pop
#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/app/input_options.hpp"
#include "osimskin/app/render_job.hpp"
#include "osimskin/app/viewer_scene.hpp"
#include "osimskin/app/viewer_script.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/render/image_writer.hpp"
#include "osimskin/render/legend_overlay.hpp"
#include "osimskin/render/video_writer.hpp"

namespace osimskin::app::viewer {

using Clock = std::chrono::steady_clock;

inline double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

inline constexpr double kRecordFps = 30.0;
inline constexpr float kTimelineHeight = 150.0f;  // GUI pixels at the bottom of the window

struct ViewArgs : InputArgs {
  std::filesystem::path screenshot, output_dir = ".";
  std::string size = "1280x720", layout = "skin", camera = "side";
  std::string muscles, colour_mode = "map", colour_map = "heat", scale = "force", script;
  double speed = 1.0, max_measure = 14000.0, max_dist = 0.08;
  long frame = -1;
  int samples = 4;
  bool falloff = false, markers = false, joints = false, bones = false, lines = false, no_follow = false;
  bool no_watch = false;
};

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
  int selected_ = -1;         // muscle whose curve is plotted
  std::vector<bool> shown_;   // per muscle, the isolation
  std::vector<float> curve_;  // selected muscle's activation per frame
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

void key_callback(GLFWwindow* window, int key, int scancode, int action, int mods);

}  // namespace osimskin::app::viewer
