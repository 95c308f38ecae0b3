// The 3D part of `osimskin view`: what one window frame shows, built straight on render::Renderer
// (not render::Stage, whose cameras and layers are fixed per picture): an orbit camera the mouse
// moves, layers switched one by one, the skin at any of its stages (generic template, fitted rest
// pose, or posed by the animation's LBS, DQS or SCAPE), and picking of the skin under the mouse.
// Needs a current OpenGL 3.3 core context (the window's) for its whole life.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "osimskin/app/render_job.hpp"
#include "osimskin/frames/frame_source.hpp"
#include "osimskin/frames/subject_bounds.hpp"
#include "osimskin/render/camera.hpp"
#include "osimskin/render/renderer.hpp"
#include "osimskin/render/scene_parts.hpp"

namespace osimskin::app::viewer {

// Which skin is drawn: the template before fitting, the fitted body in its bind pose, or the
// body posed by the animation (its deform method: LBS, DQS or SCAPE).
enum class SkinStage { template_rest, fitted_rest, posed };

// What the window shows; layouts as `render --layout` names them (the viewer's subset).
enum class ViewLayout { skin, overlay, side_by_side };
ViewLayout parse_view_layout(const std::string& name);  // InputError (where "layout")
const char* view_layout_name(ViewLayout layout);

struct Layers {
  bool skin = true;
  bool bones = false;
  bool muscle_lines = false;
  bool markers = false;
  bool joints = false;
  bool floor = true;
  bool wireframe = false;     // the skin's triangle edges over it
  bool normals = false;       // a short line along each skin vertex's normal
  float skin_opacity = 1.0f;  // < 1: the skin translucent over the bones
};

// An orbit camera around a target: the target is the followed pelvis (level, its x and z) or a
// fixed anchor, plus a pan offset.
struct OrbitCamera {
  float azimuth = 0.0f;    // deg about Y; 0 = from the right side (+Z), 90 = from the front (+X)
  float elevation = 8.0f;  // deg
  float distance = 3.0f;   // m
  bool follow = true;
  Eigen::Vector3f anchor{0.0f, 1.0f, 0.0f};          // the target when not following
  Eigen::Vector3f offset = Eigen::Vector3f::Zero();  // pan, added to the target

  void orbit(float d_azimuth, float d_elevation);
  // Pans by a fraction of the view (dx, dy in view heights) along the camera's right and up.
  void pan(float dx, float dy);
  void zoom(float factor);  // distance *= factor
};

enum class Preset { front, side, back, top };

struct SceneState {
  SkinStage stage = SkinStage::posed;
  ViewLayout layout = ViewLayout::skin;
  Layers layers;
  OrbitCamera camera;
};

class Scene {
 public:
  // Uploads the skin(s) and bone meshes into a new renderer of width x height (the window's
  // framebuffer). `in` must outlive the scene.
  Scene(const RenderInputs& in, const frames::SubjectBounds& bounds, int width, int height, int samples);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  render::Renderer& renderer() { return *renderer_; }
  int width() const;
  int height() const;
  bool has_template() const { return template_skin_ >= 0; }

  // The camera placed as `preset`, framing the subject in the state's layout, pan cleared
  // (following the pelvis or not is kept).
  void apply_preset(SceneState& state, Preset preset) const;
  // The distance that frames the subject from the camera's direction in the state's layout.
  void reframe(SceneState& state) const;
  // The side preset, following, no pan.
  void reset_camera(SceneState& state) const;
  // Switches following on or off without the view jumping.
  void set_follow(OrbitCamera& camera, bool follow, const frames::Frame& frame, SkinStage stage) const;

  // Renders `frame` as `state` says into the renderer's picture (not read back, not shown).
  void draw(const frames::Frame& frame, const SceneState& state);
  // The skin vertex under window pixel (x, y) (top-left origin, framebuffer pixels) in the last
  // drawn picture's skin view, or -1.
  int pick(float x, float y) const;
  // Camera of the last draw's (first) view.
  const render::Camera& last_camera() const { return last_camera_; }

 private:
  Eigen::Vector3f target(const OrbitCamera& camera, const frames::Frame& frame, SkinStage stage) const;
  Eigen::Vector3f follow_point(const frames::Frame& frame) const;

  const RenderInputs& in_;
  frames::SubjectBounds bounds_;
  std::unique_ptr<render::Renderer> renderer_;
  int skin_ = -1, template_skin_ = -1, fitted_skin_ = -1;
  std::vector<float> template_positions_, fitted_positions_, template_normals_, fitted_normals_;  // rest shapes
  Eigen::AlignedBox3f template_box_, fitted_box_;
  std::vector<render::BoneMeshId> bone_meshes_;
  render::View view_;
  // For picking: the skin view of the last draw and the positions it showed.
  render::Viewport last_viewport_;
  render::Camera last_camera_;
  const std::vector<float>* last_positions_ = nullptr;
  bool last_had_skin_ = false;
};

}  // namespace osimskin::app::viewer
