// Shared wrap helpers (see wrap_geometry.hpp; formulas after OpenSim 4.6 WrapMath.cpp).
#include "osimskin/osim/wrap_geometry.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

namespace osimskin::osim {

std::optional<Quadrant> parse_quadrant(std::string_view name) {
  while (!name.empty() && std::isspace(static_cast<unsigned char>(name.front()))) name.remove_prefix(1);
  while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.remove_suffix(1);
  if (name.empty() || name == "all" || name == "ALL" || name == "All" || name == "Unassigned") return Quadrant{};
  int sign = 1;
  if (name.size() == 2 && (name[0] == '-' || name[0] == '+')) {
    sign = name[0] == '-' ? -1 : 1;
    name.remove_prefix(1);
  }
  if (name.size() != 1) return std::nullopt;
  switch (name[0]) {
    case 'x':
    case 'X': return Quadrant{0, sign};
    case 'y':
    case 'Y': return Quadrant{1, sign};
    case 'z':
    case 'Z': return Quadrant{2, sign};
    default: return std::nullopt;
  }
}

std::optional<WrapMethod> parse_wrap_method(std::string_view name) {
  if (name == "hybrid" || name == "Hybrid" || name == "HYBRID" || name == "Unassigned" || name.empty()) {
    return WrapMethod::hybrid;
  }
  if (name == "midpoint" || name == "Midpoint" || name == "MIDPOINT") return WrapMethod::midpoint;
  if (name == "axial" || name == "Axial" || name == "AXIAL") return WrapMethod::axial;
  return std::nullopt;
}

namespace {

Eigen::Vector3d ellipsoid_fan_point(const WrapArc& arc, double phi) {
  // The ray from a0 at angle phi in the fan's plane, to where it leaves the ellipsoid.
  const Eigen::Vector3d r = arc.basis.col(0) * std::cos(phi) + arc.basis.col(1) * std::sin(phi);
  const Eigen::Vector3d f1 = r.cwiseQuotient(arc.radii);
  const Eigen::Vector3d f2 = arc.a0.cwiseQuotient(arc.radii);
  const double a = f1.dot(f1), b = 2.0 * f1.dot(f2), c = f2.dot(f2) - 1.0;
  const double mu = (-b + std::sqrt(b * b - 4.0 * a * c)) / (2.0 * a);
  return (arc.a0 + mu * r) / arc.factor;
}

}  // namespace

Eigen::Vector3d arc_point(const WrapArc& arc, double t) {
  switch (arc.kind) {
    case ArcKind::helix: {
      const Eigen::Vector3d p = Eigen::AngleAxisd(t * arc.angle, arc.axis) * arc.start + arc.axis * (t * arc.axial);
      return arc.to_wrap.apply(p);
    }
    case ArcKind::circle: return Eigen::AngleAxisd(t * arc.angle, arc.axis) * arc.start;
    case ArcKind::ellipsoid: return ellipsoid_fan_point(arc, t * arc.segments * arc.dphi);
    case ArcKind::none: break;
  }
  return arc.start;
}

int arc_draw_segments(const WrapArc& arc) {
  constexpr double kStep = 2.0 * std::numbers::pi / 72.0;
  double turn = std::abs(arc.angle);
  if (arc.kind == ArcKind::ellipsoid) turn = std::abs(arc.dphi * arc.segments);
  if (arc.kind == ArcKind::none || !std::isfinite(turn)) return 1;
  return std::max(1, static_cast<int>(std::ceil(turn / kStep)));
}

namespace wrapmath {

double normalize_or_zero(const Eigen::Vector3d& v, Eigen::Vector3d& out) {
  const double mag = v.norm();
  if (mag >= std::numeric_limits<double>::epsilon()) {
    out = v / mag;
  } else {
    out.setZero();
  }
  return mag;
}

Eigen::Vector3d closest_point_on_line(const Eigen::Vector3d& p, const Eigen::Vector3d& line_point,
                                      const Eigen::Vector3d& line, double* t) {
  Eigen::Vector3d v1, v2;
  const double mag1 = normalize_or_zero(p - line_point, v1);
  const double mag2 = normalize_or_zero(line, v2);
  const double along = v1.dot(v2) * mag1;
  if (t) *t = along / mag2;
  return line_point + along * v2;
}

double distance_squared_to_line(const Eigen::Vector3d& p, const Eigen::Vector3d& line_point,
                                const Eigen::Vector3d& line) {
  const Eigen::Vector3d d = line_point - p;
  const Eigen::Vector3d n = line / line.norm();
  return (d - d.dot(n) * n).squaredNorm();
}

bool intersect_lines(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
                     const Eigen::Vector3d& p4, Eigen::Vector3d& near1, double& s, Eigen::Vector3d& near2, double& t) {
  Eigen::Vector3d v1, v2;
  const double mag1 = normalize_or_zero(p2 - p1, v1);
  const double mag2 = normalize_or_zero(p4 - p3, v2);
  const Eigen::Vector3d cross = v1.cross(v2);
  const double denom = cross.squaredNorm();
  if (std::abs(denom) <= 2e-13) {
    s = t = std::numeric_limits<double>::quiet_NaN();
    return false;
  }
  Eigen::Matrix3d m;
  m.row(0) = (p3 - p1).transpose();
  m.row(1) = v1.transpose();
  m.row(2) = cross.transpose();
  t = m.determinant() / denom;
  near2 = p3 + t * v2;
  m.row(1) = v2.transpose();
  s = m.determinant() / denom;
  near1 = p1 + s * v1;
  s /= mag1;
  t /= mag2;
  return true;
}

bool intersect_segment_plane(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& n, double d,
                             Eigen::Vector3d& out) {
  constexpr double kEps = 1e-5;
  const Eigen::Vector3d v = b - a;
  const double dot = v.dot(n);
  if (std::abs(dot) < kEps) return false;
  const double t = (-d - n.dot(a)) / dot;
  if (t < -kEps || t > 1.0 + kEps) return false;
  out = a + t * v;
  return true;
}

}  // namespace wrapmath

}  // namespace osimskin::osim
