// Torus wrapping (see wrap_torus.hpp; algorithm after OpenSim 4.6 WrapTorus.cpp).
#include "osimskin/osim/wrap_torus.hpp"

#include <cmath>

#include "osimskin/osim/wrap_cylinder.hpp"

namespace osimskin::osim {

namespace {

using Eigen::Vector3d;
using wrapmath::dsign;

constexpr double kCylinderLength = 10000.0;

// OpenSim's residual for the point p + u n (n unit) nearest the circle of radius r in z = 0.
// (It doubles the circle term of d/du |x - circle|^2; its root, not the true one, places the
// cylinder, so it is kept.)
double circle_residual(const Vector3d& p, const Vector3d& n, double r, double u) {
  const double c2 = 2.0 * p.dot(n);
  const double c3 = p[0] * n[0] + p[1] * n[1];
  const double c4 = n[0] * n[0] + n[1] * n[1];
  const double c5 = p[0] * p[0] + p[1] * p[1];
  return c2 + 2.0 * u - 2.0 * r * (2.0 * c4 * u + 2.0 * c3) / std::sqrt(u * u * c4 + 2.0 * c3 * u + c5);
}

// The root of the residual nearest u = 0 downhill (Newton on the residual, steps halved while
// |residual| grows, at most 500 iterations); then the point on the line.
Vector3d line_point_nearest_circle(const Vector3d& from, const Vector3d& to, double r) {
  const Vector3d n = (to - from) / (to - from).norm();
  double u = 0.0;
  double f = circle_residual(from, n, r, u);
  for (int it = 0; it < 500 && std::abs(f) > 1e-12; ++it) {
    const double h = 1e-7 * std::max(1.0, std::abs(u));
    const double df = (circle_residual(from, n, r, u + h) - circle_residual(from, n, r, u - h)) / (2.0 * h);
    if (!(std::abs(df) > 0.0) || !std::isfinite(df)) break;
    double step = -f / df;
    double next = circle_residual(from, n, r, u + step);
    for (int k = 0; k < 40 && !(std::abs(next) < std::abs(f)); ++k) {
      step *= 0.5;
      next = circle_residual(from, n, r, u + step);
    }
    if (!(std::abs(next) < std::abs(f))) break;
    u += step;
    f = next;
  }
  return from + u * n;
}

double distance_to_circle(const Vector3d& x, double r) {
  return std::sqrt(x.squaredNorm() + r * r - 2.0 * r * std::hypot(x[0], x[1]));
}

}  // namespace

WrapResult wrap_torus(const Vector3d& p1, const Vector3d& p2, double inner_radius, double outer_radius,
                      Quadrant quadrant, bool single_wrap) {
  WrapResult none;  // no_wrap: OpenSim's findClosestPoint found no point on the quadrant's side
  const Vector3d a1 = line_point_nearest_circle(p1, p2, outer_radius);
  const Vector3d a2 = line_point_nearest_circle(p2, p1, outer_radius);
  const double d1 = distance_to_circle(a1, outer_radius), d2 = distance_to_circle(a2, outer_radius);
  bool use_first = d1 < d2;
  if (quadrant.sign != 0) {
    const bool on1 = dsign(a1[quadrant.axis]) == quadrant.sign, on2 = dsign(a2[quadrant.axis]) == quadrant.sign;
    if (!on1 && !on2) return none;
    if (on1 != on2) use_first = on1;
  }
  const Vector3d& a = use_first ? a1 : a2;
  const Vector3d closest = Vector3d(a[0], a[1], 0.0) * (outer_radius / std::hypot(a[0], a[1]));

  // The cylinder's frame: origin at the circle point, x towards the torus's axis, y = -z of the
  // torus, z along the circle.
  Eigen::Matrix3d rows;  // rows: the cylinder's axes in the torus frame
  Vector3d x_axis;
  wrapmath::normalize_or_zero(-closest, x_axis);
  const Vector3d y_axis(0.0, 0.0, -1.0);
  rows.row(0) = x_axis.transpose();
  rows.row(1) = y_axis.transpose();
  rows.row(2) = x_axis.cross(y_axis).transpose();
  RigidTransform cyl_in_torus;
  cyl_in_torus.rotation = rows.transpose();
  cyl_in_torus.translation = closest;
  const RigidTransform torus_in_cyl = cyl_in_torus.inverse();

  WrapResult res = wrap_cylinder(torus_in_cyl.apply(p1), torus_in_cyl.apply(p2), inner_radius, kCylinderLength,
                                 Quadrant{0, 1}, single_wrap);
  res.code = WrapCode::wrapped;  // whatever the cylinder said (see the header)
  if (!res.has_path) return res;
  res.r1 = cyl_in_torus.apply(res.r1);
  res.r2 = cyl_in_torus.apply(res.r2);
  res.arc.to_wrap = cyl_in_torus;
  return res;
}

}  // namespace osimskin::osim
