// The best rotation between two corresponding point sets (Kabsch, Acta Cryst. A32 1976 and A34
// 1978; Arun, Huang, Blostein, IEEE PAMI 9(5) 1987), as BASH uses it to carry each template
// part into SCAPE space (Schleicher et al., GRAPP 2021, section 5.2, eq. 2):
//
//   R = argmin_{R in SO(3)} sum_i w_i || R (s_i - s_bar) - (t_i - t_bar) ||^2
//
// with s_bar, t_bar the weighted centroids. H = sum_i w_i (s_i - s_bar)(t_i - t_bar)^T = U S V^T
// gives R = V diag(1, 1, d) U^T, d = sign(det(V U^T)): the reflection fix, so R is a rotation even
// when the best orthogonal map is a reflection (mirrored or planar/degenerate input).
//
// Shapes: source, target N x 3 row-major (row i corresponds to row i); weights empty (all 1) or
// one non-negative weight per row; indices (optional) select the rows used. Allocation-free.
// A set whose weights sum to 0 gives the identity.
#pragma once

#include <span>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::geometry {

struct RigidFit {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d source_centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_centroid = Eigen::Vector3d::Zero();
  double weight_sum = 0.0;

  // The rigid map s -> R (s - s_bar) + t_bar.
  RigidTransform transform() const {
    RigidTransform x;
    x.rotation = rotation;
    x.translation = target_centroid - rotation * source_centroid;
    return x;
  }
};

RigidFit kabsch(Eigen::Ref<const MatrixX3dR> source, Eigen::Ref<const MatrixX3dR> target,
                std::span<const double> weights = {});

// Over the rows `indices` only; weights empty or one per row of source (indexed by row, not by
// position in `indices`).
RigidFit kabsch(Eigen::Ref<const MatrixX3dR> source, Eigen::Ref<const MatrixX3dR> target, std::span<const int> indices,
                std::span<const double> weights = {});

// The rotation R maximising trace(R H) for a cross-covariance H = sum w (s - s_bar)(t - t_bar)^T.
Eigen::Matrix3d rotation_from_cross_covariance(const Eigen::Matrix3d& h);

}  // namespace osimskin::geometry
