// A straight line segment wrapped over a cylinder, as OpenSim 4.6 computes it.
//
// Algorithm: OpenSim/Simulation/Wrap/WrapCylinder.cpp (wrapLine, _make_spiral_path,
// _adjust_tangent_point): preliminary tangent points from each end's tangent lines, the
// quadrant's choice among them, an apex on the cylinder's edge, sliding the tangent points along
// the cylinder to the plane through both ends and the apex, then a helix ("spiral") from r1 to r2
// whose length is sqrt((R theta)^2 + axial^2). When the path has more than one wrap, OpenSim also
// nudges the tangent points until the lines meet the helix within 0.1 degree (up to 100 times);
// with a single wrap it does not (AnalyzeTool runs without visualization). Own code.
//
// Shapes and units: p1, p2 in the cylinder's frame (axis z, centred at the origin), metres;
// radius and length in metres. The result's points are in the same frame.
#pragma once

#include "osimskin/osim/wrap_geometry.hpp"

namespace osimskin::osim {

// single_wrap: the muscle's path has exactly one PathWrap (OpenSim's WrapResult::singleWrap).
WrapResult wrap_cylinder(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, double radius, double length,
                         Quadrant quadrant, bool single_wrap);

}  // namespace osimskin::osim
