// Sphere wrapping (see wrap_sphere.hpp; algorithm after OpenSim 4.6 WrapSphere.cpp).
#include "osimskin/osim/wrap_sphere.hpp"

#include <cmath>
#include <numbers>

namespace osimskin::osim {

namespace {

using Eigen::Vector3d;
using wrapmath::dsign;
using wrapmath::normalize_or_zero;

// The two tangent points of the lines from p to the sphere, in the plane with normal n.
void tangent_points(const Vector3d& p, const Vector3d& n, double radius, Vector3d& a, Vector3d& b) {
  Vector3d y;
  normalize_or_zero(-p, y);
  const Vector3d z = n.cross(y);
  const double dist = p.norm();
  const double angle = std::asin(radius / dist);
  const double reach = dist * std::cos(angle);
  a = p + reach * (std::cos(angle) * y - std::sin(angle) * z);
  b = p + reach * (std::cos(angle) * y + std::sin(angle) * z);
}

}  // namespace

WrapResult wrap_sphere(const Vector3d& p1, const Vector3d& p2, double radius, Quadrant quadrant) {
  WrapResult res;
  if (p1.norm() < radius || p2.norm() < radius) {
    res.code = WrapCode::inside_radius;
    return res;
  }
  // The segment must enter and leave the sphere between its ends.
  const Vector3d ri = p1 - p2;
  const double a = ri.dot(ri), b = 2.0 * p2.dot(ri), c = p2.dot(p2) - radius * radius;
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return res;
  const double l1 = (-b + std::sqrt(disc)) / (2.0 * a);
  const double l2 = (-b - std::sqrt(disc)) / (2.0 * a);
  if (!(0.0 < l1 && l1 < 1.0) || !(0.0 < l2 && l2 < 1.0) || l1 < l2) return res;
  res.code = WrapCode::wrapped;

  Vector3d p1p2, np2;
  normalize_or_zero(p1 - p2, p1p2);
  normalize_or_zero(p2, np2);
  const Vector3d hp2 = p1p2.cross(np2);
  if (hp2.norm() < 0.00001) return res;  // through the centre: OpenSim's tangent points are NaN (see header)
  Vector3d n;
  normalize_or_zero(hp2, n);
  Vector3d r1a, r1b, r2a, r2b;
  tangent_points(p1, n, radius, r1a, r1b);
  tangent_points(p2, n, radius, r2a, r2b);
  Vector3d u1a, u1b, u2a, u2b;
  normalize_or_zero(r1a, u1a);
  normalize_or_zero(r1b, u1b);
  normalize_or_zero(r2a, u2a);
  normalize_or_zero(r2b, u2b);

  // The pair that bends least; (other1, other2) is the pair on the far side.
  Vector3d other1, other2;
  const double j1 = u1a.dot(u2a), j2 = u1a.dot(u2b), j3 = u1b.dot(u2a), j4 = u1b.dot(u2b);
  if (j1 > j2 && j1 > j3 && j1 > j4) {
    res.r1 = r1a, res.r2 = r2a, other1 = r1b, other2 = r2b;
  } else if (j2 > j3 && j2 > j4) {
    res.r1 = r1a, res.r2 = r2b, other1 = r1b, other2 = r2a;
  } else if (j3 > j4) {
    res.r1 = r1b, res.r2 = r2a, other1 = r1a, other2 = r2b;
  } else {
    res.r1 = r1b, res.r2 = r2b, other1 = r1a, other2 = r2a;
  }

  bool far_side_wrap = false;
  if (quadrant.sign != 0) {
    const int ax = quadrant.axis, sign = quadrant.sign;
    const bool on1 = dsign(p1[ax]) == sign, on2 = dsign(p2[ax]) == sign;
    if (on1 || on2) {
      double t = 0.0;
      const Vector3d mm = wrapmath::closest_point_on_line(Vector3d::Zero(), p1, p1p2, &t);
      t = -t;  // along p1 -> p2, in metres (OpenSim compares it with 0 and 1 as if a fraction)
      if (mm.squaredNorm() < radius * radius && t > 0.0 && t < 1.0) {
        res.code = WrapCode::mandatory;
      } else if (dsign(p1[ax]) != dsign(p2[ax]) && dsign(mm[ax]) != sign) {
        res.code = WrapCode::wrapped;
      } else {
        res.code = WrapCode::no_wrap;
        return res;
      }
    }
    if (!on1 || !on2) {
      Vector3d wrap_axis = Vector3d::Zero();
      wrap_axis[ax] = sign;
      Vector3d towards;
      normalize_or_zero(-p1 - p2, towards);
      if (u1a.dot(towards) > u1b.dot(towards)) {
        res.r1 = r1a, other1 = r1b;
      } else {
        res.r1 = r1b, other1 = r1a;
      }
      if (u2a.dot(towards) > u2b.dot(towards)) {
        res.r2 = r2a, other2 = r2b;
      } else {
        res.r2 = r2b, other2 = r2a;
      }
      Vector3d bend;
      normalize_or_zero((res.r1 - p1) + (res.r2 - p2), bend);
      if (bend.dot(wrap_axis) < 0.0) {
        res.r1 = other1;
        res.r2 = other2;
      }
      far_side_wrap = (res.r1 + res.r2).dot((res.r1 - p1) + (res.r2 - p2)) < 0.0;
    }
  }

  Vector3d r1n, r2n;
  normalize_or_zero(res.r1, r1n);
  normalize_or_zero(res.r2, r2n);
  double angle = std::acos(r1n.dot(r2n));
  if (far_side_wrap) angle = -(2.0 * std::numbers::pi - angle);
  res.length = radius * angle;
  res.arc.kind = ArcKind::circle;
  res.arc.start = res.r1;
  normalize_or_zero(r1n.cross(r2n), res.arc.axis);
  res.arc.angle = angle;
  res.has_path = true;
  return res;
}

}  // namespace osimskin::osim
