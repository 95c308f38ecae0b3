// Cylinder wrapping (see wrap_cylinder.hpp; algorithm after OpenSim 4.6 WrapCylinder.cpp).
#include "osimskin/osim/wrap_cylinder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

namespace osimskin::osim {

namespace {

using Eigen::Vector3d;
using wrapmath::dsign;
using wrapmath::normalize_or_zero;

const Vector3d kAxisPoint(0.0, 0.0, -1.0);
const Vector3d kAxis(0.0, 0.0, 1.0);
constexpr int kMaxAdjustments = 100;
constexpr double kTangencyThreshold = 0.1 * std::numbers::pi / 180.0;
const double kCosTangencyThreshold = std::cos(kTangencyThreshold);
constexpr double kWrapSegment = 0.002;  // m: OpenSim's spacing of drawn wrap points

// The two points where the lines from p (outside) touch the cylinder, in the plane normal to the
// axis through p. foot: p's closest point on the axis; returns |p - foot|.
double tangent_candidates(const Vector3d& p, double radius, Vector3d& foot, Vector3d& a, Vector3d& b) {
  foot = wrapmath::closest_point_on_line(p, kAxisPoint, kAxis);
  Vector3d v;
  const double dist = normalize_or_zero(p - foot, v);
  const double along = radius * (radius / dist);
  const Vector3d base = foot + along * v;
  const double half = std::sqrt(radius * radius - along * along);
  const Vector3d u = kAxis.cross(v);
  a = base + half * u;
  b = base - half * u;
  return dist;
}

double angle_between(const Vector3d& u, const Vector3d& v) { return std::acos(u.dot(v) / (u.norm() * v.norm())); }

// The cylinder's axis is z through the origin: the closest axis point to p, and a turn about it.
// (The helpers of the tangent-point iteration below, which with several wraps on a path runs
// ~30 times per wrap and dominates the cost, are written out for that axis.)
Vector3d axis_foot(const Vector3d& p) { return {0.0, 0.0, p.z()}; }
Vector3d turn_about_axis(const Vector3d& v, double c, double s) {
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

double z_of_unit(const Vector3d& v) {
  const double n = v.norm();
  return n >= std::numeric_limits<double>::epsilon() ? v.z() / n : 0.0;
}

// Slides tangent point r along the axis when the line p-r and the first helix piece r-w differ
// in their angle to the axis by more than the threshold: to 1.5 times the way to where the line
// p-w passes nearest the axis-parallel line through r. Returns whether it moved.
bool adjust_tangent_point(const Vector3d& p, Vector3d& r, const Vector3d& w) {
  // |acos a - acos b| > threshold, without the two acos: the difference lies in [0, pi], where
  // cos falls, so it is cos(difference) = a b + sqrt(1 - a^2) sqrt(1 - b^2) < cos(threshold).
  const double a = std::clamp(z_of_unit(r - p), -1.0, 1.0), b = std::clamp(z_of_unit(w - r), -1.0, 1.0);
  if (!(a * b + std::sqrt((1.0 - a * a) * (1.0 - b * b)) < kCosTangencyThreshold)) return false;
  const Eigen::Vector2d d = (w - p).head<2>(), off = (p - r).head<2>();
  const double dd = d.squaredNorm();
  if (!(dd > 0.0)) {  // p-w parallel to the axis: OpenSim's line intersection fails and r stays
    return true;
  }
  const double s = -off.dot(d) / dd;
  const double z = p.z() + s * (w.z() - p.z());
  r.z() += 1.5 * (z - r.z());
  return true;
}

// The helix from r1 to r2 (long_wrap: the long way round) and its length; with several wraps on
// the path, first nudges r1 and r2 towards tangency.
void spiral_path(const Vector3d& p1, const Vector3d& p2, double radius, bool long_wrap, bool single_wrap,
                 WrapResult& res) {
  const double sense = long_wrap ? -1.0 : 1.0;
  for (int iterations = 0;; ++iterations) {
    const double axial = res.r2.z() - res.r1.z();
    const Vector3d uu = res.r1 - axis_foot(res.r1), vv = res.r2 - axis_foot(res.r2);
    const double cross = uu.x() * vv.y() - uu.y() * vv.x(), dot = uu.dot(vv);
    double theta = std::atan2(cross, dot);
    if (long_wrap) theta = 2.0 * std::numbers::pi - theta;
    const double x = radius * theta;
    res.length = std::sqrt(x * x + axial * axial);
    res.arc.kind = ArcKind::helix;
    res.arc.axis = kAxis;
    res.arc.angle = sense * theta;
    res.arc.axial = axial;
    const int pieces = std::max(1, static_cast<int>(res.length / kWrapSegment));
    if (!single_wrap && pieces >= 2 && iterations < kMaxAdjustments) {
      const double t = 1.0 / pieces;
      // The helix points at t and 1 - t: turns by sense t theta and sense (1 - t) theta, the
      // second from the first and the whole turn (cos, sin of sense theta from uu and vv).
      const double c_t = std::cos(sense * t * theta), s_t = std::sin(sense * t * theta);
      const double norms = std::sqrt(uu.squaredNorm() * vv.squaredNorm());
      const double c_all = dot / norms, s_all = sense * (long_wrap ? -cross : cross) / norms;
      Vector3d w1 = turn_about_axis(res.r1, c_t, s_t);
      w1.z() += t * axial;
      const bool moved1 = adjust_tangent_point(p1, res.r1, w1);
      Vector3d w2 = turn_about_axis(res.r1, c_all * c_t + s_all * s_t, s_all * c_t - c_all * s_t);  // r1 as just moved
      w2.z() += (1.0 - t) * axial;
      const bool moved2 = adjust_tangent_point(p2, res.r2, w2);
      if (moved1 || moved2) continue;
    }
    res.arc.start = res.r1;
    res.has_path = true;
    return;
  }
}

}  // namespace

WrapResult wrap_cylinder(const Vector3d& p1, const Vector3d& p2, double radius, double length, Quadrant quadrant,
                         bool single_wrap) {
  WrapResult res;
  const double r2 = radius * radius;
  const bool constrained = quadrant.sign != 0;
  const int ax = quadrant.axis, sign = quadrant.sign;
  if (wrapmath::distance_squared_to_line(p1, kAxisPoint, kAxis) < r2 ||
      wrapmath::distance_squared_to_line(p2, kAxisPoint, kAxis) < r2) {
    res.code = WrapCode::inside_radius;
    return res;
  }
  res.code = WrapCode::wrapped;

  // The closest approach of the segment to the cylinder's axis segment.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Vector3d near12(nan, nan, nan), near00(nan, nan, nan);
  double t12 = nan, t00 = nan;
  wrapmath::intersect_lines(p1, p2, Vector3d(0, 0, -0.5 * length), Vector3d(0, 0, 0.5 * length), near12, t12, near00,
                            t00);
  const bool crosses = (near12 - near00).squaredNorm() < r2 && t12 > 0.0 && t12 < 1.0;
  if (!constrained) {
    if (!crosses) {
      res.code = WrapCode::no_wrap;
      return res;
    }
    res.code = WrapCode::mandatory;
  }

  Vector3d p11, p22, r1a, r1b, r2a, r2b;
  const double p11_dist = tangent_candidates(p1, radius, p11, r1a, r1b);
  const double p22_dist = tangent_candidates(p2, radius, p22, r2a, r2b);

  bool far_side_wrap = false, long_wrap = false;
  if (constrained) {
    const auto on = [&](const Vector3d& v) { return dsign(v[ax]) == sign; };
    if (on(p1) || on(p2)) {
      if (crosses) {
        res.code = WrapCode::mandatory;
      } else if (dsign(p1[ax]) != dsign(p2[ax]) && !on(near12)) {
        res.code = WrapCode::wrapped;
      } else {
        res.code = WrapCode::no_wrap;
        return res;
      }
    }
    const double alpha = angle_between(r1a - p11, r2b - p22);
    const double beta = angle_between(r1b - p11, r2a - p22);
    // Pair (r1b, r2a) or (r1a, r2b), whichever lies on the active side; the far side when the
    // other pair subtends the smaller angle.
    const auto pick_b_a = [&] {
      res.r1 = r1b;
      res.r2 = r2a;
      far_side_wrap = !(alpha > beta);
    };
    const auto pick_a_b = [&] {
      res.r1 = r1a;
      res.r2 = r2b;
      far_side_wrap = alpha > beta;
    };
    if (on(r1a) && on(r1b)) {
      on(r2a) ? pick_b_a() : pick_a_b();
    } else if (on(r1a)) {
      pick_a_b();
    } else if (on(r1b)) {
      pick_b_a();
    } else if (on(r2a)) {
      pick_b_a();
    } else if (on(r2b)) {
      pick_a_b();
    } else {  // no candidate on the active side
      if (alpha > beta) {
        res.r1 = r1a;
        res.r2 = r2b;
      } else {
        res.r1 = r1b;
        res.r2 = r2a;
      }
      far_side_wrap = true;
    }
    const Vector3d sum_musc = (res.r1 - p1) + (res.r2 - p2);
    const Vector3d sum_r = (res.r1 - p11) + (res.r2 - p22);
    long_wrap = sum_r.dot(sum_musc) < 0.0;
  } else {
    Vector3d u1a, u1b, u2a, u2b;
    normalize_or_zero(r1a - p11, u1a);
    normalize_or_zero(r1b - p11, u1b);
    normalize_or_zero(r2a - p22, u2a);
    normalize_or_zero(r2b - p22, u2b);
    const double d1 = u1a.dot(u2a), d2 = u1a.dot(u2b), d3 = u1b.dot(u2a), d4 = u1b.dot(u2b);
    if (d1 > d2 && d1 > d3 && d1 > d4) {
      res.r1 = r1a;
      res.r2 = r2a;
    } else if (d2 > d3 && d2 > d4) {
      res.r1 = r1a;
      res.r2 = r2b;
    } else if (d3 > d4) {
      res.r1 = r1b;
      res.r2 = r2a;
    } else {
      res.r1 = r1b;
      res.r2 = r2b;
    }
  }

  // The apex: where the plane through p1, p2 and the axis meets the cylinder's edge, on the
  // muscle's side (the other side for a far-side wrap).
  const Vector3d mpt = p1 + (p11_dist / (p11_dist + p22_dist)) * (p2 - p1);
  const Vector3d axispt = wrapmath::closest_point_on_line(mpt, kAxisPoint, kAxis);
  Vector3d l1, l2;
  normalize_or_zero(p1 - axispt, l1);
  normalize_or_zero(p2 - axispt, l2);
  Vector3d normal = l1.cross(l2).normalized();
  normalize_or_zero(normal, normal);
  Vector3d vert1, vert2;
  normalize_or_zero(kAxis.cross(normal), vert1);
  normalize_or_zero(normal.cross(kAxis), vert2);
  const Vector3d apex1 = axispt + radius * vert1, apex2 = axispt + radius * vert2;
  const bool first_nearer = (mpt - apex1).squaredNorm() < (mpt - apex2).squaredNorm();
  const Vector3d apex = (first_nearer != far_side_wrap) ? apex1 : apex2;

  // Slide r1 and r2 along the cylinder to the plane through p1, p2 and the apex.
  Vector3d uu, vv;
  normalize_or_zero(p1 - apex, uu);
  normalize_or_zero(p2 - apex, vv);
  normal = uu.cross(vv).normalized();
  const double d = -p1.dot(normal);
  Vector3d r1p, r2p;
  const bool r1_inter = wrapmath::intersect_segment_plane(res.r1 - 10.0 * kAxis, res.r1 + 10.0 * kAxis, normal, d, r1p);
  const bool r2_inter = wrapmath::intersect_segment_plane(res.r2 - 10.0 * kAxis, res.r2 + 10.0 * kAxis, normal, d, r2p);
  // OpenSim measures along the line through p11 in the direction of the position vector p22
  // (and p11 for r2); kept, since it decides whether a slide is taken.
  if (r1_inter) {
    const Vector3d c = wrapmath::closest_point_on_line(r1p, p11, p22);
    if ((c - p22).squaredNorm() < (p11 - p22).squaredNorm()) res.r1 = r1p;
  }
  if (r2_inter) {
    const Vector3d c = wrapmath::closest_point_on_line(r2p, p22, p11);
    if ((c - p11).squaredNorm() < (p22 - p11).squaredNorm()) res.r2 = r2p;
  }

  // Both tangent points beyond the cylinder's ends: no wrap.
  const double half = 0.5 * length;
  if ((res.r1[2] < -half || res.r1[2] > half) && (res.r2[2] < -half || res.r2[2] > half)) {
    res.code = WrapCode::no_wrap;
    return res;
  }
  spiral_path(p1, p2, radius, long_wrap, single_wrap, res);
  return res;
}

}  // namespace osimskin::osim
