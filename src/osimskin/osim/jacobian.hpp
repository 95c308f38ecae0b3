// Analytic Jacobians of points fixed in bodies of an osim::Model with respect to its generalized
// coordinates, from the kinematic tree (no finite differences).
//
// For a point p (in ground) fixed in body b, column c of J = dp/dq is the sum, over every
// TransformAxis on the path from b to ground that is driven by coordinate c, of
//   rotation axis:    f'(q_c) * (a_G x (p - o_M))   a_G: the axis in ground as it stands after
//                                                   the joint's earlier (body-fixed) rotations;
//                                                   o_M: the joint's child frame origin M
//   translation axis: f'(q_c) * a_G                 a_G: the axis in ground (it acts in F)
// with f the axis function (identity without one). A coordinate may drive several axes of one
// joint (gait2392's knee: a rotation and two spline translations) and axes of several joints.
//
// Coupled coordinates (q_d = s * f(q_i), CoordinateCouplerConstraint) are not free: with
// CouplerMode::fold (the default) their contributions are folded into the independent
// coordinate with the factor s * f'(q_i) (through chains of couplers too), so their own columns
// stay zero and J is the total derivative along the constraint manifold. CouplerMode::partial
// keeps every coordinate's own partial derivative instead.
//
// The hot path allocates nothing: a JacobianWorkspace is sized once for a model; update() then
// evaluates the body transforms and the per-axis data at q, after which point_jacobian() fills
// caller-owned 3 x n blocks.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::osim {

enum class CouplerMode { fold, partial };

// How one coordinate's value moves with the free (independent) coordinates at the current q:
// d q[coordinate] / d q[independent] = factor, every other derivative zero. For a coordinate
// that is not coupled: independent == coordinate, factor == 1.
struct CoordinateDependence {
  int independent = -1;
  double factor = 1.0;
};

class JacobianWorkspace {
 public:
  // One axis of one joint, driven by a coordinate, as evaluated at the current q.
  struct AxisTerm {
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();    // in ground, already times d(axis value)/dq
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // rotation centre in ground (M's origin)
    int coordinate = -1;                               // the column it adds to
    bool rotation = false;
  };

  // Keeps a reference to `model`, which must outlive the workspace and not change shape.
  explicit JacobianWorkspace(const Model& model);

  // Evaluates X_GB of every body and every axis term at q (all coordinates, couplers already
  // applied, as body_transforms takes them). Allocates nothing.
  void update(const double* q, CouplerMode mode = CouplerMode::fold);

  const Model& model() const { return *model_; }
  CouplerMode mode() const { return mode_; }
  // X_GB at the q of the last update (index = body).
  std::span<const RigidTransform> body_transforms() const { return x_gb_; }
  // The axis terms of one joint (axes driven by a coordinate), at the last update.
  std::span<const AxisTerm> joint_terms(int joint) const {
    const auto j = static_cast<std::size_t>(joint);
    return {terms_.data() + joint_begin_[j], joint_begin_[j + 1] - joint_begin_[j]};
  }
  // The joints on the path from `body` up to ground (its own joint first).
  std::span<const int> path_joints(int body) const {
    const auto b = static_cast<std::size_t>(body);
    return {path_.data() + path_begin_[b], path_begin_[b + 1] - path_begin_[b]};
  }
  // d q[coordinate] / d q[independent] at the last update (identity under CouplerMode::partial).
  CoordinateDependence dependence(int coordinate) const { return dependence_[static_cast<std::size_t>(coordinate)]; }

 private:
  const Model* model_;
  CouplerMode mode_ = CouplerMode::fold;
  std::vector<RigidTransform> x_gb_;
  std::vector<RigidTransform> x_mb_;      // X_BM^-1 per joint, computed once
  std::vector<AxisTerm> terms_;           // per joint, in joint order (joint_begin_ delimits)
  std::vector<std::size_t> joint_begin_;  // joints + 1 entries
  std::vector<int> path_;                 // per body, the joints up to ground (flattened)
  std::vector<std::size_t> path_begin_;   // bodies + 1 entries
  std::vector<CoordinateDependence> dependence_;
};

// J = d p_G / d q for a point fixed in `body` whose position in ground (at the workspace's q)
// is `point_in_ground`. `out` must be 3 x model.dof(); it is overwritten.
void point_jacobian(const JacobianWorkspace& ws, int body, const Eigen::Vector3d& point_in_ground,
                    Eigen::Ref<Eigen::MatrixXd> out);

// The same with the columns remapped: the derivative with respect to coordinate c goes to
// column column_of[c] of `out`, or is dropped when column_of[c] < 0 (locked coordinates, say).
// column_of.size() == model.dof(). `out` (3 x any) is overwritten.
void point_jacobian(const JacobianWorkspace& ws, int body, const Eigen::Vector3d& point_in_ground,
                    std::span<const int> column_of, Eigen::Ref<Eigen::MatrixXd> out);

// Convenience (allocates): J (3 x dof) of the point `point_in_body` fixed in `body`, at q, for
// every coordinate. q need not have couplers applied: they are applied to a copy first.
Eigen::MatrixXd point_jacobian(const Model& model, const Eigen::VectorXd& q, int body,
                               const Eigen::Vector3d& point_in_body, CouplerMode mode = CouplerMode::fold);

}  // namespace osimskin::osim
