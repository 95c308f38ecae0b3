// `osimskin view`: the Dear ImGui panels of the Viewer (viewer_window.hpp): the timeline with the
// selected muscle's activation, the controls, the key help, the legend, the hover readout.
#include "osimskin/app/viewer_window.hpp"

namespace osimskin::app::viewer {

namespace {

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

}  // namespace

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
  for (Eigen::Index i = 0; i < act.rows(); ++i)
    curve_[static_cast<std::size_t>(i)] = static_cast<float>(act(i, selected_));
}

void Viewer::draw_timeline() {
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  const float h = kTimelineHeight;
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x, vp->WorkPos.y + vp->WorkSize.y - h));
  ImGui::SetNextWindowSize(ImVec2(vp->WorkSize.x, h));
  ImGui::SetNextWindowBgAlpha(1.0f);
  ImGui::Begin("timeline", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings);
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
  if (ImGui::SliderFloat("##time", &t, static_cast<float>(times.front()), static_cast<float>(times.back()),
                         "t = %.3f s")) {
    time_ = t;
    frame_index_ = nearest_frame(time_);
  }
  ImGui::SameLine();
  ImGui::Text("frame %zu / %zu   %s", frame_index_, times.size() - 1, video_ ? "REC" : "");
  if (selected_ >= 0 && !curve_.empty()) {
    const std::string name = in_->model.muscles[static_cast<std::size_t>(selected_)].name;
    const std::string overlay =
        fmt::format("{}: activation {:.2f}", name,
                    frame_.activation.empty() ? 0.0 : frame_.activation[static_cast<std::size_t>(selected_)]);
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
      go_to_frame(
          static_cast<std::size_t>(std::lround(std::clamp(u, 0.0f, 1.0f) * static_cast<float>(curve_.size() - 1))));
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
  ImGui::SetNextWindowSize(ImVec2(310, std::min(640.0f, vp->WorkSize.y - kTimelineHeight - 16)),
                           ImGuiCond_FirstUseEver);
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
    int stage = state_.stage == SkinStage::template_rest ? 0
                : state_.stage == SkinStage::fitted_rest ? 1
                                                         : 2 + static_cast<int>(options_.method);
    if (ImGui::Combo("skin stage", &stage, stages, 5)) {
      if (stage == 0 && !scene_->has_template())
        set_status("the generic template is not available (no data folder)", true);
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
    const auto matches = [&](const std::string& name) {
      return needle.empty() || ascii_lower(name).find(needle) != std::string::npos;
    };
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
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x * 0.5f, vp->WorkPos.y + vp->WorkSize.y * 0.45f),
                          ImGuiCond_Always, ImVec2(0.5f, 0.5f));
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
    return IM_COL32(static_cast<int>(c[0] * 255.0f), static_cast<int>(c[1] * 255.0f), static_cast<int>(c[2] * 255.0f),
                    255);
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
    if (io.WantCaptureMouse || ImGui::IsMouseDown(ImGuiMouseButton_Left) ||
        ImGui::IsMouseDown(ImGuiMouseButton_Right) || !ImGui::IsMousePosValid()) {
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
    entries.push_back(
        {m, a, options_.intensity.scale == muscle::IntensityScale::force ? w * a * inf.max_force[m] : w * a});
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& x, const Entry& y) { return x.term > y.term; });
  if (virtual_mouse_) {
    ImGui::SetNextWindowPos(
        ImVec2(mouse.x / io.DisplayFramebufferScale.x + 16, mouse.y / io.DisplayFramebufferScale.y + 8));
    ImGui::Begin("##hover", nullptr,
                 ImGuiWindowFlags_Tooltip | ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize);
  } else {
    ImGui::BeginTooltip();
  }
  if (entries.empty()) {
    ImGui::TextDisabled("no muscle colours the skin here");
  } else {
    ImGui::Text("muscles colouring the skin here (intensity %.2f):",
                frame_.intensity.empty() ? 0.0f : frame_.intensity[v]);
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

}  // namespace osimskin::app::viewer
