#include "osimskin/app/viewer_scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/geometry/vertex_normals.hpp"
#include "osimskin/render/scene_parts.hpp"

namespace osimskin::app::viewer {

namespace {

using render::bounds_of;
using render::root_body;
using render::to_floats;

constexpr float kDegrees = 3.14159265358979f / 180.0f;
constexpr float kLineRadius = 0.004f;
constexpr float kNormalLength = 0.015f;                    // m
constexpr render::Rgb kNormalColour{0.05f, 0.75f, 0.95f};  // cyan: apart from the skin and the colour maps

Eigen::Vector3f direction(float azimuth, float elevation) {
  const float a = azimuth * kDegrees, e = std::clamp(elevation, -89.0f, 89.0f) * kDegrees;
  return {std::cos(e) * std::sin(a), std::sin(e), std::cos(e) * std::cos(a)};
}

// Camera right and up for a view from `dir` (target to eye) with Y up.
std::pair<Eigen::Vector3f, Eigen::Vector3f> camera_axes(const Eigen::Vector3f& dir) {
  const Eigen::Vector3f forward = -dir;
  const Eigen::Vector3f right = forward.cross(Eigen::Vector3f::UnitY()).normalized();
  return {right, right.cross(forward).normalized()};
}

}  // namespace

ViewLayout parse_view_layout(const std::string& name) {
  if (name == "skin") return ViewLayout::skin;
  if (name == "overlay") return ViewLayout::overlay;
  if (name == "side-by-side" || name == "side") return ViewLayout::side_by_side;
  throw InputError("", "layout",
                   fmt::format("'{}' is not a viewer layout: expected skin, overlay or side-by-side (trail, stages and "
                               "front+side are pictures of `osimskin render --layout`; the viewer switches the skin's "
                               "stage live instead)",
                               name));
}

const char* view_layout_name(ViewLayout layout) {
  switch (layout) {
    case ViewLayout::skin: return "skin";
    case ViewLayout::overlay: return "overlay";
    case ViewLayout::side_by_side: return "side-by-side";
  }
  return "?";
}

void OrbitCamera::orbit(float d_azimuth, float d_elevation) {
  azimuth = std::fmod(azimuth + d_azimuth, 360.0f);
  elevation = std::clamp(elevation + d_elevation, -89.0f, 89.0f);
}

void OrbitCamera::pan(float dx, float dy) {
  const auto [right, up] = camera_axes(direction(azimuth, elevation));
  // A view height at the target's distance, so the body moves with the mouse.
  const float height = 2.0f * distance * std::tan(0.5f * 30.0f * kDegrees);
  offset += height * (-dx * right + dy * up);
}

void OrbitCamera::zoom(float factor) { distance = std::clamp(distance * factor, 0.2f, 50.0f); }

Scene::Scene(const RenderInputs& in, const frames::SubjectBounds& bounds, int width, int height, int samples)
    : in_(in), bounds_(bounds), renderer_(std::make_unique<render::Renderer>(width, height, samples)) {
  const fit::FittedBody& body = in.body;
  const std::span<const std::uint32_t> triangles(reinterpret_cast<const std::uint32_t*>(body.triangles.data()),
                                                 static_cast<std::size_t>(body.triangles.size()));
  skin_ = renderer_->add_skin(triangles, body.vertex_count());
  // The rest poses are fixed shapes; their colours follow the frame (areas are on the same vertices).
  fitted_skin_ = renderer_->add_skin(triangles, body.vertex_count());
  fitted_positions_ = to_floats(body.rest_vertices);
  fitted_box_ = bounds_of(fitted_positions_);
  fitted_normals_.resize(fitted_positions_.size());
  geometry::vertex_normals(body.rest_vertices, body.triangles, fitted_normals_);
  if (in.generic_template && in.generic_template->rows() == body.rest_vertices.rows()) {
    template_skin_ = renderer_->add_skin(triangles, body.vertex_count());
    template_positions_ = to_floats(*in.generic_template);
    template_box_ = bounds_of(template_positions_);
    template_normals_.resize(template_positions_.size());
    geometry::vertex_normals(*in.generic_template, body.triangles, template_normals_);
  }
  bone_meshes_ = render::add_bone_meshes(*renderer_, in.bones);
}

Scene::~Scene() = default;

int Scene::width() const { return renderer_->width(); }
int Scene::height() const { return renderer_->height(); }

Eigen::Vector3f Scene::follow_point(const frames::Frame& frame) const {
  const Eigen::Vector3f c = bounds_.around_root.isEmpty() ? Eigen::Vector3f(0, 1, 0) : bounds_.around_root.center();
  const auto root = static_cast<std::size_t>(root_body(in_.model));
  if (root >= frame.x_gb.size()) return c;
  const Eigen::Vector3f r = frame.x_gb[root].translation.cast<float>();
  return {r.x() + c.x(), c.y(), r.z() + c.z()};  // level: the pelvis bobs, the camera does not
}

Eigen::Vector3f Scene::target(const OrbitCamera& camera, const frames::Frame& frame, SkinStage stage) const {
  if (stage == SkinStage::template_rest && has_template()) return template_box_.center() + camera.offset;
  if (stage == SkinStage::fitted_rest) return fitted_box_.center() + camera.offset;
  return (camera.follow ? follow_point(frame) : camera.anchor) + camera.offset;
}

void Scene::apply_preset(SceneState& state, Preset preset) const {
  OrbitCamera& c = state.camera;
  c.elevation = 8.0f;  // a little above the pelvis, as render's presets
  switch (preset) {
    case Preset::front: c.azimuth = 90.0f; break;
    case Preset::side: c.azimuth = 0.0f; break;
    case Preset::back: c.azimuth = -90.0f; break;
    // From above with the subject's front (+X) up in the image, as render's top camera.
    case Preset::top:
      c.azimuth = -90.0f;
      c.elevation = 89.0f;
      break;
  }
  c.offset.setZero();
  reframe(state);
}

void Scene::reframe(SceneState& state) const {
  OrbitCamera& c = state.camera;
  render::CameraSpec spec;
  spec.kind = render::CameraSpec::Kind::orbit;
  spec.azimuth_degrees = c.azimuth;
  spec.elevation_degrees = c.elevation;
  const Eigen::AlignedBox3f box = state.stage == SkinStage::posed ? (c.follow ? bounds_.around_root : bounds_.world)
                                  : state.stage == SkinStage::fitted_rest || !has_template() ? fitted_box_
                                                                                             : template_box_;
  const float view_width =
      state.layout == ViewLayout::side_by_side ? 0.5f * static_cast<float>(width()) : static_cast<float>(width());
  const float aspect = view_width / static_cast<float>(std::max(1, height()));
  const render::Camera framed = render::frame_subject(spec, box, aspect);
  c.distance = (framed.eye - framed.target).norm();
}

void Scene::reset_camera(SceneState& state) const {
  state.camera.follow = true;
  state.camera.anchor = bounds_.world.isEmpty() ? Eigen::Vector3f(0, 1, 0) : bounds_.world.center();
  apply_preset(state, Preset::side);
}

void Scene::set_follow(OrbitCamera& camera, bool follow, const frames::Frame& frame, SkinStage stage) const {
  if (camera.follow == follow) return;
  // Keep the picture where it is: the target stays, the pan offset takes up the difference.
  const Eigen::Vector3f now = target(camera, frame, stage);
  if (follow) {
    camera.offset = now - follow_point(frame);
  } else {
    camera.anchor = now - camera.offset;
  }
  camera.follow = follow;
}

void Scene::draw(const frames::Frame& frame, const SceneState& state) {
  render::Renderer& r = *renderer_;
  const int w = r.width(), h = r.height();
  const Layers& L = state.layers;

  // The skin shown at this stage.
  int skin = skin_;
  const std::vector<float>* positions = &frame.positions;
  Eigen::AlignedBox3f box;
  if (state.stage == SkinStage::template_rest && has_template()) {
    skin = template_skin_;
    positions = &template_positions_;
    box = template_box_;
  } else if (state.stage == SkinStage::fitted_rest) {
    skin = fitted_skin_;
    positions = &fitted_positions_;
    box = fitted_box_;
  } else {
    box = bounds_of(frame.positions);
  }
  if (L.skin || state.layout == ViewLayout::side_by_side) {
    if (skin == skin_) {
      r.update_skin(skin_, frame.positions, frame.normals, frame.colours);
    } else {
      r.update_skin(skin, *positions, skin == fitted_skin_ ? fitted_normals_ : template_normals_, frame.colours);
    }
  }
  const bool posed = skin == skin_;
  const std::vector<float>& normals = posed                  ? frame.normals
                                      : skin == fitted_skin_ ? fitted_normals_
                                                             : template_normals_;

  const Eigen::Vector3f t = target(state.camera, frame, state.stage);
  render::Camera camera;
  camera.target = t;
  camera.eye = t + state.camera.distance * direction(state.camera.azimuth, state.camera.elevation);
  camera.near_plane = std::max(0.02f, state.camera.distance * 0.02f);
  camera.far_plane = state.camera.distance * 4.0f + 20.0f;

  const auto begin_view = [&](const render::Viewport& vp) {
    view_.clear();
    view_.viewport = vp;
    view_.camera = camera;
    view_.floor = L.floor;
    view_.wireframe = L.wireframe;
    view_.floor_height = posed ? bounds_.floor_height : box.min().y();
    view_.shadow_region = box;
  };
  const auto add_skeleton = [&](bool bones, bool lines) {
    if (bones && posed) render::add_bones(view_, bone_meshes_, frame);
    if (lines && posed) render::add_muscle_lines(view_, frame, kLineRadius);
  };
  const auto add_points = [&] {
    if (!posed) return;  // markers and joints belong to the posed model
    if (L.markers) render::add_markers(view_, frame);
    if (L.joints) render::add_joint_centres(view_, frame);
  };

  const auto add_normals = [&] {
    if (!L.normals) return;
    const std::vector<float>& p = *positions;
    for (std::size_t v = 0; v + 2 < p.size() && v + 2 < normals.size(); v += 3) {
      const Eigen::Vector3f a(p[v], p[v + 1], p[v + 2]), n(normals[v], normals[v + 1], normals[v + 2]);
      view_.lines.push_back({a, a + kNormalLength * n, kNormalColour});
    }
  };

  r.begin_frame();
  if (state.layout == ViewLayout::side_by_side) {
    const render::Viewport left{0, 0, w / 2, h}, right{w / 2, 0, w - w / 2, h};
    begin_view(left);
    add_points();
    add_normals();
    view_.skins.push_back({skin, 1.0f});
    last_viewport_ = left;
    r.draw(view_);
    begin_view(right);
    add_skeleton(true, true);
    add_points();
    r.draw(view_);
    last_had_skin_ = true;
  } else {
    const render::Viewport vp{0, 0, w, h};
    begin_view(vp);
    const float opacity = state.layout == ViewLayout::overlay ? std::min(L.skin_opacity, 0.35f) : L.skin_opacity;
    add_skeleton(L.bones || state.layout == ViewLayout::overlay, L.muscle_lines || state.layout == ViewLayout::overlay);
    add_points();
    if (L.skin) {
      view_.skins.push_back({skin, std::clamp(opacity, 0.05f, 1.0f)});
      add_normals();
    }
    last_viewport_ = vp;
    r.draw(view_);
    last_had_skin_ = L.skin;
  }
  last_camera_ = camera;
  last_positions_ = positions;
}

int Scene::pick(float x, float y) const {
  if (!last_had_skin_ || last_positions_ == nullptr) return -1;
  const render::Viewport& vp = last_viewport_;
  if (x < static_cast<float>(vp.x) || y < static_cast<float>(vp.y) || x >= static_cast<float>(vp.x + vp.width) ||
      y >= static_cast<float>(vp.y + vp.height)) {
    return -1;
  }
  // The ray through the pixel, from the camera's inverse view-projection.
  const float aspect = static_cast<float>(vp.width) / static_cast<float>(std::max(1, vp.height));
  const Eigen::Matrix4f inv =
      (render::projection_matrix(last_camera_, aspect) * render::view_matrix(last_camera_)).inverse();
  const float nx = 2.0f * (x - static_cast<float>(vp.x) + 0.5f) / static_cast<float>(vp.width) - 1.0f;
  const float ny = 1.0f - 2.0f * (y - static_cast<float>(vp.y) + 0.5f) / static_cast<float>(vp.height);
  const auto unproject = [&](float z) {
    const Eigen::Vector4f p = inv * Eigen::Vector4f(nx, ny, z, 1.0f);
    return Eigen::Vector3f(p.head<3>() / p.w());
  };
  const Eigen::Vector3f origin = unproject(-1.0f), dir = (unproject(1.0f) - origin).normalized();

  // Möller-Trumbore over the skin's triangles: tens of thousands, well under a millisecond.
  const std::vector<float>& p = *last_positions_;
  const auto& tri = in_.body.triangles;
  const auto vertex = [&](int i) { return Eigen::Vector3f(p[3 * i], p[3 * i + 1], p[3 * i + 2]); };
  float best = std::numeric_limits<float>::infinity();
  int hit = -1;
  for (Eigen::Index f = 0; f < tri.rows(); ++f) {
    const Eigen::Vector3f a = vertex(tri(f, 0)), b = vertex(tri(f, 1)), c = vertex(tri(f, 2));
    const Eigen::Vector3f e1 = b - a, e2 = c - a, pv = dir.cross(e2);
    const float det = e1.dot(pv);
    if (std::abs(det) < 1e-12f) continue;
    const Eigen::Vector3f tv = origin - a;
    const float u = tv.dot(pv) / det;
    if (u < 0.0f || u > 1.0f) continue;
    const Eigen::Vector3f qv = tv.cross(e1);
    const float v = dir.dot(qv) / det;
    if (v < 0.0f || u + v > 1.0f) continue;
    const float dist = e2.dot(qv) / det;
    if (dist <= 0.0f || dist >= best) continue;
    best = dist;
    // The corner nearest the hit point.
    const float wa = 1.0f - u - v;
    hit = wa >= u && wa >= v ? tri(f, 0) : u >= v ? tri(f, 1) : tri(f, 2);
  }
  return hit;
}

}  // namespace osimskin::app::viewer
