// A straight line segment wrapped over the inside of a torus, as OpenSim 4.6 computes it.
//
// Algorithm: OpenSim/Simulation/Wrap/WrapTorus.cpp (wrapLine, findClosestPoint,
// calcCircleResids): find the point of the torus's core circle (radius outer_radius, in the plane
// z = 0) nearest the segment, by solving OpenSim's residual for the point on the line (from each
// end in turn; OpenSim uses MINPACK's lmdif, here a safeguarded Newton solve of the same
// residual, which has the same root), keep the better one (or the one on the quadrant's side),
// and wrap over a cylinder of radius inner_radius there, tangent to the circle, constrained to
// the side facing the torus's centre (WrapCylinder with quadrant +x, length 10 000 m). The
// result is the cylinder's, mapped back, always with code "wrapped" as OpenSim's (so a far
// segment whose ends both lie away from the torus's axis can wrap round the tube's inner side).
// When the cylinder does not wrap, OpenSim's tangent points are NaN (its previous-wrap scale
// factor is NaN after every copy), so that result never wins the segment comparison: here it has
// no path, which the caller treats the same way. Own code.
//
// Shapes and units: p1, p2 in the torus's frame (centre at the origin, axis z), metres; radii
// in metres. The result's points are in the same frame.
#pragma once

#include "osimskin/osim/wrap_geometry.hpp"

namespace osimskin::osim {

WrapResult wrap_torus(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, double inner_radius, double outer_radius,
                      Quadrant quadrant, bool single_wrap);

}  // namespace osimskin::osim
