// The cotangent Laplacian and the lumped (barycentric) mass matrix of a triangle mesh.
//
// Pinkall and Polthier, "Computing discrete minimal surfaces and their conjugates" (1993);
// Meyer, Desbrun, Schroeder, Barr, "Discrete differential-geometry operators for triangulated
// 2-manifolds" (2002), eq. 8 for L and the barycentric cell for M:
//
//   L_ij = (cot a_ij + cot b_ij) / 2   for the edge ij (a, b: the angles opposite it)
//   L_ii = -sum_j L_ij                  (negative semidefinite; L 1 = 0)
//   M_ii = (sum of the areas of the triangles around i) / 3
//
// so that -x^T L x is the Dirichlet energy of the piecewise-linear x, and M^-1 L x approximates
// the Laplace-Beltrami operator at the vertices. Cotangents are clamped to +-1e3 (degenerate
// triangles). Vertices V x 3, triangles F x 3; both outputs V x V.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::geometry {

Eigen::SparseMatrix<double> cotangent_laplacian(const MatrixX3dR& vertices, const MatrixX3iR& triangles);

// The diagonal of M (length V).
Eigen::VectorXd barycentric_vertex_areas(const MatrixX3dR& vertices, const MatrixX3iR& triangles);

}  // namespace osimskin::geometry
