// Dual quaternion skinning (Kavan, Collins, Zara, O'Sullivan, "Skinning with dual quaternions",
// I3D 2007; "Geometric skinning with approximate dual quaternion blending", ACM TOG 27(4), 2008):
// blending the bones' unit dual quaternions instead of their matrices keeps every blend rigid, so
// a twisted joint keeps its cross-section where linear blend skinning collapses ("candy wrapper").
//
//   q_hat_i = sum_k s_ik w_ik q_{b_ik},   q_i = q_hat_i / ||real(q_hat_i)||   (DLB, TOG 2008 eq. 4)
//   v'_i = q_i v_i q_i^*      (rotation by real(q_i), then translation 2 dual(q_i) real(q_i)^*)
//   n'_i = real(q_i) n_i real(q_i)^*
//
// Antipodality: q and -q are the same rigid motion; every influence is sign-aligned to the
// vertex's dominant (largest-weight) influence, s_ik = sign(<real q_{b_ik}, real q_dominant>).
// Only the rigid part of a bone transform is used (a rotation matrix that is not orthonormal is
// first projected onto SO(3) by SVD).
//
// Shapes: rest / rest_normals V x 3 and out V x 3 (row-major, caller-sized, may be the input);
// bodies V x 4 (-1 = unused), weights V x 4; one dual quaternion per body. A vertex with no
// weight keeps its rest position. No allocation per frame.
#pragma once

#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::deform {

// q = real + eps dual with real the rotation and dual = 0.5 * (0, t) * real.
struct DualQuaternion {
  Eigen::Quaterniond real = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond dual = Eigen::Quaterniond(0.0, 0.0, 0.0, 0.0);
};

// The unit dual quaternion of the rigid part of x.
DualQuaternion to_dual_quaternion(const RigidTransform& x);
// Back to a rigid transform (real part normalised first).
RigidTransform to_rigid_transform(const DualQuaternion& q);

// Precompute per frame: out[B] = to_dual_quaternion(bones[B]); sizes must match.
void bone_dual_quaternions(std::span<const RigidTransform> bones, std::span<DualQuaternion> out);

void dual_quaternion_skinning(Eigen::Ref<const MatrixX3dR> rest, Eigen::Ref<const MatrixX4iR> bodies,
                              Eigen::Ref<const MatrixX4fR> weights, std::span<const DualQuaternion> bones,
                              Eigen::Ref<MatrixX3dR> out);

void dual_quaternion_skinning_normals(Eigen::Ref<const MatrixX3dR> rest_normals, Eigen::Ref<const MatrixX4iR> bodies,
                                      Eigen::Ref<const MatrixX4fR> weights, std::span<const DualQuaternion> bones,
                                      Eigen::Ref<MatrixX3dR> out);

void dual_quaternion_skinning(const fit::FittedBody& body, std::span<const DualQuaternion> bones,
                              Eigen::Ref<MatrixX3dR> out);

// The nearest rotation to m (polar decomposition by SVD; det +1). Returns m itself when it is
// already orthonormal to 1e-12.
Eigen::Matrix3d nearest_rotation_matrix(const Eigen::Matrix3d& m);

}  // namespace osimskin::deform
