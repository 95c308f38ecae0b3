// Area-weighted vertex normals (vertex_normals.hpp): the double sums, their unit form and the
// float forms the renderer and the glTF export use.
#include "osimskin/geometry/vertex_normals.hpp"

#include <cstdint>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace osimskin::geometry {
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

// A unit cube, outward winding, two triangles a face.
void cube(MatrixX3dR& vertices, MatrixX3iR& triangles) {
  vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) vertices.row(i) << (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  triangles.resize(12, 3);
  triangles << 0, 2, 1, 1, 2, 3,  // z = 0
      4, 5, 6, 5, 7, 6,           // z = 1
      0, 1, 4, 1, 5, 4,           // y = 0
      2, 6, 3, 3, 6, 7,           // y = 1
      0, 4, 2, 2, 4, 6,           // x = 0
      1, 3, 5, 3, 7, 5;           // x = 1
}

TEST(AreaWeightedNormals, CubeCornersPointOutAndSumToSixTimesTheVolumeGradient) {
  MatrixX3dR vertices;
  MatrixX3iR triangles;
  cube(vertices, triangles);
  MatrixX3dR sums(8, 3), unit(8, 3);
  area_weighted_normal_sums(vertices, triangles, sums);
  unit_area_weighted_normals(vertices, triangles, unit);
  const Eigen::RowVector3d centre(0.5, 0.5, 0.5);
  for (Eigen::Index v = 0; v < 8; ++v) {
    // Every corner's sum has the outward sign on each axis; the unit normal is the sum's direction.
    const Eigen::RowVector3d out = vertices.row(v) - centre;
    for (int k = 0; k < 3; ++k) EXPECT_GT(sums(v, k) * out(k), 0.0) << v;
    EXPECT_NEAR(unit.row(v).norm(), 1.0, 1e-15);
    EXPECT_LT((unit.row(v) - sums.row(v).normalized()).norm(), 1e-15);
  }
  // Moving every vertex by e along its sum changes the volume by e * sum |N|^2 / 6 to first order
  // (the cube's volume is 1).
  const double e = 1e-7;
  double slope = 0.0;
  for (Eigen::Index v = 0; v < 8; ++v) slope += sums.row(v).squaredNorm() / 6.0;
  MatrixX3dR moved = vertices + e * sums;
  double volume = 0.0;
  for (Eigen::Index f = 0; f < 12; ++f) {
    volume += moved.row(triangles(f, 0)).dot(moved.row(triangles(f, 1)).cross(moved.row(triangles(f, 2)))) / 6.0;
  }
  EXPECT_NEAR((volume - 1.0) / e, slope, 1e-5);
}

TEST(AreaWeightedNormals, LooseAndDegenerateVerticesGetZero) {
  MatrixX3dR vertices(5, 3);
  vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0, 9, 9, 9;
  MatrixX3iR triangles(2, 3);
  triangles << 0, 1, 2,  // a triangle in z = 0, normal +z
      0, 1, 3;           // degenerate (collinear)
  MatrixX3dR unit(5, 3);
  unit_area_weighted_normals(vertices, triangles, unit);
  EXPECT_EQ(unit.row(0), Eigen::RowVector3d(0, 0, 1));
  EXPECT_EQ(unit.row(3), Eigen::RowVector3d::Zero());
  EXPECT_EQ(unit.row(4), Eigen::RowVector3d::Zero()) << "on no triangle";
  MatrixX3dR wrong(4, 3);
  EXPECT_THROW(area_weighted_normal_sums(vertices, triangles, wrong), std::invalid_argument);
}

// The float kernels over flat arrays (the renderer's and the glTF export's inputs) agree with
// the double one to float precision, and all check their indices.
TEST(VertexNormals, FlatFloatArraysMatchTheDoubleKernel) {
  MatrixX3dR v;
  MatrixX3iR t;
  cube(v, t);
  v.row(7) << 1.3, 1.1, 0.9;  // not a unit cube any more: normals of unequal faces
  MatrixX3dR expected(8, 3);
  unit_area_weighted_normals(v, t, expected);
  std::vector<float> p(24), n32(24), ni(24);
  for (int i = 0; i < 24; ++i) p[static_cast<std::size_t>(i)] = static_cast<float>(v.data()[i]);
  std::vector<std::uint32_t> t32(t.data(), t.data() + t.size());
  std::vector<int> ti(t.data(), t.data() + t.size());
  vertex_normals(p, t32, n32);
  vertex_normals(p, ti, ni);
  for (int i = 0; i < 24; ++i) {
    EXPECT_NEAR(n32[static_cast<std::size_t>(i)], expected.data()[i], 1e-6) << i;
    EXPECT_EQ(n32[static_cast<std::size_t>(i)], ni[static_cast<std::size_t>(i)]) << i;
  }
  t32[5] = 8;
  EXPECT_THROW(vertex_normals(p, t32, n32), std::invalid_argument);
  ti[0] = -1;
  EXPECT_THROW(vertex_normals(p, ti, ni), std::invalid_argument);
}

// A block of a wider array (an Eigen::Ref with an outer stride) is read row by row.
TEST(VertexNormals, ReadsAStridedBlockOfAWiderArray) {
  MatrixX3dR v;
  MatrixX3iR t;
  cube(v, t);
  Eigen::Matrix<double, Eigen::Dynamic, 5, Eigen::RowMajor> wide =
      Eigen::Matrix<double, Eigen::Dynamic, 5, Eigen::RowMajor>::Constant(8, 5, 99.0);
  wide.leftCols(3) = v;
  MatrixX3dR from_block(8, 3), from_copy(8, 3);
  area_weighted_normal_sums(wide.leftCols(3), t, from_block);
  area_weighted_normal_sums(v, t, from_copy);
  EXPECT_EQ(from_block, from_copy);
}

}  // namespace
}  // namespace osimskin::geometry
