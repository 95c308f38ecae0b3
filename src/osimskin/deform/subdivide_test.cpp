// Loop subdivision: topology of closed and open meshes, the vertex masks, and skin weights.
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <utility>

#include <gtest/gtest.h>

#include "osimskin/deform/subdivide_body.hpp"
#include "osimskin/geometry/mesh_volume.hpp"
#include "osimskin/geometry/subdivide.hpp"
#include "support/synthetic_body.hpp"

namespace osimskin::deform {
namespace {

// Every directed edge exactly once and its reverse exactly once: a closed, consistently oriented
// manifold.
void expect_closed_oriented(const MatrixX3iR& t) {
  std::map<std::pair<int, int>, int> directed;
  for (Eigen::Index f = 0; f < t.rows(); ++f)
    for (int c = 0; c < 3; ++c) ++directed[{t(f, c), t(f, (c + 1) % 3)}];
  for (const auto& [e, n] : directed) {
    ASSERT_EQ(n, 1) << e.first << "-" << e.second;
    ASSERT_EQ(directed.count({e.second, e.first}), 1u) << "edge " << e.first << "-" << e.second << " is open";
  }
}

TEST(LoopSubdivision, ClosedMeshStaysClosedWithFourTimesTheTriangles) {
  const test::SimpleMesh ico = test::icosphere(0);
  const geometry::LoopSubdivision once = geometry::loop_subdivide(ico.vertices, ico.triangles);
  EXPECT_EQ(once.vertices.rows(), 12 + 30);
  EXPECT_EQ(once.triangles.rows(), 80);
  expect_closed_oriented(once.triangles);
  const geometry::LoopSubdivision twice = geometry::loop_subdivide(once.vertices, once.triangles);
  EXPECT_EQ(twice.vertices.rows(), 42 + 120);
  EXPECT_EQ(twice.triangles.rows(), 320);
  expect_closed_oriented(twice.triangles);
  // Euler characteristic 2, outward winding kept, and the smooth surface lies inside the hull.
  EXPECT_EQ(twice.vertices.rows() - 480 + 320, 2);
  const double v0 = geometry::signed_volume(ico.vertices, ico.triangles),
               v2 = geometry::signed_volume(twice.vertices, twice.triangles);
  EXPECT_GT(v2, 0.0);
  EXPECT_LT(v2, v0);
}

TEST(LoopSubdivision, AppliesLoopsMasks) {
  const test::SimpleMesh ico = test::icosphere(0);
  const geometry::LoopSubdivision s = geometry::loop_subdivide(ico.vertices, ico.triangles);
  // Even vertex of valence 5: beta = (5/8 - (3/8 + cos(2 pi / 5) / 4)^2) / 5.
  const double c = 0.375 + 0.25 * std::cos(2.0 * std::numbers::pi / 5.0);
  const double beta = (0.625 - c * c) / 5.0;
  for (int v = 0; v < 12; ++v) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::set<int> neighbours;
    for (Eigen::Index f = 0; f < ico.triangles.rows(); ++f)
      for (int k = 0; k < 3; ++k)
        if (ico.triangles(f, k) == v) {
          neighbours.insert(ico.triangles(f, (k + 1) % 3));
          neighbours.insert(ico.triangles(f, (k + 2) % 3));
        }
    ASSERT_EQ(neighbours.size(), 5u);
    for (int n : neighbours) sum += ico.vertices.row(n).transpose();
    const Eigen::Vector3d expected = (1.0 - 5.0 * beta) * ico.vertices.row(v).transpose() + beta * sum;
    EXPECT_LT((s.vertices.row(v).transpose() - expected).norm(), 1e-14);
  }
  // Odd vertices: 3/8 of the edge's ends, 1/8 of the two opposite corners.
  ASSERT_EQ(s.edge_vertices.rows(), 30);
  for (Eigen::Index e = 0; e < 30; ++e) {
    const int a = s.edge_vertices(e, 0), b = s.edge_vertices(e, 1);
    std::vector<int> opposite;
    for (Eigen::Index f = 0; f < ico.triangles.rows(); ++f) {
      std::set<int> tri{ico.triangles(f, 0), ico.triangles(f, 1), ico.triangles(f, 2)};
      if (tri.count(a) && tri.count(b)) {
        tri.erase(a);
        tri.erase(b);
        opposite.push_back(*tri.begin());
      }
    }
    ASSERT_EQ(opposite.size(), 2u);
    const Eigen::Vector3d expected =
        0.375 * (ico.vertices.row(a) + ico.vertices.row(b)).transpose() +
        0.125 * (ico.vertices.row(opposite[0]) + ico.vertices.row(opposite[1])).transpose();
    EXPECT_LT((s.vertices.row(12 + e).transpose() - expected).norm(), 1e-14);
  }
}

TEST(LoopSubdivision, UsesCreaseRulesOnBoundaries) {
  // A unit square of two triangles: every edge but the diagonal is a boundary.
  MatrixX3dR v(4, 3);
  v << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  MatrixX3iR t(2, 3);
  t << 0, 1, 2, 0, 2, 3;
  const geometry::LoopSubdivision s = geometry::loop_subdivide(v, t);
  EXPECT_EQ(s.vertices.rows(), 4 + 5);
  EXPECT_EQ(s.triangles.rows(), 8);
  for (Eigen::Index e = 0; e < 5; ++e) {
    const int a = s.edge_vertices(e, 0), b = s.edge_vertices(e, 1);
    const bool diagonal = (a == 0 && b == 2);
    const Eigen::RowVector3d expected =
        diagonal ? Eigen::RowVector3d(0.375 * (v.row(0) + v.row(2)) + 0.125 * (v.row(1) + v.row(3)))
                 : Eigen::RowVector3d(0.5 * (v.row(a) + v.row(b)));
    EXPECT_LT((s.vertices.row(4 + e) - expected).norm(), 1e-15);
  }
  // Vertex 0 lies on two boundary edges (to 1 and 3): 3/4 v0 + 1/8 (v1 + v3).
  EXPECT_LT((s.vertices.row(0) - (0.75 * v.row(0) + 0.125 * (v.row(1) + v.row(3)))).norm(), 1e-15);
  EXPECT_THROW(geometry::loop_subdivide(v, MatrixX3iR{{0, 1, 7}}), std::invalid_argument);
  EXPECT_THROW(geometry::loop_subdivide(v, MatrixX3iR{{0, 1, 1}}), std::invalid_argument);
}

TEST(LoopSubdivision, CarriesSkinWeights) {
  test::TubeChainSpec spec;
  spec.ring_vertices = 12;
  spec.rings_per_segment = 6;
  spec.blend = 0.5;
  const fit::FittedBody body = test::tube_chain(spec);
  const fit::FittedBody fine = loop_subdivide(body);
  EXPECT_EQ(fine.triangles.rows(), 4 * body.triangles.rows());
  expect_closed_oriented(fine.triangles);
  EXPECT_EQ(fine.body_names, body.body_names);
  EXPECT_EQ(fine.bind.size(), body.bind.size());
  EXPECT_EQ(fine.template_name, body.template_name);
  const Eigen::Index nv = body.rest_vertices.rows();
  ASSERT_EQ(fine.weight_values.rows(), fine.rest_vertices.rows());
  for (Eigen::Index v = 0; v < fine.weight_values.rows(); ++v) {
    float sum = 0.0f;
    for (int k = 0; k < 4; ++k) {
      if (fine.weight_bodies(v, k) < 0) {
        EXPECT_EQ(fine.weight_values(v, k), 0.0f);
      }
      sum += fine.weight_values(v, k);
    }
    ASSERT_NEAR(sum, 1.0f, 1e-6f) << "vertex " << v;
  }
  EXPECT_EQ(fine.weight_values.topRows(nv), body.weight_values);

  // An edge vertex gets the mean of its ends' weights: find one between two different blends.
  const geometry::LoopSubdivision s = geometry::loop_subdivide(body.rest_vertices, body.triangles);
  int checked = 0;
  for (Eigen::Index e = 0; e < s.edge_vertices.rows(); ++e) {
    const int a = s.edge_vertices(e, 0), b = s.edge_vertices(e, 1);
    std::map<int, double> expected;
    for (int end : {a, b})
      for (int k = 0; k < 4; ++k)
        if (body.weight_bodies(end, k) >= 0) expected[body.weight_bodies(end, k)] += 0.5 * body.weight_values(end, k);
    std::map<int, double> got;
    for (int k = 0; k < 4; ++k)
      if (fine.weight_bodies(nv + e, k) >= 0) got[fine.weight_bodies(nv + e, k)] = fine.weight_values(nv + e, k);
    ASSERT_EQ(got.size(), expected.size());
    for (const auto& [bb, w] : expected) EXPECT_NEAR(got[bb], w, 1e-6);
    if (expected.size() == 2 && body.weight_values(a, 0) != body.weight_values(b, 0)) ++checked;
  }
  EXPECT_GT(checked, 0);

  // More than four bodies on an edge: the four largest are kept and renormalised.
  fit::FittedBody tiny;
  tiny.rest_vertices = MatrixX3dR{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tiny.triangles = MatrixX3iR{{0, 1, 2}};
  tiny.weight_bodies = MatrixX4iR{{1, 2, 3, 4}, {5, 6, 7, 8}, {1, -1, -1, -1}};
  tiny.weight_values = MatrixX4fR{{0.4f, 0.3f, 0.2f, 0.1f}, {0.35f, 0.25f, 0.25f, 0.15f}, {1.0f, 0.0f, 0.0f, 0.0f}};
  const fit::FittedBody t2 = loop_subdivide(tiny);
  const geometry::LoopSubdivision ts = geometry::loop_subdivide(tiny.rest_vertices, tiny.triangles);
  for (Eigen::Index e = 0; e < 3; ++e)
    if (ts.edge_vertices(e, 0) == 0 && ts.edge_vertices(e, 1) == 1) {
      // Halves: 1: .2, 5: .175, 2: .15, 6: .125 | 7: .125 (tie with 6, lower index wins), 3: .1, ...
      EXPECT_EQ(t2.weight_bodies.row(3 + e), Eigen::RowVector4i(1, 5, 2, 6));
      const float total = 0.2f + 0.175f + 0.15f + 0.125f;
      EXPECT_NEAR(t2.weight_values(3 + e, 0), 0.2f / total, 1e-6f);
      EXPECT_NEAR(t2.weight_values(3 + e, 3), 0.125f / total, 1e-6f);
    }
}

}  // namespace
}  // namespace osimskin::deform
