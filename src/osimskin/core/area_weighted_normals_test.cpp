// Area-weighted vertex normals in double precision (area_weighted_normals.hpp).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "osimskin/core/area_weighted_normals.hpp"

namespace osimskin {
namespace {

// A unit cube, outward winding, two triangles a face.
void cube(NormalsMatrix& vertices, NormalsTriangles& triangles) {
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
  NormalsMatrix vertices;
  NormalsTriangles triangles;
  cube(vertices, triangles);
  NormalsMatrix sums(8, 3), unit(8, 3);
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
  NormalsMatrix moved = vertices + e * sums;
  double volume = 0.0;
  for (Eigen::Index f = 0; f < 12; ++f) {
    volume += moved.row(triangles(f, 0)).dot(moved.row(triangles(f, 1)).cross(moved.row(triangles(f, 2)))) / 6.0;
  }
  EXPECT_NEAR((volume - 1.0) / e, slope, 1e-5);
}

TEST(AreaWeightedNormals, LooseAndDegenerateVerticesGetZero) {
  NormalsMatrix vertices(5, 3);
  vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0, 9, 9, 9;
  NormalsTriangles triangles(2, 3);
  triangles << 0, 1, 2,  // a triangle in z = 0, normal +z
      0, 1, 3;           // degenerate (collinear)
  NormalsMatrix unit(5, 3);
  unit_area_weighted_normals(vertices, triangles, unit);
  EXPECT_EQ(unit.row(0), Eigen::RowVector3d(0, 0, 1));
  EXPECT_EQ(unit.row(3), Eigen::RowVector3d::Zero());
  EXPECT_EQ(unit.row(4), Eigen::RowVector3d::Zero()) << "on no triangle";
  NormalsMatrix wrong(4, 3);
  EXPECT_THROW(area_weighted_normal_sums(vertices, triangles, wrong), std::invalid_argument);
}

}  // namespace
}  // namespace osimskin
