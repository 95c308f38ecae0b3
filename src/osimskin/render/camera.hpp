// Cameras for OpenSim scenes (ground frame: X forward, Y up, Z to the subject's right, metres).
//
// A Camera is a value: eye, target, up and a vertical field of view. Presets place it around a
// subject's bounds so the whole box is in frame:
//   front  looks at the subject's front (from +X)        side   the right side, sagittal (from +Z)
//   back   from -X                                       top    from above, X up in the image
//   orbit  azimuth (deg, about Y, 0 = side view, 90 = front), elevation (deg), distance (m)
//   follow the side view, re-centred on the pelvis every frame (FollowCamera)
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace osimskin::render {

struct Camera {
  Eigen::Vector3f eye{0.0f, 1.0f, 4.0f};
  Eigen::Vector3f target{0.0f, 1.0f, 0.0f};
  Eigen::Vector3f up{0.0f, 1.0f, 0.0f};
  float fov_y_degrees = 30.0f;
  float near_plane = 0.05f;
  float far_plane = 100.0f;
};

// Right-handed look-at view matrix (world to camera, camera looks down -Z).
Eigen::Matrix4f view_matrix(const Camera& camera);
// OpenGL perspective projection (clip z in [-w, w]); aspect = width / height.
Eigen::Matrix4f projection_matrix(const Camera& camera, float aspect);

// A camera request from the command line: a preset name or "az,el,dist".
struct CameraSpec {
  enum class Kind { front, side, back, top, orbit, follow } kind = Kind::follow;
  float azimuth_degrees = 0.0f, elevation_degrees = 0.0f, distance = 0.0f;  // orbit; distance 0 = fit
};
// InputError (where "camera") for anything else, listing the accepted forms.
CameraSpec parse_camera_spec(std::string_view text);
std::string to_string(const CameraSpec& spec);

// The camera of `spec` framing `subject` (a box in ground) in an image of `aspect`, with a small
// margin; follow behaves as side here (FollowCamera moves it).
Camera frame_subject(const CameraSpec& spec, const Eigen::AlignedBox3f& subject, float aspect);

// Follows a point (the pelvis) horizontally, smoothed with no lag at constant speed, keeping the
// camera's height, direction and distance: the body stays in frame while the ground moves.
class FollowCamera {
 public:
  FollowCamera(const Camera& base, const Eigen::Vector3f& start);
  // Camera for the point at time t (s); times must not decrease.
  Camera at(const Eigen::Vector3f& point, double t);

 private:
  Camera base_;
  Eigen::Vector3f offset_;                              // eye - target of the base camera
  Eigen::Vector3f position_;                            // smoothed target (level), horizontal components followed
  Eigen::Vector3f velocity_ = Eigen::Vector3f::Zero();  // smoothed trend, m/s
  std::optional<double> last_t_;
};

}  // namespace osimskin::render
