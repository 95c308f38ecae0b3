// A rigid transform (rotation, then translation) with fixed-size Eigen storage, and the
// rotation conventions OpenSim uses.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace osimskin {

// X maps points from frame B to frame A: p_A = X.rotation * p_B + X.translation (X_AB).
struct RigidTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  static RigidTransform identity() { return {}; }

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return rotation * p + translation; }

  RigidTransform inverse() const {
    RigidTransform out;
    out.rotation = rotation.transpose();
    out.translation = -(out.rotation * translation);
    return out;
  }

  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = rotation;
    m.topRightCorner<3, 1>() = translation;
    return m;
  }
};

// X_AC = X_AB * X_BC.
inline RigidTransform operator*(const RigidTransform& a, const RigidTransform& b) {
  RigidTransform out;
  out.rotation.noalias() = a.rotation * b.rotation;
  out.translation.noalias() = a.rotation * b.translation;
  out.translation += a.translation;
  return out;
}

// Rotation by `angle` (radians) about a unit `axis`.
inline Eigen::Matrix3d axis_angle_rotation(const Eigen::Vector3d& unit_axis, double angle) {
  return Eigen::AngleAxisd(angle, unit_axis).toRotationMatrix();
}

// Body-fixed X-Y-Z Euler angles, OpenSim's and Simbody's convention for frame orientations
// and for BodyKinematics output: R = Rx(a) * Ry(b) * Rz(c).
Eigen::Matrix3d body_fixed_xyz_rotation(const Eigen::Vector3d& angles);

// The inverse of body_fixed_xyz_rotation, as Simbody's convertRotationToBodyFixedXYZ computes it
// (b in [-pi/2, pi/2]; at gimbal lock, c = 0).
Eigen::Vector3d body_fixed_xyz_angles(const Eigen::Matrix3d& rotation);

// X from a translation and body-fixed XYZ orientation, as OpenSim's frame properties give them.
inline RigidTransform transform_from_xyz(const Eigen::Vector3d& translation, const Eigen::Vector3d& orientation) {
  RigidTransform out;
  out.rotation = body_fixed_xyz_rotation(orientation);
  out.translation = translation;
  return out;
}

}  // namespace osimskin
