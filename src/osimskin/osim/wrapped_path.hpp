// A muscle's path with its wrap objects applied, as OpenSim 4.6's GeometryPath computes it.
//
// Algorithm: OpenSim/Simulation/Model/GeometryPath.cpp (computePath, applyWrapObjects,
// calcPathLengthChange, calcLengthAfterPathComputation) and WrapObject::wrapPathSegment. The
// active path points, then each PathWrap in turn (its old tangent points taken out first):
// every segment between the active points at the ends of its `range` is offered to the wrap
// object (in the object's frame); the first "mandatory" wrap wins, else the "wrapped" one that
// lengthens the path least; its two tangent points are inserted. With two or more wraps, up to 8
// rounds until the length changes by less than 0.5 mm; after the first round, if wrap 1 did not
// wrap and wrap 2 had an end inside its object, the first two swap. The length: straight
// segments, plus the surface length between the two tangent points of one wrap object. A wrap
// that fails, an inactive object, or "no wrap" leaves the segment straight. OpenSim's
// "previous wrap" memory is all but inert (its copies carry a NaN scale factor, so the tangent
// points it seeds are NaN); it only seeds the ellipsoid's surface point when a closest-point
// solve fails to converge. This version is stateless: the same q gives the same path. Own code.
//
// Moment arms (OpenSim's MomentArmSolver): the generalized force of a unit tension along the
// path, with coupled coordinates following their couplers. For a path frozen at q (its wrap
// points fixed on their bodies), that is -d/dq of the lengths of its segments between different
// bodies; `moment_arm` takes that derivative by central differences.
//
// Units: metres, radians. The hot path allocates nothing once a WrappedPath's buffers have grown.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/wrap_geometry.hpp"

namespace osimskin::osim {

// One point of the wrapped path: an active path point or a wrap's tangent point.
struct PathElement {
  Eigen::Vector3d ground = Eigen::Vector3d::Zero();  // in ground
  Eigen::Vector3d local = Eigen::Vector3d::Zero();   // in its body's frame
  int body = 0;
  int point = -1;            // index into Muscle::points, or -1 for a tangent point
  int wrap = -1;             // index into Muscle::wraps for a tangent point, else -1
  int wrap_object = -1;      // index into Model::wrap_objects for a tangent point, else -1
  int tangent = 0;           // for a tangent point: 0 (r1) or 1 (r2)
  double wrap_length = 0.0;  // on the second tangent point: the surface length to it
  // Where OpenSim takes the point to be when it measures the path (lengths, force directions):
  // `ground` for path points; for a tangent point, where it was the first time the path was
  // measured at this q (see AppliedWrap::measured).
  Eigen::Vector3d measured = Eigen::Vector3d::Zero();
};

// The result of one PathWrap in the current path.
struct AppliedWrap {
  bool present = false;          // its tangent points are in the path
  WrapResult result;             // in the wrap object's frame
  RigidTransform x_ground_wrap;  // the wrap object's frame in ground
  // OpenSim caches a point's ground location once per state (Point::getLocationInGround), and
  // a PathWrapPoint's cache is not cleared when a later round of applyWrapObjects moves it. So
  // with several wraps, lengths and moment arms use each tangent point where it was when first
  // measured. Kept, to give OpenSim's numbers (the gastrocnemii of Lai-Arnold: ~9 mm).
  Eigen::Vector3d measured[2];
  bool is_measured[2] = {false, false};
};

struct WrappedPath {
  std::vector<PathElement> elements;  // in path order
  std::vector<AppliedWrap> wraps;     // one per Muscle::wraps entry
  double length = 0.0;                // m, as OpenSim's GeometryPath length
  int rounds = 0;                     // rounds of wrapping run (several wraps: 1..8)
};

// Computes the wrapped path at q (all coordinates, couplers applied) with body transforms x_gb.
void compute_wrapped_path(const Model& model, const Muscle& muscle, const double* q,
                          std::span<const RigidTransform> x_gb, WrappedPath& out);

// Ground points of the path for drawing (appended to `out`, cleared first): every element, and
// between a wrap's two tangent points arc_draw_segments(arc) - 1 points on the surface. With
// `is_path_point`, per point 1 for the model's path points, 0 for tangent and arc points.
void wrapped_path_points(const WrappedPath& path, std::vector<Eigen::Vector3d>& out,
                         std::vector<char>* is_path_point = nullptr);

// The sum over `path`'s segments between different bodies of (b - a) . u, u the segment's
// measured direction (fixed) and a, b its ends moved with q (path points re-evaluated, tangent
// points fixed on their bodies): what OpenSim's moment arm differentiates (its unit tension acts
// along u at each point).
double frozen_length(const Model& model, const Muscle& muscle, const WrappedPath& path, const double* q,
                     std::span<const RigidTransform> x_gb);

// Scratch for moment_arm: a copy of q and body transforms.
struct MomentArmScratch {
  Eigen::VectorXd q;
  std::vector<RigidTransform> x_gb;
};

// OpenSim's moment arm of `path` (computed at q) about `coordinate` (m for rotational
// coordinates): -(dL/dq), the coordinate's dependents following their couplers, by central
// differences with step h.
double moment_arm(const Model& model, const Muscle& muscle, const WrappedPath& path, const double* q, int coordinate,
                  MomentArmScratch& scratch, double h = 1e-6);

}  // namespace osimskin::osim
