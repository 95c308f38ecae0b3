#include "osimskin/deform/vertex_normals.hpp"

#include <vector>

#include <gtest/gtest.h>

namespace osimskin::deform {
namespace {

TEST(VertexNormals, UnitCubeCornersPointOutwardAlongTheDiagonal) {
  MatrixX3dR v(8, 3);
  for (int i = 0; i < 8; ++i) v.row(i) << (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  // 12 outward (counter-clockwise from outside) triangles of the unit cube.
  MatrixX3iR t(12, 3);
  t << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  std::vector<float> n(24);
  vertex_normals(v, t, n);
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3f corner = v.row(i).cast<float>();
    const Eigen::Vector3f outward = (corner - Eigen::Vector3f::Constant(0.5f)).normalized();
    const Eigen::Vector3f got(n[3 * i], n[3 * i + 1], n[3 * i + 2]);
    EXPECT_NEAR(got.norm(), 1.0f, 1e-6f) << i;
    // Each corner has three faces; the two triangles per face split corners unevenly, so the
    // normal leans but stays within 20 degrees of the diagonal, on the outside.
    EXPECT_GT(got.dot(outward), 0.94f) << i;
  }
}

TEST(VertexNormals, WeightsByAreaAndLeavesUnusedVerticesZero) {
  // A big triangle in the XY plane (normal +Z) and a small one in XZ (normal -Y) sharing vertex 0.
  MatrixX3dR v(6, 3);
  v << 0, 0, 0, 10, 0, 0, 0, 10, 0, 1, 0, 0, 0, 0, -1, 5, 5, 5;
  MatrixX3iR t(2, 3);
  t << 0, 1, 2, 0, 3, 4;
  std::vector<float> n(18, 7.0f);
  vertex_normals(v, t, n);
  const Eigen::Vector3f n0(n[0], n[1], n[2]);
  // Area 50 along +Z, area 0.5 along +Y ((1,0,0) x (0,0,-1) = (0,1,0)): the big one dominates.
  EXPECT_NEAR(n0.z(), 50.0f / std::hypot(50.0f, 0.5f), 1e-6f);
  EXPECT_NEAR(n0.y(), 0.5f / std::hypot(50.0f, 0.5f), 1e-6f);
  EXPECT_EQ(n[15], 0.0f);
  EXPECT_EQ(n[16], 0.0f);
  EXPECT_EQ(n[17], 0.0f);
}

TEST(VertexNormals, RejectsWrongShapes) {
  MatrixX3dR v(3, 3);
  v.setZero();
  MatrixX3iR t(1, 3);
  t << 0, 1, 3;
  std::vector<float> n(9);
  EXPECT_THROW(vertex_normals(v, t, n), std::invalid_argument);
  std::vector<float> short_out(6);
  t << 0, 1, 2;
  EXPECT_THROW(vertex_normals(v, t, short_out), std::invalid_argument);
}

}  // namespace
}  // namespace osimskin::deform
