// The eq. 4 vertex solve: exact reproductions, the least-squares optimality of the solution, both
// factorisations, anchoring, and the normal matrix against the one BASH itself saved for the SCAPE
// template (shared/data/bash-model/data/SCAPE/matrixDGrad.bin).
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "osimskin/deform/deformation_gradient_solve.hpp"
#include "osimskin/io/mesh.hpp"
#include "support/synthetic_body.hpp"
#include "support/test_data.hpp"

namespace osimskin::deform {
namespace {

const SparseSolver kSolvers[] = {SparseSolver::cholmod, SparseSolver::umfpack};

TEST(DeformGradientSolve, IdentityGradientsReproduceTheRestMesh) {
  const fit::FittedBody tube = test::tube_chain({});
  for (SparseSolver solver : kSolvers) {
    DeformationGradientSolver s;
    s.precompute(tube.rest_vertices, tube.triangles, solver);
    EXPECT_EQ(s.anchors(), std::vector<int>{0});
    EXPECT_EQ(s.unknowns(), tube.rest_vertices.rows() - 1);
    EXPECT_GT(s.factor_nonzeros(), 0.0);
    const std::vector<Eigen::Matrix3d> identity(static_cast<std::size_t>(tube.triangles.rows()),
                                                Eigen::Matrix3d::Identity());
    MatrixX3dR out(tube.rest_vertices.rows(), 3);
    s.solve(identity, out);
    EXPECT_LT((out - tube.rest_vertices).cwiseAbs().maxCoeff(), 1e-10) << sparse_solver_name(solver);

    // Up to the anchored translation: moving the anchor moves everything.
    MatrixX3dR anchor(1, 3);
    anchor.row(0) = tube.rest_vertices.row(0) + Eigen::RowVector3d(0.1, -0.2, 0.3);
    s.solve(identity, anchor, out);
    for (Eigen::Index v = 0; v < out.rows(); ++v)
      ASSERT_LT((out.row(v) - tube.rest_vertices.row(v) - Eigen::RowVector3d(0.1, -0.2, 0.3)).norm(), 1e-10);
  }
}

TEST(DeformGradientSolve, ConstantRotationGivesTheRotatedMesh) {
  const test::SimpleMesh sphere = test::icosphere(3, 0.2);
  const Eigen::Matrix3d r = axis_angle_rotation(Eigen::Vector3d(1, 2, 3).normalized(), 1.1);
  for (SparseSolver solver : kSolvers) {
    DeformationGradientSolver s;
    s.precompute(sphere.vertices, sphere.triangles, solver);
    const std::vector<Eigen::Matrix3d> t(static_cast<std::size_t>(sphere.triangles.rows()), r);
    MatrixX3dR anchor(1, 3);
    anchor.row(0) = (r * sphere.vertices.row(0).transpose()).transpose();
    MatrixX3dR out(sphere.vertices.rows(), 3);
    s.solve(t, anchor, out);
    const MatrixX3dR expected = (r * sphere.vertices.transpose()).transpose();
    EXPECT_LT((out - expected).cwiseAbs().maxCoeff(), 1e-10) << sparse_solver_name(solver);
  }
}

TEST(DeformGradientSolve, SolutionIsTheLeastSquaresMinimiser) {
  const fit::FittedBody tube = test::tube_chain({});
  const Eigen::Index nv = tube.rest_vertices.rows(), nf = tube.triangles.rows();
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0.0, 0.2);
  std::vector<Eigen::Matrix3d> t(static_cast<std::size_t>(nf));
  for (auto& m : t) m = Eigen::Matrix3d::Identity() + Eigen::Matrix3d::NullaryExpr([&] { return n(rng); });
  MatrixX3dR anchor(1, 3);
  anchor << 0.5, 0.5, 0.5;
  MatrixX3dR x_chol(nv, 3), x_umf(nv, 3);
  DeformationGradientSolver chol, umf;
  chol.precompute(tube.rest_vertices, tube.triangles, SparseSolver::cholmod);
  umf.precompute(tube.rest_vertices, tube.triangles, SparseSolver::umfpack);
  chol.solve(t, anchor, x_chol);
  umf.solve(t, anchor, x_umf);
  EXPECT_LT((x_chol - x_umf).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(x_chol.row(0), anchor.row(0));

  // Optimality: the gradient of sum_f sum_i ||T_f vt_fi - (v_fi - v_f0)||^2 vanishes at every
  // free vertex, i.e. (L x - G^T d) is zero off the anchor. Built here independently of the solver.
  MatrixX3dR gtd = MatrixX3dR::Zero(nv, 3);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const int v0 = tube.triangles(f, 0);
    for (int i = 1; i <= 2; ++i) {
      const int vi = tube.triangles(f, i);
      const Eigen::RowVector3d d =
          (t[static_cast<std::size_t>(f)] * (tube.rest_vertices.row(vi) - tube.rest_vertices.row(v0)).transpose())
              .transpose();
      gtd.row(vi) += d;
      gtd.row(v0) -= d;
    }
  }
  const Eigen::SparseMatrix<double> l = deformation_gradient_normal_matrix(tube.triangles, nv);
  const Eigen::MatrixXd residual = Eigen::MatrixXd(l * Eigen::MatrixXd(x_chol)) - Eigen::MatrixXd(gtd);
  EXPECT_LT(residual.bottomRows(nv - 1).cwiseAbs().maxCoeff(), 1e-9);
}

// Soft positions (Sorkine et al. 2004): a rigid motion in both the gradients and the targets is
// reproduced exactly whatever the weights; no anchor is needed once a vertex has weight; large
// weights pull the solution onto the targets and small ones leave it near the gradients' shape.
TEST(DeformGradientSolve, SoftPositionsFollowConsistentTargetsAndPullInconsistentOnes) {
  const fit::FittedBody tube = test::tube_chain({});
  const Eigen::Index nv = tube.rest_vertices.rows();
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::RowVector3d t(0.3, -0.1, 0.2);
  MatrixX3dR moved(nv, 3);
  for (Eigen::Index v = 0; v < nv; ++v) moved.row(v) = tube.rest_vertices.row(v) * r.transpose() + t;
  const std::vector<Eigen::Matrix3d> rotation(static_cast<std::size_t>(tube.triangles.rows()), r);
  std::vector<double> weights(static_cast<std::size_t>(nv), 0.0);
  for (Eigen::Index v = 0; v < 8; ++v) weights[static_cast<std::size_t>(v)] = 10.0;  // one end held
  const MatrixX3dR no_anchors(0, 3);
  for (SparseSolver solver : kSolvers) {
    DeformationGradientSolver s;
    s.precompute(tube.rest_vertices, tube.triangles, solver, {}, weights);
    EXPECT_TRUE(s.anchors().empty()) << "a held component needs no anchor";
    EXPECT_EQ(s.unknowns(), nv);
    MatrixX3dR out(nv, 3);
    s.solve(rotation, no_anchors, moved, out);
    EXPECT_LT((out - moved).cwiseAbs().maxCoeff(), 1e-9) << sparse_solver_name(solver);

    // Identity gradients but the targets moved: the held end goes (nearly) to its targets, the
    // free end keeps the rest shape's offset from it.
    const std::vector<Eigen::Matrix3d> identity(static_cast<std::size_t>(tube.triangles.rows()),
                                                Eigen::Matrix3d::Identity());
    MatrixX3dR shifted = tube.rest_vertices;
    shifted.rowwise() += Eigen::RowVector3d(0.0, 0.05, 0.0);
    s.solve(identity, no_anchors, shifted, out);
    EXPECT_LT((out - shifted).cwiseAbs().maxCoeff(), 1e-9) << "a pure translation is consistent too";
  }
  // Heavier weights everywhere pull a solve with inconsistent gradients closer to its targets.
  const std::vector<Eigen::Matrix3d> identity(static_cast<std::size_t>(tube.triangles.rows()),
                                              Eigen::Matrix3d::Identity());
  double previous = 1e300;
  for (const double w : {0.01, 1.0, 100.0}) {
    DeformationGradientSolver s;
    s.precompute(tube.rest_vertices, tube.triangles, SparseSolver::cholmod, {},
                 std::vector<double>(static_cast<std::size_t>(nv), w));
    MatrixX3dR out(nv, 3);
    s.solve(identity, no_anchors, moved, out);
    const double off = (out - moved).norm();
    EXPECT_LT(off, previous) << w;
    previous = off;
  }
  EXPECT_LT(previous / moved.norm(), 0.01) << "weight 100 nearly pins every vertex";
  DeformationGradientSolver bad;
  EXPECT_THROW(
      bad.precompute(tube.rest_vertices, tube.triangles, SparseSolver::cholmod, {}, std::vector<double>(3, 1.0)),
      std::invalid_argument);
  EXPECT_THROW(bad.precompute(tube.rest_vertices, tube.triangles, SparseSolver::cholmod, {},
                              std::vector<double>(static_cast<std::size_t>(nv), -1.0)),
               std::invalid_argument);
}

TEST(DeformGradientSolve, OneAnchorPerComponent) {
  const test::SimpleMesh two =
      test::concatenate(test::box_mesh({0, 0, 0}, {0.5, 0.5, 0.5}), test::box_mesh({3, 0, 0}, {0.5, 1.0, 0.5}));
  EXPECT_EQ(component_anchors(two.triangles, two.vertices.rows()), (std::vector<int>{0, 8}));
  const std::vector<int> labels = connected_components(two.triangles, two.vertices.rows());
  EXPECT_EQ(labels[7], 0);
  EXPECT_EQ(labels[8], 1);

  DeformationGradientSolver s;
  EXPECT_THROW(s.precompute(two.vertices, two.triangles, SparseSolver::cholmod, std::vector<int>{3}),
               std::invalid_argument);
  EXPECT_THROW(s.precompute(two.vertices, two.triangles, SparseSolver::cholmod, std::vector<int>{3, 3, 9}),
               std::invalid_argument);
  EXPECT_FALSE(s.ready());
  s.precompute(two.vertices, two.triangles, SparseSolver::cholmod, std::vector<int>{5, 12});
  EXPECT_TRUE(s.ready());
  const std::vector<Eigen::Matrix3d> identity(12 * 2, Eigen::Matrix3d::Identity());
  MatrixX3dR out(two.vertices.rows(), 3);
  s.solve(identity, out);
  EXPECT_LT((out - two.vertices).cwiseAbs().maxCoeff(), 1e-12);

  EXPECT_THROW(s.solve(std::vector<Eigen::Matrix3d>(3), out), std::invalid_argument);
  DeformationGradientSolver fresh;
  EXPECT_THROW(fresh.solve(identity, out), std::logic_error);
}

// BASH's matrixDGrad.bin: int n; double[n] values; int n; int[n] rows; int n; int[n] column
// starts: L without vertex 0 (BASH fixes it), for the 25 000 triangles of its SCAPE template.
TEST(DeformGradientSolve, NormalMatrixIsBashsForTheScapeTemplate) {
  const std::string bytes = io::read_file_bytes(test::data("bash-model/data/SCAPE/matrixDGrad.bin"));
  std::size_t pos = 0;
  auto read_int = [&] {
    int v;
    std::memcpy(&v, bytes.data() + pos, 4);
    pos += 4;
    return v;
  };
  const int nnz = read_int();
  std::vector<double> values(static_cast<std::size_t>(nnz));
  std::memcpy(values.data(), bytes.data() + pos, 8 * values.size());
  pos += 8 * values.size();
  std::vector<int> rows(static_cast<std::size_t>(read_int()));
  std::memcpy(rows.data(), bytes.data() + pos, 4 * rows.size());
  pos += 4 * rows.size();
  std::vector<int> starts(static_cast<std::size_t>(read_int()));
  std::memcpy(starts.data(), bytes.data() + pos, 4 * starts.size());
  pos += 4 * starts.size();
  ASSERT_EQ(pos, bytes.size());
  const int n = static_cast<int>(starts.size()) - 1;
  ASSERT_EQ(n, 12499);

  // SCAPE.obj holds the 24 996 manifold triangles; Blender wrote each starting at BASH's second
  // corner, so BASH's (v0, v1, v2) is the file's (c, a, b).
  const io::TriangleMesh obj = io::read_mesh(test::data("bash-model/data/SCAPE/SCAPE.obj"));
  ASSERT_EQ(obj.vertices.rows(), 12500);
  ASSERT_EQ(obj.triangles.rows(), 24996);
  MatrixX3iR tri(obj.triangles.rows(), 3);
  tri.col(0) = obj.triangles.col(2);
  tri.col(1) = obj.triangles.col(0);
  tri.col(2) = obj.triangles.col(1);
  const Eigen::SparseMatrix<double> l = deformation_gradient_normal_matrix(tri, 12500);

  std::map<std::pair<int, int>, double> diff;  // BASH - ours, on the reduced indices
  for (int c = 0; c < n; ++c)
    for (int k = starts[static_cast<std::size_t>(c)]; k < starts[static_cast<std::size_t>(c) + 1]; ++k)
      diff[{rows[static_cast<std::size_t>(k)], c}] += values[static_cast<std::size_t>(k)];
  for (int c = 1; c < l.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(l, c); it; ++it)
      if (it.row() > 0) diff[{static_cast<int>(it.row()) - 1, c - 1}] -= it.value();
  // What remains are exactly the 4 triangles that are not in the OBJ: each adds 4 to the diagonal
  // and -4 off it, so the difference is itself such a matrix over at most 12 vertices.
  double diag = 0.0, off = 0.0;
  std::set<int> touched;
  for (const auto& [ij, v] : diff) {
    if (v == 0.0) continue;
    EXPECT_EQ(v, std::round(v));
    touched.insert(ij.first);
    touched.insert(ij.second);
    (ij.first == ij.second ? diag : off) += v;
  }
  EXPECT_EQ(diag, 16.0);
  EXPECT_EQ(off, -16.0);
  EXPECT_LE(touched.size(), 12u);
  EXPECT_GE(touched.size(), 3u);
}

}  // namespace
}  // namespace osimskin::deform
