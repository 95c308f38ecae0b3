// Linear blend skinning (Magnenat-Thalmann, Laperrière, Thalmann, "Joint-dependent local
// deformations for hand animation and object grasping", Graphics Interface 1988; Lewis, Cordner,
// Fong, "Pose space deformation", SIGGRAPH 2000, eq. 1), the skinning of BASH's pose
// transformation (Schleicher et al., GRAPP 2021; src/osimskin/README.md step 4):
//
//   v'_i = sum_k w_ik M_{b_ik} v_i                  positions
//   n'_i = normalize(sum_k w_ik R_{b_ik} n_i)       normals (R = rotation of M; M is rigid, so
//                                                   the inverse transpose is R itself)
//
// Shapes: rest / rest_normals V x 3 and out V x 3 (row-major, caller-sized); bodies V x 4
// (indices into `bones`, -1 = unused slot); weights V x 4; bones one M_B per body
// (bone_transforms.hpp). Positions divide by the weights' sum, accumulated in double: FittedBody
// weights sum to 1 only to float precision, and this keeps a rigid motion rigid to double
// precision (a vertex without weight comes out at the origin). out may be the input itself. No
// allocation. std::invalid_argument for mismatched sizes or a body index outside `bones`.
#pragma once

#include <span>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::deform {

void linear_blend_skinning(Eigen::Ref<const MatrixX3dR> rest, Eigen::Ref<const MatrixX4iR> bodies,
                           Eigen::Ref<const MatrixX4fR> weights, std::span<const RigidTransform> bones,
                           Eigen::Ref<MatrixX3dR> out);

// Normals: unit length on output (a zero blend stays zero).
void linear_blend_skinning_normals(Eigen::Ref<const MatrixX3dR> rest_normals, Eigen::Ref<const MatrixX4iR> bodies,
                                   Eigen::Ref<const MatrixX4fR> weights, std::span<const RigidTransform> bones,
                                   Eigen::Ref<MatrixX3dR> out);

// The same for a fitted body's rest skin.
void linear_blend_skinning(const fit::FittedBody& body, std::span<const RigidTransform> bones,
                           Eigen::Ref<MatrixX3dR> out);

// Shared by the skinning kernels: std::invalid_argument unless rest, bodies, weights and out have
// the same row count (check_skin), or for a body index outside [0, bone_count) (throw_bad_body).
void check_skin(Eigen::Index rest_rows, Eigen::Ref<const MatrixX4iR> bodies, Eigen::Ref<const MatrixX4fR> weights,
                Eigen::Index out_rows, const char* who);
[[noreturn]] void throw_bad_body(const char* who, Eigen::Index vertex, int body, std::size_t bone_count);

}  // namespace osimskin::deform
