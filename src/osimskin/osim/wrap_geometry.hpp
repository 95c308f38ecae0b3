// What every wrap kernel (wrap_cylinder, wrap_sphere, wrap_ellipsoid, wrap_torus) returns, and
// the small line/plane helpers they share.
//
// Algorithm source: OpenSim 4.6, OpenSim/Simulation/Wrap/WrapResult.h (the result), WrapMath.cpp
// (closest point on a line, intersection of two lines, of a segment and a plane: the same
// formulas, including their degenerate-case answers, so the kernels pick the same branches),
// WrapObject.cpp (quadrant names). Own code; no OpenSim text.
//
// Frames and units: every point is in the wrap object's own frame (its centre, its axes:
// the cylinder's axis is z, the torus's plane is z = 0), in metres.
#pragma once

#include <optional>
#include <string_view>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"

namespace osimskin::osim {

// OpenSim's WrapObject return codes (their numeric values matter: > 0 means "wrapped").
enum class WrapCode : int { inside_radius = -1, no_wrap = 0, wrapped = 1, mandatory = 2 };

// The half-space a wrap is constrained to: coordinate `axis` with sign `sign` (quadrant "+x",
// "-y", ...); sign == 0: no constraint ("all").
struct Quadrant {
  int axis = 0;
  int sign = 0;
};

// OpenSim's quadrant names (-x, x, +x, X, +X, ..., all, ALL, All; empty = all). nullopt: not one.
std::optional<Quadrant> parse_quadrant(std::string_view name);

// A PathWrap's method (used by the ellipsoid only).
enum class WrapMethod { hybrid, midpoint, axial };

// "hybrid", "midpoint", "axial" in OpenSim's spellings (lower, Capitalized, UPPER; "Unassigned"
// and empty mean hybrid). nullopt for anything else.
std::optional<WrapMethod> parse_wrap_method(std::string_view name);

// The surface path between the two tangent points, enough to draw it (`arc_point`). Kinds:
//  helix:     start rotated about `axis` through the origin by t * angle, advanced t * axial
//             along it (cylinder; torus: in the frame `to_wrap`);
//  circle:    start rotated about `axis` through the origin by t * angle (sphere);
//  ellipsoid: OpenSim's fan of rays from `a0` in the plane spanned by basis columns 0 and 1,
//             at angle t * segments * dphi from column 0, meeting the ellipsoid (centre 0,
//             semi-axes `radii`); all in the kernel's normalized units (divide by `factor`).
enum class ArcKind { none, helix, circle, ellipsoid };

struct WrapArc {
  ArcKind kind = ArcKind::none;
  RigidTransform to_wrap;  // the arc's frame in the wrap frame (identity but for the torus)
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double angle = 0.0;  // rad, signed
  double axial = 0.0;  // m
  // ellipsoid only
  Eigen::Vector3d a0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d radii = Eigen::Vector3d::Ones();
  Eigen::Matrix3d basis = Eigen::Matrix3d::Identity();
  double dphi = 0.0;
  int segments = 0;
  double factor = 1.0;
};

struct WrapResult {
  WrapCode code = WrapCode::no_wrap;
  // Whether the kernel produced a surface path (OpenSim: a non-empty wrap_pts). A wrap that
  // counts needs code > no_wrap and a path.
  bool has_path = false;
  Eigen::Vector3d r1 = Eigen::Vector3d::Zero();  // tangent point on the side of p1 (m)
  Eigen::Vector3d r2 = Eigen::Vector3d::Zero();  // tangent point on the side of p2 (m)
  double length = 0.0;                           // the surface path's length from r1 to r2 as OpenSim counts it (m)
  WrapArc arc;

  bool counts() const { return has_path && static_cast<int>(code) > 0; }
};

// A point of the surface path at fraction t (0: r1 side, 1: r2 side), in the wrap frame.
Eigen::Vector3d arc_point(const WrapArc& arc, double t);

// How many straight pieces draw the arc smoothly: one per 2 pi / 72 (5 degrees) of turn, at
// least 1 (for the ellipsoid, of OpenSim's fan angle).
int arc_draw_segments(const WrapArc& arc);

namespace wrapmath {

inline int dsign(double a) { return a >= 0.0 ? 1 : -1; }

// v / |v|, or zero when |v| < machine epsilon; returns |v|.
double normalize_or_zero(const Eigen::Vector3d& v, Eigen::Vector3d& out);

// Closest point to `p` on the line through `line_point` along `line` (any length; a zero
// direction gives line_point). t: the parameter in units of |line|.
Eigen::Vector3d closest_point_on_line(const Eigen::Vector3d& p, const Eigen::Vector3d& line_point,
                                      const Eigen::Vector3d& line, double* t = nullptr);

// Squared distance from p to the line through line_point along line.
double distance_squared_to_line(const Eigen::Vector3d& p, const Eigen::Vector3d& line_point,
                                const Eigen::Vector3d& line);

// The closest points of lines p1-p2 and p3-p4: near1 = p1 + s (p2 - p1), near2 = p3 + t (p4 - p3).
// false (s = t = NaN, points unchanged) when they are parallel.
bool intersect_lines(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& p3,
                     const Eigen::Vector3d& p4, Eigen::Vector3d& near1, double& s, Eigen::Vector3d& near2, double& t);

// Where segment a-b meets the plane n . x + d = 0 (n unit), within 1e-5 of its ends.
bool intersect_segment_plane(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& n, double d,
                             Eigen::Vector3d& out);

}  // namespace wrapmath

}  // namespace osimskin::osim
