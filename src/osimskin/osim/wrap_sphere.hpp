// A straight line segment wrapped over a sphere, as OpenSim 4.6 computes it.
//
// Algorithm: OpenSim/Simulation/Wrap/WrapSphere.cpp (wrapLine): the segment must cut the
// sphere; each end's two tangent points lie in the plane through both ends and the centre; the
// pair that bends least is taken (a quadrant may flip it to the other side), and the surface
// path is the great-circle arc between them, length R * angle. Quirk kept: a constrained wrap
// that goes the long way round has a negative angle, so OpenSim counts a negative arc length.
// When the segment passes (within 1e-5 rad) through the centre OpenSim falls back on its
// previous wrap's tangent points times a scale factor that is always NaN there, so the wrap
// never wins: here it is "wrapped" without a path, which counts the same. Own code.
//
// Shapes and units: p1, p2 in the sphere's frame (centre at the origin), metres; radius in
// metres. The result's points are in the same frame.
#pragma once

#include "osimskin/osim/wrap_geometry.hpp"

namespace osimskin::osim {

WrapResult wrap_sphere(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, double radius, Quadrant quadrant);

}  // namespace osimskin::osim
