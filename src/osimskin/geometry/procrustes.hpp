// Global rigid registration by weighted orthogonal Procrustes analysis (Schönemann,
// Psychometrika 31, 1966; the weighted least-squares form of Arun, Huang, Blostein 1987), the
// last step of BASH's SCAPE-space transformation (Schleicher et al., GRAPP 2021, section 5.2):
// eq. 4 recovers a mesh only up to position and orientation, and this restores them by
//
//   X = argmin_{R in SO(3), t} sum_i w_i || R x_i + t - y_i ||^2
//
// with x the solved vertices and y the skinned (LBS) ones. The paper's alignment was unweighted
// and "SCAPE shifted the feet"; weighting the feet heavily (foot_emphasis_weights) pins the soles
// to where skinning put them.
//
// Shapes: source, target N x 3 row-major; weights empty (all 1) or N non-negative values.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::geometry {

// The rigid transform X with X(source_i) ~ target_i (reflection-free; identity when the weights
// sum to 0). Allocation-free.
RigidTransform procrustes(Eigen::Ref<const MatrixX3dR> source, Eigen::Ref<const MatrixX3dR> target,
                          std::span<const double> weights = {});

// points_i <- X(points_i), in place.
void apply_transform(const RigidTransform& x, Eigen::Ref<MatrixX3dR> points);

// Per-vertex weights from per-body weights: w_v = sum_k weight(v, k) * body_weights[body(v, k)].
// out.size() == bodies.rows().
void vertex_weights_from_bodies(Eigen::Ref<const MatrixX4iR> bodies, Eigen::Ref<const MatrixX4fR> weights,
                                std::span<const double> body_weights, std::span<double> out);

}  // namespace osimskin::geometry
