// Ellipsoid wrapping (see wrap_ellipsoid.hpp; algorithm after OpenSim 4.6 WrapEllipsoid.cpp).
#include "osimskin/osim/wrap_ellipsoid.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/LU>

namespace osimskin::osim {

namespace {

using Eigen::Vector3d;
using wrapmath::dsign;
using wrapmath::normalize_or_zero;

constexpr double kTiny = 1e-8;        // squared residual at which a tangent point is found
constexpr double kBlendMin = 0.7073;  // hybrid: all fan at or below this |cos|
constexpr double kBlendMax = 0.9;     // hybrid: all axial at or above
constexpr int kFanSamples = 300;
constexpr double kBoundaryBlend = 0.3;  // hybrid: fade axial out near the chord's ends
constexpr double kSegment = 0.001;      // m: one surface piece per mm
constexpr int kMaxSegments = 499;
constexpr double kRoundoff = 2e-13;

// The closest point (x, y) on the ellipse (x/a)^2 + (y/b)^2 = 1 to (u, v).
void closest_on_ellipse(double a, double b, double u, double v, double& x, double& y) {
  const double a2 = a * a, b2 = b * b, a2u2 = a2 * u * u, b2v2 = b2 * v * v;
  const bool near_x = std::abs(u) <= kRoundoff, near_y = std::abs(v) <= kRoundoff;
  if (near_x && near_y) {
    if (a < b) {
      x = u < 0.0 ? -a : a;
      y = v;
    } else {
      x = u;
      y = v < 0.0 ? -b : b;
    }
    return;
  }
  if (near_x) {
    if (a >= b || std::abs(v) >= b - a2 / b) {
      x = u;
      y = v >= 0 ? b : -b;
    } else {
      y = b2 * v / (b2 - a2);
      const double ydb = y / b;
      x = a * std::sqrt(std::abs(1 - ydb * ydb));
    }
    return;
  }
  if (near_y) {
    if (b >= a || std::abs(u) >= a - b2 / a) {
      x = u >= 0 ? a : -a;
      y = v;
    } else {
      x = a2 * u / (a2 - b2);
      const double xda = x / a;
      y = b * std::sqrt(std::abs(1 - xda * xda));
    }
    return;
  }
  double t = (u / a) * (u / a) + (v / b) * (v / b) < 1.0 ? 0.0 : std::max(a, b) * std::sqrt(u * u + v * v);
  double p = 0.0, q = 0.0;
  for (int i = 0; i < 64; ++i) {
    p = t + a2;
    q = t + b2;
    const double f = p * p * q * q - a2u2 * q * q - b2v2 * p * p;
    if (std::abs(f) < 1e-9) break;
    t -= f / (2.0 * (p * q * (p + q) - a2u2 * q - b2v2 * p));
  }
  x = a2 * u / p;
  y = b2 * v / q;
}

// The closest point on the ellipsoid with semi-axes r to w. special_axis 0/1/2: w lies in that
// principal plane (use the ellipse there); -1: decide (a coordinate within roundoff of zero).
// Returns false, leaving out as it was, when Newton's iteration does not converge (OpenSim too).
bool closest_on_ellipsoid(const Vector3d& r, const Vector3d& w, Vector3d& out, int special_axis = -1) {
  if (special_axis < 0) {
    double smallest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      if (std::abs(w[i]) > kRoundoff) continue;
      const double sum = r.sum() - r[i];
      if (smallest > sum) {
        special_axis = i;
        smallest = sum;
      }
    }
  }
  if (special_axis == 0) {
    out[0] = w[0];
    closest_on_ellipse(r[1], r[2], w[1], w[2], out[1], out[2]);
    return true;
  }
  if (special_axis == 1) {
    out[1] = w[1];
    closest_on_ellipse(r[2], r[0], w[2], w[0], out[2], out[0]);
    return true;
  }
  if (special_axis == 2) {
    out[2] = w[2];
    closest_on_ellipse(r[0], r[1], w[0], w[1], out[0], out[1]);
    return true;
  }
  const Vector3d r2 = r.cwiseProduct(r);
  const double a2u2 = r2[0] * w[0] * w[0], b2v2 = r2[1] * w[1] * w[1], c2w2 = r2[2] * w[2] * w[2];
  double t = w.cwiseQuotient(r).squaredNorm() < 1.0 ? 0.0 : r.maxCoeff() * w.norm();
  for (int i = 0; i < 64; ++i) {
    const double p = t + r2[0], q = t + r2[1], s = t + r2[2];
    const double f = p * p * q * q * s * s - a2u2 * q * q * s * s - b2v2 * p * p * s * s - c2w2 * p * p * q * q;
    if (std::abs(f) < 1e-9) {
      out = Vector3d(r2[0] * w[0] / p, r2[1] * w[1] / q, r2[2] * w[2] / s);
      return true;
    }
    const double fp = 2.0 * (p * q * s * (q * s + p * s + p * q) - a2u2 * q * s * (q + s) - b2v2 * p * s * (p + s) -
                             c2w2 * p * q * (p + q));
    t -= f / fp;
  }
  return false;
}

// Residuals of a tangent point r (with d, the tangent plane's offset) for line end p: r in the
// plane (vs, vs4), on the ellipsoid, and p on r's tangent plane.
Eigen::Vector4d tangent_residuals(const Vector3d& r, double d, const Vector3d& p, const Vector3d& a, const Vector3d& vs,
                                  double vs4) {
  const Vector3d n = 2.0 * r.cwiseQuotient(a.cwiseProduct(a));
  return {vs.dot(r) + vs4, r.cwiseQuotient(a).squaredNorm() - 1.0, n.dot(r) + d, n.dot(p) + d};
}

// Moves r (on the ellipsoid, in the plane vs . x + vs4 = 0) until the line from p touches the
// ellipsoid there: OpenSim's damped Gauss-Newton with its step doubling, as written.
void tangent_point(double pe, Vector3d& r, const Vector3d& p, const Vector3d& a, const Vector3d& vs, double vs4) {
  if (std::abs(pe) < 0.0001) {
    r = p;
    return;
  }
  const Vector3d a2 = a.cwiseProduct(a);
  double d = -(2.0 * r.cwiseQuotient(a2)).dot(r);
  Eigen::Vector4d ee = tangent_residuals(r, d, p, a, vs, vs4);
  double ssqo = ee.squaredNorm(), ssq = ssqo;
  double alpha = 0.01;
  constexpr int kMaxIt = 50, kMaxIt2 = 1000;
  for (int nit = 0; ssq > kTiny && nit < kMaxIt; ++nit) {
    Eigen::Matrix4d dedth = Eigen::Matrix4d::Zero();
    for (int i = 0; i < 3; ++i) {
      dedth(i, 0) = vs[i];
      dedth(i, 1) = 2.0 * r[i] / a2[i];
      dedth(i, 2) = 2.0 * (2.0 * r[i]) / a2[i];
      dedth(i, 3) = 2.0 * p[i] / a2[i];
    }
    dedth(3, 2) = 1.0;
    dedth(3, 3) = 1.0;
    Vector3d pr, pm;
    normalize_or_zero(p - r, pr);
    normalize_or_zero(p, pm);
    const double pcos = pr.dot(pm);
    const double dd = pcos > 0.1 ? 1.0 - std::pow(pcos, 100) : 1.0;
    const Eigen::Vector4d v = -(dedth * ee);
    Eigen::Matrix4d dedth2 = dedth * dedth.transpose();
    const Eigen::Vector4d diag = dedth2.diagonal();
    Eigen::Vector4d vt = Eigen::Vector4d::Zero();
    const auto step = [&](double scale) {
      r += vt.head<3>() * scale;
      d += vt[3] * scale;
      ee = tangent_residuals(r, d, p, a, vs, vs4);
      ssqo = ssq;
      ssq = ee.squaredNorm();
    };
    // Raise the damping until a step does not worsen the residual (each try adds its step).
    for (int nit2 = 0; ssq >= ssqo && nit2 < kMaxIt2; ++nit2) {
      for (int i = 0; i < 4; ++i) dedth2(i, i) = diag[i] * (1.0 + alpha);
      vt = dd * (dedth2.inverse() * v) / 16.0;
      step(1.0);
      alpha *= 4.0;
    }
    alpha /= 8.0;
    // Then keep doubling the step while it improves, and take back the last one.
    double fakt = 0.5;
    for (int nit2 = 0; ssq <= ssqo && nit2 < kMaxIt2; ++nit2) {
      fakt *= 2.0;
      step(fakt);
    }
    r -= vt.head<3>() * fakt;
    d -= vt[3] * fakt;
    ee = tangent_residuals(r, d, p, a, vs, vs4);
    ssq = ee.squaredNorm();
    ssqo = ssq;
  }
}

// OpenSim's surface path from r1 to r2 (normalized units): the fan of rays in the plane
// (vs, vs4) from its point on the axis most normal to it. Sets the arc, the polyline's length,
// and the first and last interior points (for the far-side test); returns the piece count.
int surface_path(const Vector3d& r1, const Vector3d& r2, const Vector3d& a, const Vector3d& vs, double vs4,
                 bool far_side_wrap, double factor, WrapResult& res, Vector3d& first, Vector3d& last) {
  res.arc = WrapArc{};
  const double len = (r1 - r2).norm() / factor;
  if (len < kSegment) {
    res.length = len * factor;
    return 1;
  }
  const int segments = std::min(kMaxSegments, static_cast<int>(len / kSegment));
  int imax = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(vs[i]) > std::abs(vs[imax])) imax = i;
  }
  Vector3d a0 = Vector3d::Zero();
  a0[imax] = -vs4 / vs[imax];
  Vector3d ar1, ar2, vsz;
  normalize_or_zero(r1 - a0, ar1);
  normalize_or_zero(r2 - a0, ar2);
  const double phi0 = std::acos(ar1.dot(ar2));
  const double dphi = far_side_wrap ? -(2.0 * std::numbers::pi - phi0) / segments : phi0 / segments;
  normalize_or_zero(ar1.cross(ar2), vsz);
  WrapArc& arc = res.arc;
  arc.kind = ArcKind::ellipsoid;
  arc.a0 = a0;
  arc.radii = a;
  arc.basis.col(0) = ar1;
  arc.basis.col(1) = vsz.cross(ar1);
  arc.basis.col(2) = vsz;
  arc.dphi = dphi;
  arc.segments = segments;
  arc.factor = 1.0;  // normalized here; wrap_ellipsoid rescales
  Vector3d previous = r1;
  double length = 0.0;
  for (int i = 1; i < segments; ++i) {
    const Vector3d s = arc_point(arc, static_cast<double>(i) / segments);
    if (i == 1) first = s;
    last = s;
    length += (s - previous).norm();
    previous = s;
  }
  res.length = length + (r2 - previous).norm();
  return segments;
}

}  // namespace

WrapResult wrap_ellipsoid(const Vector3d& point1, const Vector3d& point2, const Vector3d& radii, Quadrant quadrant,
                          WrapMethod method) {
  WrapResult res;
  const double factor = 3.0 / radii.sum();
  const Vector3d p1 = point1 * factor, p2 = point2 * factor, a = radii * factor;
  const double p1e = p1.cwiseQuotient(a).squaredNorm() - 1.0;
  const double p2e = p2.cwiseQuotient(a).squaredNorm() - 1.0;
  if (p1e < -0.0001 || p2e < -0.0001) {
    res.code = WrapCode::inside_radius;
    return res;
  }
  const Vector3d p1p2 = p1 - p2;
  Vector3d p1m, p2m;
  normalize_or_zero(p1, p1m);
  normalize_or_zero(p2, p2m);
  if (std::abs(p1m.dot(p2m) - 1.0) < 0.0001) return res;  // both ends in one direction from the centre

  // Where the segment enters and leaves the ellipsoid.
  const Vector3d f1 = p1p2.cwiseQuotient(a), f2 = p2.cwiseQuotient(a);
  const double aa = f1.dot(f1), bb = 2.0 * f1.dot(f2), cc = f2.dot(f2) - 1.0;
  const double disc = bb * bb - 4.0 * aa * cc;
  if (disc < 0.0) return res;
  const double l1 = (-bb + std::sqrt(disc)) / (2.0 * aa), l2 = (-bb - std::sqrt(disc)) / (2.0 * aa);
  if (!(0.0 < l1 && l1 < 1.0) || !(0.0 < l2 && l2 < 1.0)) return res;
  Vector3d r1 = p2 + l1 * p1p2, r2 = p2 + l2 * p1p2;
  const Vector3d r1r2 = r2 - r1;

  // Axial candidates: where the chord crosses each principal plane, and the closest surface
  // point there; mu[i]: how normal the chord is to plane i.
  Vector3d mu;
  normalize_or_zero(p1p2, mu);
  mu = mu.cwiseAbs();
  Vector3d t, t_sv[3], t_c1[3];
  for (int i = 0; i < 3; ++i) {
    t[i] = -r1[i] / r1r2[i];
    t_sv[i] = r1 + t[i] * r1r2;
    t_c1[i].setZero();
    closest_on_ellipsoid(a, t_sv[i], t_c1[i], i);
  }
  int best = 0;
  for (int i = 1; i < 3; ++i) {
    if (mu[i] > mu[best]) best = i;
  }
  Vector3d c1 = Vector3d::Zero(), sv = Vector3d::Zero();
  double fan_weight = -std::numeric_limits<double>::infinity();
  if (method == WrapMethod::midpoint) {
    sv = r1 + 0.5 * (r2 - r1);
    closest_on_ellipsoid(a, sv, c1);
  } else {
    double mub = mu[best];
    if (method == WrapMethod::hybrid && mub > kBlendMin) {
      double s = 1.0;
      if (t[best] < 0.0 || t[best] > 1.0) {
        s = 0.0;
      } else if (t[best] < kBoundaryBlend) {
        s = t[best] / kBoundaryBlend;
      } else if (t[best] > 1.0 - kBoundaryBlend) {
        s = (1.0 - t[best]) / kBoundaryBlend;
      }
      if (s < 1.0) mub = kBlendMin + s * (mub - kBlendMin);
    }
    if (method == WrapMethod::axial || mub > kBlendMin) {
      c1 = t_c1[best];
      sv = t_sv[best];
    }
    if (method == WrapMethod::hybrid && mub < kBlendMax) {
      // The fan: the mean direction from chord points to their closest surface points.
      const Vector3d mid = r1 + 0.5 * r1r2;
      Vector3d v_sum = Vector3d::Zero();
      Vector3d c = t_c1[0];  // a solve that fails keeps the previous answer, as OpenSim's does
      for (int i = 1; i < kFanSamples - 1; ++i) {
        const Vector3d q = r1 + (static_cast<double>(i) / kFanSamples) * r1r2;
        closest_on_ellipsoid(a, q, c);
        Vector3d v;
        normalize_or_zero(c - q, v);
        v_sum += v;
      }
      normalize_or_zero(v_sum, v_sum);
      const Vector3d fan_target = mid + v_sum;
      if (mub <= kBlendMin) {
        closest_on_ellipsoid(a, fan_target, c1);
        sv = mid;
        fan_weight = 1.0;
      } else {
        const double tt = (mub - kBlendMin) / (kBlendMax - kBlendMin);
        Vector3d fan_c1 = t_c1[1];
        closest_on_ellipsoid(a, fan_target, fan_c1);
        const Vector3d blend = tt * c1 + (1.0 - tt) * fan_c1;
        sv = tt * sv + (1.0 - tt) * mid;
        closest_on_ellipsoid(a, blend, c1);
        fan_weight = 1.0 - tt;
      }
    }
  }
  if (method != WrapMethod::axial || (t[best] > 0.0 && t[best] < 1.0)) r1 = r2 = c1;

  // A quadrant mirrors c1 to its side (and pulls it towards the boundary by the fan's weight).
  if (quadrant.sign != 0 && dsign(c1[quadrant.axis]) != quadrant.sign) {
    const int ax = quadrant.axis;
    const double original = c1[ax];
    c1[ax] = -c1[ax];
    r1 = r2 = c1;
    // OpenSim would set a weight from mu here when no fan ran, but its test for "no fan yet"
    // (|fanWeight - -inf| <= 2e-13) is NaN <= 2e-13, always false: the weight stays -inf and
    // the pull below does not happen. Kept.
    fan_weight = std::min(fan_weight, 1.0);
    if (fan_weight > 0.0) {
      const double bisection = 0.5 * (original + c1[ax]);
      c1[ax] += fan_weight * (bisection - c1[ax]);
      const Vector3d target = c1;
      closest_on_ellipsoid(a, target, c1);
    }
  }

  // The plane through p1, p2 and c1 holds the tangent points.
  Vector3d vs;
  normalize_or_zero(p1p2.cross(p1 - c1), vs);
  const double vs4 = -vs.dot(c1);
  tangent_point(p1e, r1, p1, a, vs, vs4);
  tangent_point(p2e, r2, p2, a, vs, vs4);

  bool far_side_wrap = false;
  Vector3d first = r1, last = r2;
  int segments = surface_path(r1, r2, a, vs, vs4, far_side_wrap, factor, res, first, last);
  if (quadrant.sign != 0 && segments >= 2) {
    // A constrained path that leaves a tangent point backwards goes round the far side.
    Vector3d r1p1, r1w1, r2p2, r2w2;
    normalize_or_zero(p1 - r1, r1p1);
    normalize_or_zero(first - r1, r1w1);
    normalize_or_zero(p2 - r2, r2p2);
    normalize_or_zero(last - r2, r2w2);
    if (r1p1.dot(r1w1) > 0.0 || r2p2.dot(r2w2) > 0.0) {
      far_side_wrap = true;
      segments = surface_path(r1, r2, a, vs, vs4, far_side_wrap, factor, res, first, last);
    }
  }
  res.code = WrapCode::mandatory;
  res.has_path = true;
  res.length /= factor;
  res.r1 = r1 / factor;
  res.r2 = r2 / factor;
  res.arc.factor = factor;
  if (res.arc.kind == ArcKind::none) res.arc.start = res.r1;
  return res;
}

}  // namespace osimskin::osim
