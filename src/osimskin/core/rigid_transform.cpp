#include "osimskin/core/rigid_transform.hpp"

#include <cmath>

namespace osimskin {

Eigen::Matrix3d body_fixed_xyz_rotation(const Eigen::Vector3d& angles) {
  const double ca = std::cos(angles.x()), sa = std::sin(angles.x());
  const double cb = std::cos(angles.y()), sb = std::sin(angles.y());
  const double cc = std::cos(angles.z()), sc = std::sin(angles.z());
  Eigen::Matrix3d r;
  // Rx(a) * Ry(b) * Rz(c), written out.
  r << cb * cc, -cb * sc, sb, ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb, sa * sc - ca * sb * cc,
      sa * cc + ca * sb * sc, ca * cb;
  return r;
}

Eigen::Vector3d body_fixed_xyz_angles(const Eigen::Matrix3d& r) {
  // Simbody's convertTwoAxesRotationToTwoAngles / ThreeAngles for the 1-2-3 body-fixed
  // sequence: b = atan2(r02, sqrt(r00^2 + r01^2)), a = atan2(-r12, r22), c = atan2(-r01, r00),
  // with the gimbal-lock branch folding c into a.
  const double b = std::atan2(r(0, 2), std::sqrt(r(0, 0) * r(0, 0) + r(0, 1) * r(0, 1)));
  double a = 0.0, c = 0.0;
  if (std::abs(std::abs(r(0, 2)) - 1.0) < 1e-15) {
    a = std::atan2(r(2, 1), r(1, 1));
    c = 0.0;
  } else {
    a = std::atan2(-r(1, 2), r(2, 2));
    c = std::atan2(-r(0, 1), r(0, 0));
  }
  return {a, b, c};
}

}  // namespace osimskin
