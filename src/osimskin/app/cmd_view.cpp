// `osimskin view MODEL MOTION [--activations ACT] [--fit FIT]`: the interactive desktop viewer. A
// GLFW window shows the renderer's picture (viewer_scene.hpp) with Dear ImGui controls on top;
// frames are computed on the fly (frames::FrameSource over the motion's own rows), the one
// nearest the wall-clock playback time each window frame. Input files are watched and reloaded.
// --script (viewer_script.hpp) and --screenshot drive it without a user, for tests and scripts.
// The Viewer class is viewer_window.hpp's; its input and panels are in viewer_input.cpp and
// viewer_panels.cpp.
#include "osimskin/app/option_error.hpp"
#include "osimskin/app/viewer_window.hpp"

namespace osimskin::app {

namespace viewer {

namespace {

bool has_display() {
  const char* x = std::getenv("DISPLAY");
  const char* w = std::getenv("WAYLAND_DISPLAY");
  return (x != nullptr && *x != '\0') || (w != nullptr && *w != '\0');
}

std::string glfw_error_text;
void on_glfw_error(int code, const char* text) { glfw_error_text = fmt::format("GLFW error 0x{:x}: {}", code, text); }

}  // namespace

void key_callback(GLFWwindow* window, int key, int /*scancode*/, int action, int mods) {
  auto* v = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
  if (v != nullptr && (action == GLFW_PRESS || action == GLFW_REPEAT)) v->keys_.emplace_back(key, mods);
}

// ---------------------------------------------------------------------------------------------
// Setup

void Viewer::load_inputs() {
  in_ = std::make_unique<RenderInputs>(load_render_inputs(a_, true, g_));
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
  animation_ = std::make_unique<frames::FrameSource>(
      in_->model, in_->body, in_->motion, in_->activations ? &*in_->activations : nullptr, in_->motion.time, options_);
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
  glBlitFramebuffer(0, 0, r.width(), r.height(), 0, fb_h - r.height(), r.width(), fb_h, GL_COLOR_BUFFER_BIT,
                    GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, fb_w, fb_h);
}

void Viewer::open_window() {
  if (!has_display()) {
    throw InputError("", "",
                     "there is no display (neither DISPLAY nor WAYLAND_DISPLAY is set), so the viewer cannot open "
                     "a window; use `osimskin render` to render pictures and videos headless (or run the viewer "
                     "under xvfb-run)");
  }
  glfwSetErrorCallback(on_glfw_error);
  if (glfwInit() != GLFW_TRUE) {
    throw InputError(
        "", "", fmt::format("cannot open the display ({}); use `osimskin render` to render headless", glfw_error_text));
  }
  const auto [w, h] = parse_size(a_.size);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_SAMPLES, 0);  // the renderer multisamples its own framebuffer
  window_ = glfwCreateWindow(w, h, fmt::format("osimskin view - {}", a_.motion.filename().string()).c_str(), nullptr,
                             nullptr);
  if (window_ == nullptr) {
    throw InputError("", "",
                     fmt::format("cannot open an OpenGL 3.3 core window ({}); use `osimskin render` to render headless",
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
  if ((stage == SkinStage::posed) != (state_.stage == SkinStage::posed))
    state_.camera.offset.setZero();  // the rest poses stand elsewhere
  state_.stage = stage;
  if (method && *method != options_.method) {
    options_.method = *method;
    rebuild_animation_ = true;
  }
}

void Viewer::reload_files() {
  try {
    auto fresh = std::make_unique<RenderInputs>(load_render_inputs(a_, true, g_));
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
// The loop

void Viewer::run(std::vector<viewer::ScriptCommand> script) {
  script_.assign(script.begin(), script.end());
  scripted_ = !script_.empty();
  speed_ = a_.speed;
  // Everything that can be checked is checked before the window opens.
  options_ = frame_options(a_);
  options_.areas.max_distance = a_.max_dist;
  options_.areas.falloff = a_.falloff;
  options_.intensity.max_measure = a_.max_measure;
  options_.intensity.scale =
      a_.scale == "activation" ? muscle::IntensityScale::activation : muscle::IntensityScale::force;
  options_.colours.mode = a_.colour_mode == "paper" ? muscle::ColourMode::paper : muscle::ColourMode::map;
  options_.colours.map = a_.colour_map;
  muscle::colour_map(a_.colour_map);
  state_.layout = for_option("--layout", [&] { return viewer::parse_view_layout(a_.layout); });
  const render::CameraSpec camera = for_option("--camera", [&] { return render::parse_camera_spec(a_.camera); });
  (void)parse_size(a_.size);
  if (!has_display()) open_window();  // the no-display message, before the slow loading

  const auto started = Clock::now();
  load_inputs();
  if (!a_.muscles.empty())
    shown_ = for_option("--muscles", [&] { return muscle::select_muscles(in_->model, a_.muscles); });
  if (a_.frame >= 0) {
    if (static_cast<std::size_t>(a_.frame) >= in_->motion.frames()) {
      throw InputError(
          a_.motion.string(), "--frame",
          fmt::format("frame {} is outside the motion (frames 0 .. {})", a_.frame, in_->motion.frames() - 1));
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
  const double fps = play_seconds_ > 0  ? static_cast<double>(play_frames_) / play_seconds_
                     : all_seconds_ > 0 ? static_cast<double>(frames_drawn_) / all_seconds_
                                        : 0.0;
  say(g_, fmt::format("view: {} frames drawn in {:.1f} s, {:.1f} frames/s{}", frames_drawn_, loop_seconds, fps,
                      play_frames_ > 0 ? " while playing" : ""));
  if (g_.json) {
    print_json(
        {{"model", a_.model.string()},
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
         {"milliseconds_per_frame",
          {{"evaluate", evaluations_ > 0 ? 1e3 * evaluate_seconds_ / static_cast<double>(evaluations_) : 0.0},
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

}  // namespace viewer

namespace {

using viewer::ViewArgs;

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
  viewer::Viewer window(a, g);
  window.run(std::move(script));
}

}  // namespace

void add_view(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("view", "Interactive viewer: play the motion as skin in a window (GLFW + Dear ImGui)");
  auto a = std::make_shared<ViewArgs>();
  add_input_options(*cmd, *a);
  cmd->add_option("--layout", a->layout, "skin, overlay or side-by-side (switchable in the window)")
      ->capture_default_str();
  cmd->add_option("--camera", a->camera, "Starting camera: front, side, back, top, or AZ,EL[,DIST]")
      ->capture_default_str();
  cmd->add_flag("--no-follow", a->no_follow, "Do not follow the pelvis (F in the window)");
  cmd->add_option("--size", a->size, "Window size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--speed", a->speed, "Playback speed (2 = twice as fast)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--frame", a->frame, "Start at this motion row (0-based); with --screenshot, the frame saved");
  cmd->add_option("--samples", a->samples, "Multisample antialiasing samples (1 = off)")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  add_muscle_colour_options(*cmd, *a);
  cmd->add_flag("--markers", a->markers, "Show the model's markers (K)");
  cmd->add_flag("--joints", a->joints, "Show the joint centres (J)");
  cmd->add_flag("--bones", a->bones, "Show the bones (B)");
  cmd->add_flag("--lines", a->lines, "Show the muscle lines (M)");
  cmd->add_option("--output-dir", a->output_dir, "Folder for screenshots (P) and recordings (R)")
      ->capture_default_str();
  cmd->add_option("--screenshot", a->screenshot,
                  "Open the window, render --frame N (default: the first), save it as a PNG, exit");
  cmd->add_option("--script", a->script,
                  "Scripted input: commands separated by ';' (play N, toggle LAYER, key K, camera P, screenshot FILE, "
                  "quit, ...; @FILE reads them from a file)");
  cmd->add_flag("--no-watch", a->no_watch, "Do not reload the input files when they change");
  cmd->callback([a, &g] { run_view(*a, g); });
}

}  // namespace osimskin::app
