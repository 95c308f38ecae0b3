// `osimskin view`: keys, mouse, layer switches, the script's command table and the outputs
// (screenshots, recordings) of the Viewer (viewer_window.hpp).
#include "osimskin/app/viewer_window.hpp"

namespace osimskin::app::viewer {

namespace {

std::string timestamp() {
  const std::time_t now = std::time(nullptr);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y%m%d-%H%M%S", std::localtime(&now));
  return buffer;
}

}  // namespace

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
    throw InputError("", "--script",
                     fmt::format("'{}' is not a layer: expected skin, bones, muscles, markers, joints, floor, "
                                 "wireframe, normals, follow, gui, help or hover",
                                 name));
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
    case GLFW_KEY_RIGHT:
      playing_ = false;
      go_to_frame(frame_index_ + (shift ? 10 : 1));
      break;
    case GLFW_KEY_LEFT:
      playing_ = false;
      go_to_frame(frame_index_ >= (shift ? 10u : 1u) ? frame_index_ - (shift ? 10 : 1) : 0);
      break;
    case GLFW_KEY_HOME: go_to_frame(0); break;
    case GLFW_KEY_END: go_to_frame(n - 1); break;
    case GLFW_KEY_LEFT_BRACKET:
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT: speed_ = std::max(0.05, speed_ / 1.25); break;
    case GLFW_KEY_RIGHT_BRACKET:
    case GLFW_KEY_EQUAL:
    case GLFW_KEY_KP_ADD: speed_ = std::min(8.0, speed_ * 1.25); break;
    case GLFW_KEY_L: loop_ = !loop_; break;
    case GLFW_KEY_1: scene_->apply_preset(state_, Preset::front); break;
    case GLFW_KEY_2: scene_->apply_preset(state_, Preset::side); break;
    case GLFW_KEY_3: scene_->apply_preset(state_, Preset::back); break;
    case GLFW_KEY_4: scene_->apply_preset(state_, Preset::top); break;
    case GLFW_KEY_F: toggle_layer("follow", std::nullopt); break;
    case GLFW_KEY_0:
    case GLFW_KEY_C: scene_->reset_camera(state_); break;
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
      set_layout(state_.layout == ViewLayout::skin      ? ViewLayout::overlay
                 : state_.layout == ViewLayout::overlay ? ViewLayout::side_by_side
                                                        : ViewLayout::skin);
      break;
    case GLFW_KEY_P: screenshot_ = output_path(".png"); break;
    case GLFW_KEY_R:
      if (video_) stop_recording();
      else start_recording(output_path(".mp4"));
      break;
    case GLFW_KEY_TAB: show_gui_ = !show_gui_; break;
    case GLFW_KEY_H:
    case GLFW_KEY_F1: show_help_ = !show_help_; break;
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
  if (image_.width != scene_->width() || image_.height != scene_->height())
    image_ = render::Image(scene_->width(), scene_->height());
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
      say(g_, fmt::format("wrote {} ({}x{}, frame {}, t = {:.3f} s)", screenshot_->string(), image_.width,
                          image_.height, frame_index_, frame_.time));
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
  const auto bad = [&](const std::string& why) {
    throw InputError("", "--script", fmt::format("'{}': {}", c.text, why));
  };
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

}  // namespace osimskin::app::viewer
