// Tests for the template helpers (body/template.hpp) on a unit cube: volume, closed and
// outward surfaces, bounds, skin weights, lookups and invariants.
#include "osimskin/body/template.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "osimskin/core/error.hpp"
#include "support/input_error.hpp"

namespace osimskin::body {
namespace {

using test::expect_input_error;

// A unit cube, outward triangles.
BodyTemplate cube() {
  BodyTemplate t;
  t.name = "cube";
  t.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) t.vertices.row(i) << (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  t.triangles.resize(12, 3);
  t.triangles << 0, 2, 1, 1, 2, 3,  // z = 0, normal -z
      4, 5, 6, 5, 7, 6,             // z = 1, normal +z
      0, 1, 4, 1, 5, 4,             // y = 0, normal -y
      2, 6, 3, 3, 6, 7,             // y = 1, normal +y
      0, 4, 2, 2, 4, 6,             // x = 0, normal -x
      1, 3, 5, 3, 7, 5;             // x = 1, normal +x
  return t;
}

TEST(Template, VolumeAndSurfaceChecks) {
  BodyTemplate t = cube();
  EXPECT_NEAR(mesh_volume(t), 1.0, 1e-12);
  EXPECT_TRUE(surface_edges(t.triangles).closed_and_consistent());
  EXPECT_EQ(surface_edges(t.triangles).edges, 18);
  // Far from the origin the volume is still exact.
  BodyTemplate far = t;
  far.vertices.rowwise() += Eigen::RowVector3d(1e6, -2e6, 3e6);
  EXPECT_NEAR(mesh_volume(far), 1.0, 1e-6);
  // Inward: negative, and require_closed_outward flips it.
  BodyTemplate in = t;
  in.triangles.col(1).swap(in.triangles.col(2));
  EXPECT_NEAR(mesh_volume(in), -1.0, 1e-12);
  require_closed_outward(in.vertices, in.triangles, "cube.obj");
  EXPECT_NEAR(mesh_volume(in), 1.0, 1e-12);
  // One triangle flipped: inconsistent.
  BodyTemplate bad = t;
  std::swap(bad.triangles(3, 1), bad.triangles(3, 2));
  EXPECT_EQ(surface_edges(bad.triangles).misoriented_edges, 3);
  expect_input_error([&] { require_closed_outward(bad.vertices, bad.triangles, "cube.obj"); }, "misoriented");
  // One triangle missing: open.
  MatrixX3iR open = t.triangles.topRows(11);
  EXPECT_EQ(surface_edges(open).boundary_edges, 3);
  expect_input_error([&] { require_closed_outward(t.vertices, open, "cube.obj"); }, "cube.obj");
  // Bounds.
  EXPECT_TRUE(bounds(t).min().isApprox(Eigen::Vector3d::Zero()));
  EXPECT_TRUE(bounds(t).max().isApprox(Eigen::Vector3d::Ones()));
}

TEST(Template, SkinWeightsAndLookups) {
  const SkinWeights w = build_skin_weights(3, {{0, 1, 2.0},
                                               {0, 0, 2.0},
                                               {0, 1, 4.0},  // repeated pair adds up
                                               {1, 2, 1.0},
                                               {1, 0, 1e-5},  // tiny weight dropped
                                               {2, 0, -1.0},
                                               {2, 1, std::nan("")}});  // nothing usable
  ASSERT_EQ(w.vertex_count(), 3);
  ASSERT_EQ(w.influence_count(0), 2);
  EXPECT_EQ(w.bones[0], 0);
  EXPECT_FLOAT_EQ(w.weights[0], 0.25f);
  EXPECT_EQ(w.bones[1], 1);
  EXPECT_FLOAT_EQ(w.weights[1], 0.75f);
  ASSERT_EQ(w.influence_count(1), 1);
  EXPECT_EQ(w.bones[2], 2);
  EXPECT_FLOAT_EQ(w.weights[2], 1.0f);
  EXPECT_EQ(w.influence_count(2), 0);
  EXPECT_EQ(w.max_influences(), 2);

  BodyTemplate t = cube();
  t.bones = {{"a", -1, {0, 0, 0}, {0, 1, 0}, {}}, {"b", 0, {0, 1, 0}, {0, 2, 0}, {}}};
  t.joints = {{"j", {1, 2, 3}}};
  t.markers = {{"m", {4, 5, 6}}};
  EXPECT_EQ(bone_index(t, "b"), 1);
  EXPECT_EQ(bone_index(t, "c"), -1);
  EXPECT_EQ(joint_position(t, "j").value(), Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(joint_position(t, "m").has_value());
  EXPECT_EQ(marker_position(t, "m").value(), Eigen::Vector3d(4, 5, 6));
  // Invariants: weights must cover the vertices.
  EXPECT_THROW(check_invariants(t), std::logic_error);
  std::vector<Influence> all;
  for (int v = 0; v < 8; ++v) all.push_back({v, v % 2, 1.0});
  t.weights = build_skin_weights(8, all);
  EXPECT_NO_THROW(check_invariants(t));
  t.bones[0].parent = 1;  // a parent after its child
  EXPECT_THROW(check_invariants(t), std::logic_error);
}

}  // namespace
}  // namespace osimskin::body
