// Small pieces every scene builder shares (render::Stage for pictures, the viewer's scene):
// the colours of OpenSim-style scene parts and conversions from the model's types to the
// renderer's.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/render/renderer.hpp"

namespace osimskin::render {

inline constexpr Rgb kBoneColour{0.89f, 0.86f, 0.77f};
inline constexpr Rgb kGroundGeometryColour{0.60f, 0.62f, 0.64f};  // a treadmill or floor plate: quiet grey
inline constexpr Rgb kMarkerColour{1.0f, 0.42f, 0.71f};           // OpenSim's markers are pink
inline constexpr Rgb kJointColour{0.15f, 0.35f, 0.75f};

// The body the first joint moves (the pelvis of a gait model): what a following camera follows.
inline int root_body(const osim::Model& model) { return model.joints.empty() ? 0 : model.joints.front().child_body; }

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

}  // namespace osimskin::render
