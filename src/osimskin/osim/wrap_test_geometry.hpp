// Closed-form answers for the wrap kernels' tests: a taut string from a to b round a circle.
#pragma once

#include <cmath>
#include <numbers>

#include <Eigen/Core>

namespace osimskin::osim::test_geometry {

// The angle swept from direction a to direction b (2-D, about the origin): counter-clockwise
// when ccw, else clockwise; in [0, 2 pi).
inline double swept(const Eigen::Vector2d& a, const Eigen::Vector2d& b, bool ccw) {
  double d = std::atan2(b.y(), b.x()) - std::atan2(a.y(), a.x());
  if (!ccw) d = -d;
  while (d < 0.0) d += 2.0 * std::numbers::pi;
  while (d >= 2.0 * std::numbers::pi) d -= 2.0 * std::numbers::pi;
  return d;
}

// The length of the shortest string from a to b (both outside the circle of radius r about the
// origin) that goes round the circle in the given sense: two tangent lines and the arc between.
inline double string_round_circle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double r, bool ccw) {
  const double da = a.norm(), db = b.norm();
  const double arc = swept(a, b, ccw) - std::acos(r / da) - std::acos(r / db);
  return std::sqrt(da * da - r * r) + std::sqrt(db * db - r * r) + r * arc;
}

}  // namespace osimskin::osim::test_geometry
