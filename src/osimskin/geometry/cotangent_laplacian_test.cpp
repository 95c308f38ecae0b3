// The cotangent Laplacian against what it must satisfy: symmetric, rows summing to zero, the
// Dirichlet energy of a linear function on a flat patch exact, and the lumped mass summing to the
// area.
#include <gtest/gtest.h>

#include "osimskin/geometry/cotangent_laplacian.hpp"

namespace osimskin::geometry {
namespace {

// An n x n grid of unit-square cells on [0, 1]^2 at z = 0, each cell split along a diagonal
// (alternating, so that no direction is favoured).
void flat_grid(int n, MatrixX3dR& v, MatrixX3iR& f) {
  v.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) v.row(j * (n + 1) + i) << static_cast<double>(i) / n, static_cast<double>(j) / n, 0.0;
  f.resize(2 * n * n, 3);
  int t = 0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      if ((i + j) % 2 == 0) {
        f.row(t++) << a, b, d;
        f.row(t++) << a, d, c;
      } else {
        f.row(t++) << a, b, c;
        f.row(t++) << b, d, c;
      }
    }
  }
}

TEST(CotangentLaplacian, SymmetricRowsSumToZero) {
  MatrixX3dR v;
  MatrixX3iR f;
  flat_grid(6, v, f);
  v(10, 2) = 0.05;  // not quite flat
  const Eigen::SparseMatrix<double> l = cotangent_laplacian(v, f);
  const Eigen::MatrixXd d(l);
  EXPECT_LT((d - d.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((d * Eigen::VectorXd::Ones(d.rows())).cwiseAbs().maxCoeff(), 1e-12);
  // Negative semidefinite: -x^T L x >= 0 for any x.
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(d.rows(), -1.0, 2.0).array().sin();
  EXPECT_GE(-x.dot(d * x), 0.0);
}

TEST(CotangentLaplacian, DirichletEnergyOfALinearFunctionIsExact) {
  // u = 2x + 3y on the unit square: -u^T L u = sum over edges of w_ij (u_i - u_j)^2, which for a
  // piecewise-linear u is the integral of |grad u|^2 = 13 exactly.
  MatrixX3dR v;
  MatrixX3iR f;
  flat_grid(5, v, f);
  const Eigen::SparseMatrix<double> l = cotangent_laplacian(v, f);
  Eigen::VectorXd u(v.rows());
  for (Eigen::Index i = 0; i < v.rows(); ++i) u[i] = 2.0 * v(i, 0) + 3.0 * v(i, 1);
  EXPECT_NEAR(-u.dot(l * u), 13.0, 1e-10);
}

TEST(CotangentLaplacian, LumpedMassSumsToTheArea) {
  MatrixX3dR v;
  MatrixX3iR f;
  flat_grid(4, v, f);
  v.col(0) *= 3.0;  // a 3 x 1 rectangle
  const Eigen::VectorXd m = barycentric_vertex_areas(v, f);
  EXPECT_NEAR(m.sum(), 3.0, 1e-12);
  EXPECT_GT(m.minCoeff(), 0.0);
}

}  // namespace
}  // namespace osimskin::geometry
