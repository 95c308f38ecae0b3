// Forward kinematics of an osim::Model: body transforms in ground, markers, joint centres and
// muscle path points, for one vector of generalized coordinates q (internal units: radians and
// metres, in Model::coordinates order).
//
// The hot path allocates nothing: callers own the output buffers, sized once with the model.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::osim {

// Sets every coupled (dependent) coordinate from its independent one:
// q[dep] = scale_factor * f(q[indep]), in dependency order.
void apply_couplers(const Model& model, Eigen::Ref<Eigen::VectorXd> q);

// X_FM of one joint: the child frame M in the parent frame F, as OpenSim's CustomJoint
// (Simbody FunctionBased mobilizer) defines it: R = R(a0, v0) R(a1, v1) R(a2, v2), body-fixed,
// translation sum(v_i * t_i) in F.
RigidTransform joint_transform(const Joint& joint, const double* q);

// X_GB for every body (out.size() == model.bodies.size(); out[0] = identity), one pass down the
// tree. q must hold every coordinate, couplers already applied.
void body_transforms(const Model& model, const double* q, std::span<RigidTransform> out);

// Convenience: allocates and returns X_GB for every body (applies couplers to a copy of q).
std::vector<RigidTransform> body_transforms(const Model& model, const Eigen::VectorXd& q);

// Marker positions in ground (out.size() == model.markers.size()).
void marker_positions(const Model& model, std::span<const RigidTransform> x_gb, std::span<Eigen::Vector3d> out);

// Joint centres in ground: the origin of each joint's child frame M (out.size() == joints).
void joint_centers(const Model& model, std::span<const RigidTransform> x_gb, std::span<Eigen::Vector3d> out);

// Whether a path point is active at q (conditional points inside their range, inclusive).
bool path_point_active(const PathPoint& point, const double* q);

// A path point's location in its body frame at q (moving points evaluate their functions).
Eigen::Vector3d path_point_in_body(const PathPoint& point, const double* q);

// The muscle's path in ground for drawing, into `out` (cleared first); returns the count: the
// active path points with each wrap's two tangent points inserted, and between them points on
// the wrap surface, one per 5 degrees of turn (wrapped_path.hpp), so arcs draw smooth. Without
// wraps (or where none touches): the active path points.
// With `is_path_point`, per point 1 for the model's own path points (which OpenSim marks), 0 for
// tangent and arc points.
std::size_t muscle_path_points(const Model& model, const Muscle& muscle, const double* q,
                               std::span<const RigidTransform> x_gb, std::vector<Eigen::Vector3d>& out,
                               std::vector<char>* is_path_point = nullptr);

// The muscle-tendon length (m) as OpenSim's GeometryPath computes it: straight segments between
// the active path points, and over each wrap object the exact surface length between its
// tangent points (an ellipsoid's is OpenSim's 1 mm polyline). Allocates nothing once this
// thread's scratch path has grown.
double muscle_length(const Model& model, const Muscle& muscle, const double* q, std::span<const RigidTransform> x_gb);

}  // namespace osimskin::osim
