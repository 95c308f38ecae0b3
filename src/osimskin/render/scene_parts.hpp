// The one scene builder for what a frame shows beside the skin, shared by render::Stage (pictures)
// and the viewer's scene: the bone meshes, the muscle lines, markers and joint centres in
// OpenSim's colours, and conversions from the model's types to the renderer's.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/frames/frame_source.hpp"
#include "osimskin/osim/bone_meshes.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/render/renderer.hpp"

namespace osimskin::render {

inline constexpr Rgb kBoneColour{0.89f, 0.86f, 0.77f};
inline constexpr Rgb kGroundGeometryColour{0.60f, 0.62f, 0.64f};  // a treadmill or floor plate: quiet grey
inline constexpr Rgb kMarkerColour{1.0f, 0.42f, 0.71f};           // OpenSim's markers are pink
inline constexpr Rgb kJointColour{0.15f, 0.35f, 0.75f};

using frames::root_body;

inline Eigen::Matrix4f to_matrix(const RigidTransform& x) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.topLeftCorner<3, 3>() = x.rotation.cast<float>();
  m.topRightCorner<3, 1>() = x.translation.cast<float>();
  return m;
}

// V x 3 doubles to the renderer's V * 3 floats.
inline std::vector<float> to_floats(const MatrixX3dR& v) {
  std::vector<float> out(static_cast<std::size_t>(v.size()));
  for (Eigen::Index k = 0; k < v.size(); ++k) out[static_cast<std::size_t>(k)] = static_cast<float>(v.data()[k]);
  return out;
}

inline Eigen::AlignedBox3f bounds_of(std::span<const float> p) {
  Eigen::AlignedBox3f box;
  for (std::size_t k = 0; k + 2 < p.size(); k += 3) box.extend(Eigen::Vector3f(p[k], p[k + 1], p[k + 2]));
  return box;
}

// A bone mesh in the renderer: its mesh id and the body it moves with.
struct BoneMeshId {
  int mesh = -1;
  int body = 0;
};
// Uploads the model's bone meshes (normals computed where a mesh has none).
std::vector<BoneMeshId> add_bone_meshes(Renderer& renderer, const osim::BoneMeshes& bones);

// The bone meshes posed by the frame's bodies (ground's own geometry, a treadmill or a floor
// plate, in quiet grey plastic that casts no shadow).
void add_bones(View& view, std::span<const BoneMeshId> bones, const frames::Frame& frame);
// The shown muscles' paths as tubes of `radius` (m) in OpenSim's activation colours, with a
// sphere at each path point (larger at the model's path points than on a wrap's arc).
void add_muscle_lines(View& view, const frames::Frame& frame, float radius);
// The model's markers (pink, as OpenSim draws them) and the joint centres (blue).
void add_markers(View& view, const frames::Frame& frame);
void add_joint_centres(View& view, const frames::Frame& frame);

}  // namespace osimskin::render
