// A straight line segment wrapped over an ellipsoid, as OpenSim 4.6 computes it.
//
// Algorithm: OpenSim/Simulation/Wrap/WrapEllipsoid.cpp (wrapLine, calcTangentPoint,
// CalcDistanceOnEllipsoid, findClosestPoint, closestPointToEllipse). In units normalized by
// 3 / (a + b + c): the segment must cut the ellipsoid; a surface point c1 is chosen by the
// PathWrap's method (midpoint: closest to the chord's midpoint; axial: closest to where the chord
// crosses the principal plane most normal to it; hybrid: a blend of axial with a 300-ray "fan"),
// the quadrant may mirror it; the plane through p1, p2 and c1 holds both tangent points, each
// found by a damped Gauss-Newton solve from c1; the surface path is OpenSim's fan of rays from
// the plane's point on the most normal axis, one per mm (at most 499 pieces), and its length is
// that polyline's (which is what OpenSim counts). Closest-point solves use Eberly's Newton
// iteration (Graphics Gems IV). Own code.
//
// Shapes and units: p1, p2 in the ellipsoid's frame (centre at the origin, semi-axes along x, y,
// z), metres; radii: the three semi-axes, metres. The result's points are in the same frame.
#pragma once

#include "osimskin/osim/wrap_geometry.hpp"

namespace osimskin::osim {

WrapResult wrap_ellipsoid(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& radii,
                          Quadrant quadrant, WrapMethod method);

}  // namespace osimskin::osim
