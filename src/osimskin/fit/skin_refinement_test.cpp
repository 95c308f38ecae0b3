// The skin refinement (skin_refinement.hpp) on spheres: no constraint moves nothing, one pull moves
// the skin there and fades with distance, a bone sample outside ends under the skin by its
// margin, markers inside or far outside end in their band.
#include <cmath>

#include <gtest/gtest.h>

#include "osimskin/fit/skin_refinement.hpp"
#include "osimskin/geometry/self_intersection.hpp"
#include "osimskin/geometry/surface_distance.hpp"
#include "support/synthetic_body.hpp"

namespace osimskin::fit {
namespace {

test::SimpleMesh ball() { return test::icosphere(4, 0.1); }  // 5120 triangles, radius 10 cm

TEST(SkinRefiner, NoConstraintsMoveNothing) {
  const auto m = ball();
  SkinRefiner r(m.vertices, m.triangles, 0.03, 10.0);
  EXPECT_EQ(r.solve({}).cwiseAbs().maxCoeff(), 0.0);
}

TEST(SkinRefiner, OnePullMovesTheSkinThereAndFadesAway) {
  const auto m = ball();
  // The triangle nearest the +X pole, pulled 1 cm outward at its centroid.
  Eigen::Index f = 0;
  double best = -1.0;
  for (Eigen::Index t = 0; t < m.triangles.rows(); ++t) {
    double x = 0.0;
    for (int k = 0; k < 3; ++k) x += m.vertices(m.triangles(t, k), 0);
    if (x > best) best = x, f = t;
  }
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) c += m.vertices.row(m.triangles(f, k)).transpose() / 3.0;
  SkinConstraint pull{static_cast<int>(f), Eigen::Vector3d::Constant(1.0 / 3.0), c + 0.01 * c.normalized(), 1.0};
  SkinRefiner r(m.vertices, m.triangles, 0.03, 10.0);
  const MatrixX3dR d = r.solve({pull});
  Eigen::Vector3d at = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) at += d.row(m.triangles(f, k)).transpose() / 3.0;
  EXPECT_NEAR(at.x(), 0.01, 0.002) << "the pull is met to within 20 %";
  // The far side (the -X pole, 20 cm away across the ball) hardly moves; a point 3 cm away moves
  // less than where it is pulled, and smoothly (no spike: more than a twentieth).
  for (Eigen::Index v = 0; v < m.vertices.rows(); ++v) {
    const double dist = (m.vertices.row(v).transpose() - c).norm();
    const double move = d.row(v).norm();
    if (dist > 0.15) {
      EXPECT_LT(move, 0.001) << v;
    }
    if (dist > 0.025 && dist < 0.035) {
      EXPECT_LT(move, 0.8 * at.norm()) << v;
      EXPECT_GT(move, 0.05 * at.norm()) << v;
    }
  }
}

TEST(SkinRefinement, BonesEndUnderTheSkinAndMarkersInTheirBand) {
  auto m = ball();
  BoneCloud bones;
  // A bone sample 1 cm outside the +Y pole, with a margin of 4 mm; it sits on body 0 at identity.
  bones.body = {0};
  bones.local = {Eigen::Vector3d(0.0, 0.11, 0.0)};
  bones.margin = {0.004};
  bones.weight = {1.0};
  // A marker 1 cm inside at +Z, one 3 cm outside at -Z, one in the band at +X (5 mm out).
  const std::vector<Eigen::Vector3d> markers = {Eigen::Vector3d(0, 0, 0.09), Eigen::Vector3d(0, 0, -0.13),
                                                Eigen::Vector3d(0.105, 0, 0)};
  SkinRefinementOptions o;
  o.rounds = 10;
  const SkinRefinementResult res = refine_skin(m.vertices, m.triangles, markers, bones, {RigidTransform{}}, o);
  EXPECT_EQ(res.bones_inside_before, 0.0);
  EXPECT_EQ(res.bones_inside_after, 1.0);
  EXPECT_LE(geometry::signed_distance(m.vertices, m.triangles, bones.local[0]), -0.003)
      << "the bone lies its margin under the skin, nearly";
  for (const auto& p : markers) {
    const double s = geometry::signed_distance(m.vertices, m.triangles, p);
    EXPECT_GE(s, o.inside_band - 0.002) << p.transpose();
    EXPECT_LE(s, o.outside_band + 0.002) << p.transpose();
  }
  EXPECT_GT(res.max_displacement, 0.01);
  EXPECT_LT(res.max_displacement, 0.03);
}

// Two balls 3 mm apart, a patch of bone samples 5 mm under the first one's skin that wants 2 cm
// over it:
// pushed out that far, the first ball passes into the second; untangled, the displacement fades
// where it would, and the skin keeps no crossing pair.
TEST(SkinRefinement, FadesTheDisplacementWhereItWouldCrossTheSkin) {
  const test::SimpleMesh two = test::concatenate(ball(), test::icosphere(4, 0.1, Eigen::Vector3d(0.203, 0, 0)));
  BoneCloud bones;
  for (int i = -3; i <= 3; ++i) {
    for (int k = -3; k <= 3; ++k) {
      bones.body.push_back(0);
      bones.local.emplace_back(0.095, 0.004 * i, 0.004 * k);
      bones.margin.push_back(0.02);
      bones.weight.push_back(1.0);
    }
  }
  ASSERT_EQ(geometry::count_self_intersections(two.vertices, two.triangles), 0u);
  SkinRefinementOptions tangled;
  tangled.untangle = false;
  MatrixX3dR a = two.vertices;
  const SkinRefinementResult ra = refine_skin(a, two.triangles, {}, bones, {RigidTransform{}}, tangled);
  EXPECT_GT(geometry::count_self_intersections(a, two.triangles), 0u)
      << "the case: the first ball pushed into the second; max " << ra.max_displacement;
  EXPECT_EQ(ra.intersecting_pairs_made, 0u) << "not looked for";
  MatrixX3dR b = two.vertices;
  const SkinRefinementResult rb = refine_skin(b, two.triangles, {}, bones, {RigidTransform{}}, SkinRefinementOptions{});
  EXPECT_GT(rb.intersecting_pairs_made, 0u);
  EXPECT_EQ(rb.intersecting_pairs_left, 0u);
  EXPECT_GE(rb.untangle_passes, 1);
  EXPECT_EQ(geometry::count_self_intersections(b, two.triangles), 0u);
  // Away from the gap the displacement is the same.
  for (Eigen::Index v = 0; v < b.rows(); ++v) {
    if (two.vertices(v, 0) < 0.0) {
      EXPECT_NEAR((b.row(v) - a.row(v)).norm(), 0.0, 1e-12) << v;
    }
  }
}

}  // namespace
}  // namespace osimskin::fit
