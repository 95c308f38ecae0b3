// The vertex solve of BASH's SCAPE-space transformation (Schleicher et al., GRAPP 2021, section
// 5.2, eq. 4; SCAPE: Anguelov et al., "SCAPE: Shape Completion and Animation of People",
// SIGGRAPH 2005, eq. 9): given one 3x3 transform T_f per triangle f (R_part(f) Q_f for a learned
// SCAPE model, a blended rotation otherwise), find the vertices whose triangle edges best follow
// the transformed rest edges:
//
//   min_v  sum_f sum_{i=1,2} || T_f vt_{f,i} - (v_{f,i} - v_{f,0}) ||^2,
//   vt_{f,i} = rest_{f,i} - rest_{f,0}          (the two edges leaving each triangle's first vertex)
//
// As the paper writes it, || R D Q vt - (v_0 - v_i) ||: the edge sign there is a typo, its own
// code (BASH libSCAPE decodeDefGradMesh) uses v_i - v_0 as here. With G the 2F x V edge operator,
// the normal equations are L v = G^T d with L = G^T G: L depends only on the triangles, so it is
// factorised once and each frame costs one right-hand side assembly and one back-substitution per
// coordinate (3 columns). L has the constant vectors (translation) in its null space, once per
// connected component; fixing one vertex per component (an anchor, BASH fixes vertex 0) makes the
// reduced matrix symmetric positive definite. The anchors' positions are the caller's: the
// rigid registration that follows (procrustes.hpp) removes any translation they imply.
//
// Soft positions (optional, our addition; the "soft constraints" of Sorkine et al., "Laplacian
// surface editing", SGP 2004, section 3): a weight lambda_v >= 0 per vertex adds
//
//   + sum_v lambda_v || v - p_v ||^2,      so L becomes L + diag(lambda), the right side + lambda p
//
// with the targets p_v given per frame (the skinned positions: the solve then keeps each vertex
// near where the bones put it, as strongly as its weight says, and joins the triangle transforms
// in between). A component with a positive weight needs no anchor.
//
// Two factorisations of the same reduced matrix: SuiteSparse CHOLMOD (simplicial sparse LDL^T
// with CHOLMOD's default fill-reducing ordering, the default) and UMFPACK (sparse LU with
// UMFPACK's default controls, including its iterative refinement: what BASH itself calls; kept
// for the benchmark comparison).
//
// Shapes: rest V x 3, triangles F x 3 (row-major); gradients F matrices; anchor_positions A x 3
// in anchors() order; out V x 3 (caller-sized). After precompute, solve() allocates nothing.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::deform {

enum class SparseSolver { cholmod, umfpack };
const char* sparse_solver_name(SparseSolver solver);

// L = G^T G (V x V, symmetric, rows summing to 0): per triangle (v0, v1, v2), +2 at (v0, v0), +1 at
// (v1, v1) and (v2, v2), -1 at (v0, v1), (v1, v0), (v0, v2), (v2, v0). std::invalid_argument for a
// vertex index outside [0, vertex_count).
Eigen::SparseMatrix<double> deformation_gradient_normal_matrix(Eigen::Ref<const MatrixX3iR> triangles,
                                                               Eigen::Index vertex_count);

// The connected component of every vertex (vertices joined by a triangle share one; a vertex in
// no triangle is a component of its own), numbered from 0 in order of their lowest vertex.
std::vector<int> connected_components(Eigen::Ref<const MatrixX3iR> triangles, Eigen::Index vertex_count);

// The lowest vertex of each component: the fewest anchors that make the solve definite.
std::vector<int> component_anchors(Eigen::Ref<const MatrixX3iR> triangles, Eigen::Index vertex_count);

class DeformationGradientSolver {
 public:
  DeformationGradientSolver();
  ~DeformationGradientSolver();
  DeformationGradientSolver(DeformationGradientSolver&&) noexcept;
  DeformationGradientSolver& operator=(DeformationGradientSolver&&) noexcept;
  DeformationGradientSolver(const DeformationGradientSolver&) = delete;
  DeformationGradientSolver& operator=(const DeformationGradientSolver&) = delete;

  // Builds the reduced L for these triangles and factorises it. anchors: the vertices held at
  // given positions, empty for component_anchors(); std::invalid_argument if a component has no
  // anchor or an index is out of range, std::runtime_error if the factorisation fails.
  // position_weights: empty, or lambda_v for every vertex (see above); with weights, anchors
  // empty means one anchor only in each component without a positive weight.
  void precompute(Eigen::Ref<const MatrixX3dR> rest, Eigen::Ref<const MatrixX3iR> triangles,
                  SparseSolver solver = SparseSolver::cholmod, std::span<const int> anchors = {},
                  std::span<const double> position_weights = {});

  // Per frame: eq. 4 for these per-triangle transforms, anchors placed at anchor_positions, the
  // soft positions (if any) pulled towards their rest positions.
  void solve(std::span<const Eigen::Matrix3d> gradients, Eigen::Ref<const MatrixX3dR> anchor_positions,
             Eigen::Ref<MatrixX3dR> out);
  // The same with soft-position targets (V x 3; read only where a weight is positive).
  void solve(std::span<const Eigen::Matrix3d> gradients, Eigen::Ref<const MatrixX3dR> anchor_positions,
             Eigen::Ref<const MatrixX3dR> targets, Eigen::Ref<MatrixX3dR> out);
  // The same with every anchor at its rest position.
  void solve(std::span<const Eigen::Matrix3d> gradients, Eigen::Ref<MatrixX3dR> out);

  bool ready() const;
  SparseSolver solver() const;
  const std::vector<int>& anchors() const;
  Eigen::Index vertex_count() const;
  Eigen::Index triangle_count() const;
  Eigen::Index unknowns() const;   // vertex_count() - anchors().size()
  double factor_nonzeros() const;  // nnz(L) for CHOLMOD, nnz(L) + nnz(U) for UMFPACK
  double factor_seconds() const;   // analysis + numeric factorisation of the last precompute
  bool supernodal() const;         // whether the CHOLMOD factor is supernodal (it is simplicial by choice)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace osimskin::deform
