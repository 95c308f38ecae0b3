// Quality metrics: volumes, the inside test, cross-sections, self-intersections, sole height.
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/deform/body_regions.hpp"
#include "osimskin/deform/bone_transforms.hpp"
#include "osimskin/deform/linear_blend_skinning.hpp"
#include "osimskin/deform/quality.hpp"
#include "support/synthetic_body.hpp"

namespace osimskin::deform {
namespace {

constexpr double kPi = std::numbers::pi;

MatrixX3iR flipped(const MatrixX3iR& t) {
  MatrixX3iR f = t;
  f.col(1) = t.col(2);
  f.col(2) = t.col(1);
  return f;
}

MatrixX3dR moved(const MatrixX3dR& v, const RigidTransform& x) {
  MatrixX3dR out(v.rows(), 3);
  for (Eigen::Index i = 0; i < v.rows(); ++i) out.row(i) = x.apply(v.row(i).transpose()).transpose();
  return out;
}

RigidTransform some_motion() {
  RigidTransform x;
  x.rotation = axis_angle_rotation(Eigen::Vector3d(1, 1, 0).normalized(), 0.7);
  x.translation = {3, -2, 1};
  return x;
}

// A polygon of n vertices on a circle of radius r.
double polygon_circle_area(int n, double r) { return 0.5 * n * r * r * std::sin(2.0 * kPi / n); }

TEST(QualityVolume, UnitCubeAndSphere) {
  const test::SimpleMesh cube = test::box_mesh({0.3, -0.2, 5.0}, {0.5, 0.5, 0.5});
  EXPECT_NEAR(geometry::signed_volume(cube.vertices, cube.triangles), 1.0, 1e-12);
  EXPECT_NEAR(geometry::signed_volume(cube.vertices, flipped(cube.triangles)), -1.0, 1e-12);
  EXPECT_NEAR(geometry::signed_volume(moved(cube.vertices, some_motion()), cube.triangles), 1.0, 1e-12);
  const test::SimpleMesh box = test::box_mesh({0, 0, 0}, {1.0, 0.5, 0.25});
  EXPECT_NEAR(geometry::signed_volume(box.vertices, box.triangles), 1.0, 1e-12);

  const double sphere = 4.0 / 3.0 * kPi;
  const test::SimpleMesh s4 = test::icosphere(4), s5 = test::icosphere(5);
  const double v4 = geometry::signed_volume(s4.vertices, s4.triangles),
               v5 = geometry::signed_volume(s5.vertices, s5.triangles);
  EXPECT_LT(v4, v5);  // inscribed polyhedra, converging from below
  EXPECT_LT(v5, sphere);
  EXPECT_NEAR(v5 / sphere, 1.0, 2e-3);
}

TEST(QualityVolume, RegionVolumes) {
  // Two closed boxes as two regions: each region's volume is its box's, whatever the reference.
  const test::SimpleMesh two =
      test::concatenate(test::box_mesh({0, 0, 0}, {0.5, 0.5, 0.5}), test::box_mesh({2, 0, 0}, {1.0, 0.5, 0.5}));
  std::vector<int> labels(24, 0);
  for (int f = 12; f < 24; ++f) labels[static_cast<std::size_t>(f)] = 1;
  std::vector<double> v = geometry::region_volumes(two.vertices, two.triangles, labels, 3);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_NEAR(v[0], 1.0, 1e-12);
  EXPECT_NEAR(v[1], 2.0, 1e-12);
  EXPECT_EQ(v[2], 0.0);

  // A tube's regions by dominant body: open surfaces, invariant under rigid motion.
  const fit::FittedBody tube = test::tube_chain({});
  const std::vector<int> dominant = triangle_dominant_body(tube);
  EXPECT_EQ(dominant.front(), 1);
  EXPECT_EQ(dominant[static_cast<std::size_t>(2 * 32 * 31)], 2) << "a triangle of the second segment's far half";
  const std::vector<double> rest = geometry::region_volumes(tube.rest_vertices, tube.triangles, dominant, 3);
  const std::vector<double> carried =
      geometry::region_volumes(moved(tube.rest_vertices, some_motion()), tube.triangles, dominant, 3);
  EXPECT_EQ(rest[0], 0.0);
  EXPECT_GT(rest[1], 0.0);
  for (int r = 1; r < 3; ++r)
    EXPECT_NEAR(carried[static_cast<std::size_t>(r)], rest[static_cast<std::size_t>(r)], 1e-12);
  EXPECT_THROW(geometry::region_volumes(tube.rest_vertices, tube.triangles, std::vector<int>(3, 0), 3),
               std::invalid_argument);
}

TEST(QualityInside, CubeIncludingDegenerateRays) {
  const test::SimpleMesh cube = test::box_mesh({0, 0, 0}, {0.5, 0.5, 0.5});
  geometry::InsideMeshTester t(cube.vertices, cube.triangles);
  // Rays through the faces' diagonals, through the grid's cell borders and through vertices of the
  // projection (the cube's edges run along every axis).
  EXPECT_TRUE(t.inside({0, 0, 0}));
  EXPECT_TRUE(t.inside({0.1, 0.1, 0.1}));
  EXPECT_TRUE(t.inside({-0.2, 0.2, -0.2}));
  EXPECT_TRUE(t.inside({0.49, -0.49, 0.49}));
  EXPECT_FALSE(t.inside({0.6, 0.1, 0.1}));
  EXPECT_FALSE(t.inside({0.1, 0.6, 0.1}));
  EXPECT_FALSE(t.inside({0.1, 0.1, -0.6}));
  EXPECT_FALSE(t.inside({0.7, 0.7, 0.7}));
  EXPECT_FALSE(t.inside({5, 5, 5}));
  EXPECT_EQ(t.winding_number({0, 0, 0}), 1);
  geometry::InsideMeshTester inverted(cube.vertices, flipped(cube.triangles));
  EXPECT_EQ(inverted.winding_number({0, 0, 0}), -1);
  EXPECT_TRUE(inverted.inside({0.2, 0.2, 0.2}));

  // Random points, and points on a lattice that lines up with the cube's vertices and diagonals.
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MatrixX3dR points(20000, 3);
  for (Eigen::Index i = 0; i < 10000; ++i) points.row(i) << u(rng), u(rng), u(rng);
  for (Eigen::Index i = 10000; i < 20000; ++i) {
    const Eigen::Index k = i - 10000;
    points.row(i) << -0.9 + 0.1 * static_cast<double>(k % 19), -0.9 + 0.1 * static_cast<double>((k / 19) % 19),
        -0.875 + 0.25 * static_cast<double>((k / 361) % 8);
  }
  std::vector<std::uint8_t> in(static_cast<std::size_t>(points.rows()));
  const std::size_t count = t.classify(points, in);
  std::size_t expected = 0, wrong = 0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const double m = points.row(i).cwiseAbs().maxCoeff();
    if (std::abs(m - 0.5) < 1e-9) continue;  // on the surface: either answer
    const bool truth = m < 0.5;
    expected += truth ? 1 : 0;
    if (truth != static_cast<bool>(in[static_cast<std::size_t>(i)])) ++wrong;
  }
  EXPECT_EQ(wrong, 0u);
  EXPECT_GT(expected, 1000u);
  EXPECT_GE(count, expected);
  EXPECT_EQ(t.count_inside(points), count);
}

TEST(QualityInside, SphereAndTubeAxis) {
  const test::SimpleMesh s = test::icosphere(3, 1.0);
  geometry::InsideMeshTester t(s.vertices, s.triangles);
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> r(0.0, 2.0);
  int wrong = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const double radius = r(rng);
    if (radius > 0.98 && radius < 1.0) continue;  // between the polyhedron and the sphere
    if (t.inside(radius * dir) != (radius < 1.0)) ++wrong;
  }
  EXPECT_EQ(wrong, 0);

  // A tube whose axis points project exactly onto ring vertices (the ray runs along y or z).
  const fit::FittedBody tube = test::tube_chain({});
  geometry::InsideMeshTester tt(tube.rest_vertices, tube.triangles);
  EXPECT_NE(tt.ray_axis(), 0);
  for (int i = 1; i < 32; ++i) {
    const double x = 0.6 * i / 32.0;
    EXPECT_TRUE(tt.inside({x, 0.0, 0.0})) << x;
    EXPECT_TRUE(tt.inside({x, 0.049, 0.0})) << x;
    EXPECT_FALSE(tt.inside({x, 0.051, 0.0})) << x;
    EXPECT_FALSE(tt.inside({x, 0.0, -0.2})) << x;
  }
  EXPECT_FALSE(tt.inside({-0.01, 0, 0}));
  EXPECT_FALSE(tt.inside({0.61, 0, 0}));
}

TEST(QualityCrossSection, CylinderSlices) {
  test::TubeChainSpec spec;
  spec.ring_vertices = 40;
  const fit::FittedBody tube = test::tube_chain(spec);
  const geometry::CrossSection c =
      geometry::limb_cross_section(tube.rest_vertices, tube.triangles, {0.17, 0, 0}, Eigen::Vector3d::UnitX());
  EXPECT_EQ(c.loop_count, 1);
  EXPECT_TRUE(c.encloses_axis);
  EXPECT_NEAR(c.area, polygon_circle_area(40, 0.05), 1e-12);
  EXPECT_LT((c.centroid - Eigen::Vector3d(0.17, 0, 0)).norm(), 1e-12);
  // Through a ring of vertices exactly (vertices on the plane).
  const geometry::CrossSection on_ring =
      geometry::limb_cross_section(tube.rest_vertices, tube.triangles, {0.3, 0, 0}, Eigen::Vector3d::UnitX());
  EXPECT_NEAR(on_ring.area, polygon_circle_area(40, 0.05), 1e-12);
  // Beyond the tube.
  EXPECT_EQ(geometry::limb_cross_section(tube.rest_vertices, tube.triangles, {0.7, 0, 0}, Eigen::Vector3d::UnitX())
                .loop_count,
            0);
  const auto loops =
      geometry::plane_section_loops(tube.rest_vertices, tube.triangles, {0.3, 0, 0}, Eigen::Vector3d::UnitY());
  ASSERT_EQ(loops.size(), 1u);
  EXPECT_NEAR(geometry::polygon_area(loops[0], Eigen::Vector3d::UnitY()), 0.6 * 0.1, 1e-9)
      << "lengthwise: length x diameter";

  // Two parallel limbs in one plane: the loop around the axis point is chosen.
  test::SimpleMesh a{tube.rest_vertices, tube.triangles};
  test::TubeChainSpec fat = spec;
  fat.radius = 0.08;
  const fit::FittedBody other = test::tube_chain(fat);
  test::SimpleMesh b{other.rest_vertices, other.triangles};
  b.vertices.col(1).array() += 0.3;
  const test::SimpleMesh both = test::concatenate(a, b);
  const geometry::CrossSection first =
      geometry::limb_cross_section(both.vertices, both.triangles, {0.2, 0, 0}, Eigen::Vector3d::UnitX());
  const geometry::CrossSection second =
      geometry::limb_cross_section(both.vertices, both.triangles, {0.2, 0.3, 0}, Eigen::Vector3d::UnitX());
  EXPECT_EQ(first.loop_count, 2);
  EXPECT_NEAR(first.area, polygon_circle_area(40, 0.05), 1e-12);
  EXPECT_NEAR(second.area, polygon_circle_area(40, 0.08), 1e-12);
  // Off every limb: the nearest loop.
  const geometry::CrossSection near =
      geometry::limb_cross_section(both.vertices, both.triangles, {0.2, 0.2, 0}, Eigen::Vector3d::UnitX());
  EXPECT_FALSE(near.encloses_axis);
  EXPECT_NEAR(near.area, polygon_circle_area(40, 0.08), 1e-12);
}

TEST(QualityCrossSection, FindsTheCollapseAtATwistedJoint) {
  test::TubeChainSpec spec;
  spec.ring_vertices = 40;
  const fit::FittedBody tube = test::tube_chain(spec);
  std::vector<RigidTransform> bones(3);
  const std::vector<Eigen::Matrix3d> joints{Eigen::Matrix3d::Identity(),
                                            axis_angle_rotation(Eigen::Vector3d::UnitX(), kPi * 0.9)};
  const std::vector<RigidTransform> x = test::tube_chain_ground_transforms(spec, joints);
  bone_transforms(x, inverse_bind(tube.bind), bones);
  MatrixX3dR lbs(tube.rest_vertices.rows(), 3);
  linear_blend_skinning(tube, bones, lbs);
  const std::vector<Eigen::Vector3d> centres = test::tube_chain_joint_centres(spec, x);  // a twist moves no centre
  ASSERT_EQ(centres.size(), 3u);
  EXPECT_LT((centres[1] - Eigen::Vector3d(0.3, 0, 0)).norm(), 1e-15);
  EXPECT_LT((centres[2] - Eigen::Vector3d(0.6, 0, 0)).norm(), 1e-15);
  const double rest_area = polygon_circle_area(40, 0.05);
  const geometry::CrossSection at_rest =
      geometry::min_cross_section(tube.rest_vertices, tube.triangles, {0.3, 0, 0}, {1, 0, 0}, 0.1, 21);
  EXPECT_NEAR(at_rest.area, rest_area, 1e-12);
  const geometry::CrossSection twisted =
      geometry::min_cross_section(lbs, tube.triangles, {0.3, 0, 0}, {2, 0, 0}, 0.1, 21);
  EXPECT_LT(twisted.area, 0.05 * rest_area);
  EXPECT_NEAR(twisted.offset, 0.0, 0.011);
  const geometry::CandyWrapper same = geometry::candy_wrapper(tube.rest_vertices, tube.rest_vertices, tube.triangles,
                                                              {0, 0, 0}, {0.6, 0, 0}, {0, 0, 0}, {0.6, 0, 0}, 11);
  EXPECT_NEAR(same.min_ratio, 1.0, 1e-12);
  EXPECT_THROW(geometry::min_cross_section(lbs, tube.triangles, {0.3, 0, 0}, {0, 0, 0}, 0.1, 3), std::invalid_argument);
}

TEST(QualitySelfIntersection, TriangleTriangleCases) {
  using V = Eigen::Vector3d;
  // Crossing.
  EXPECT_TRUE(
      geometry::triangles_intersect(V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(0.2, 0.2, -1), V(0.2, 0.2, 1), V(1, 1, 0.5)));
  // Parallel planes apart.
  EXPECT_FALSE(
      geometry::triangles_intersect(V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(0, 0, 0.1), V(1, 0, 0.1), V(0, 1, 0.1)));
  // The second's plane cuts the first's, but the segments miss each other.
  EXPECT_FALSE(geometry::triangles_intersect(V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(2, 2, -1), V(2, 2, 1), V(3, 3, 0)));
  // A corner touching the other's interior.
  EXPECT_TRUE(geometry::triangles_intersect(V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(0.25, 0.25, 0), V(0.25, 0.25, 1),
                                            V(1, 1, 1)));
  // Coplanar: overlapping, nested, disjoint.
  EXPECT_TRUE(geometry::triangles_intersect(V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(0.5, 0.5, 0), V(-0.5, 0.5, 0),
                                            V(0.5, -0.5, 0)));
  EXPECT_TRUE(geometry::triangles_intersect(V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(0.1, 0.1, 0), V(0.2, 0.1, 0),
                                            V(0.1, 0.2, 0)));
  EXPECT_FALSE(geometry::triangles_intersect(V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(1, 1, 0), V(2, 1, 0), V(1, 2, 0)));
}

TEST(QualitySelfIntersection, ClosedMeshesAndInterpenetratingBoxes) {
  const test::SimpleMesh sphere = test::icosphere(3);
  EXPECT_EQ(geometry::count_self_intersections(sphere.vertices, sphere.triangles), 0u);
  const fit::FittedBody tube = test::tube_chain({});
  EXPECT_EQ(geometry::count_self_intersections(tube.rest_vertices, tube.triangles), 0u);

  const test::SimpleMesh apart =
      test::concatenate(test::box_mesh({0, 0, 0}, {0.5, 0.5, 0.5}), test::box_mesh({2, 0, 0}, {0.5, 0.5, 0.5}));
  EXPECT_EQ(geometry::count_self_intersections(apart.vertices, apart.triangles), 0u);

  const test::SimpleMesh crossing =
      test::concatenate(test::box_mesh({0, 0, 0}, {0.5, 0.5, 0.5}), test::box_mesh({0.6, 0.3, 0.2}, {0.5, 0.5, 0.5}));
  std::vector<std::pair<int, int>> pairs;
  const std::size_t n = geometry::count_self_intersections(crossing.vertices, crossing.triangles, &pairs);
  EXPECT_GT(n, 0u);
  EXPECT_EQ(pairs.size(), n);
  for (const auto& [f, g] : pairs) {
    EXPECT_LT(f, 12) << "every intersecting pair has one triangle of each box";
    EXPECT_GE(g, 12);
  }
  // Face to face contact counts as touching.
  const test::SimpleMesh touching =
      test::concatenate(test::box_mesh({0, 0, 0}, {0.5, 0.5, 0.5}), test::box_mesh({1, 0, 0}, {0.5, 0.5, 0.5}));
  EXPECT_GT(geometry::count_self_intersections(touching.vertices, touching.triangles), 0u);
}

TEST(QualitySelfIntersection, LbsFoldsASharplyBentTube) {
  test::TubeChainSpec spec;
  const fit::FittedBody tube = test::tube_chain(spec);
  std::vector<RigidTransform> bones(3);
  const std::vector<Eigen::Matrix3d> joints{Eigen::Matrix3d::Identity(),
                                            axis_angle_rotation(Eigen::Vector3d::UnitZ(), kPi * 160.0 / 180.0)};
  bone_transforms(test::tube_chain_ground_transforms(spec, joints), inverse_bind(tube.bind), bones);
  MatrixX3dR lbs(tube.rest_vertices.rows(), 3);
  linear_blend_skinning(tube, bones, lbs);
  EXPECT_GT(geometry::count_self_intersections(lbs, tube.triangles), 0u);
}

// The hierarchy built once and refitted, and queried for some triangles only (what the contact
// step does between its passes), finds what a fresh count finds.
TEST(QualitySelfIntersection, RefitAndPartialQueriesGiveTheFullCount) {
  // Two spheres, the second moved into the first step by step; the tree is built once, apart.
  const test::SimpleMesh apart_spheres =
      test::concatenate(test::icosphere(3, 0.1), test::icosphere(3, 0.1, {0.3, 0, 0}));
  test::SimpleMesh both = apart_spheres;
  const auto half = static_cast<int>(both.triangles.rows() / 2);
  const Eigen::Index second_start = both.vertices.rows() / 2;
  geometry::SelfIntersectionTree tree;
  tree.build(both.vertices, both.triangles);
  std::vector<std::pair<int, int>> full, refitted, partial;
  std::vector<int> second(static_cast<std::size_t>(half));
  for (int i = 0; i < half; ++i) second[static_cast<std::size_t>(i)] = half + i;
  for (double x : {0.25, 0.19, 0.15, 0.1}) {
    for (Eigen::Index v = second_start; v < both.vertices.rows(); ++v)
      both.vertices(v, 0) = apart_spheres.vertices(v, 0) + x - 0.3;
    const std::size_t n = geometry::count_self_intersections(both.vertices, both.triangles, &full);
    tree.refit(both.vertices);
    EXPECT_EQ(tree.all_pairs(both.vertices, &refitted), n) << x;
    EXPECT_EQ(refitted, full) << x;
    // Only the second sphere moved: the pairs with one of its triangles are all of them.
    EXPECT_EQ(tree.pairs_with(both.vertices, second, partial), n) << x;
    EXPECT_EQ(partial, full) << x;
    if (x < 0.2) {
      EXPECT_GT(n, 0u) << x;
    } else {
      EXPECT_EQ(n, 0u) << x;
    }
  }
  // Groups: pairs within one group are not tested.
  std::vector<int> one_group(both.triangles.rows(), 7);
  EXPECT_EQ(tree.all_pairs(both.vertices, &refitted, one_group), 0u);
  std::vector<int> apart(both.triangles.rows(), -1);
  EXPECT_GT(tree.all_pairs(both.vertices, &refitted, apart), 0u);
  EXPECT_THROW(tree.all_pairs(both.vertices, &refitted, std::vector<int>(3, 0)), std::invalid_argument);
  // Mixed groups (whole node pairs within one group are skipped) and a scattered query (the nodes
  // above its triangles walked): the full count's pairs, less those within a group, and for the
  // query those with one of its triangles.
  const std::size_t n = geometry::count_self_intersections(both.vertices, both.triangles, &full);
  ASSERT_GT(n, 0u);
  // (by the side of y = 0, across both spheres, every fourth triangle in none)
  std::vector<int> groups(both.triangles.rows(), -1);
  for (int f = 0; f < 2 * half; ++f) {
    const double y = both.vertices(both.triangles(f, 0), 1) + both.vertices(both.triangles(f, 1), 1) +
                     both.vertices(both.triangles(f, 2), 1);
    groups[static_cast<std::size_t>(f)] = f % 4 == 0 ? -1 : (y > 0.0 ? 1 : 2);
  }
  std::vector<int> scattered;
  for (int f = 0; f < 2 * half; f += 7) scattered.push_back(f);
  std::vector<char> queried(both.triangles.rows(), 0);
  for (int f : scattered) queried[static_cast<std::size_t>(f)] = 1;
  std::vector<std::pair<int, int>> expected_all, expected_query;
  for (const auto& [f, g] : full) {
    const int gf = groups[static_cast<std::size_t>(f)];
    if (gf >= 0 && gf == groups[static_cast<std::size_t>(g)]) continue;
    expected_all.emplace_back(f, g);
    if (queried[static_cast<std::size_t>(f)] || queried[static_cast<std::size_t>(g)]) expected_query.emplace_back(f, g);
  }
  ASSERT_LT(expected_all.size(), full.size());
  ASSERT_GT(expected_query.size(), 0u);
  tree.all_pairs(both.vertices, &refitted, groups);
  EXPECT_EQ(refitted, expected_all);
  tree.pairs_with(both.vertices, scattered, partial, groups);
  EXPECT_EQ(partial, expected_query);
}

TEST(QualitySoleHeight, MeasuresVerticalSoleOffsets) {
  test::TubeChainSpec spec;
  spec.body_names = {"ground", "tibia_r", "calcn_r"};
  const fit::FittedBody body = test::tube_chain(spec);
  const SoleReference ref = sole_reference(body, 0.002);
  ASSERT_FALSE(ref.foot_vertices.empty());
  for (int v : ref.foot_vertices) EXPECT_GT(body.rest_vertices(v, 0), 0.3 - 0.05);
  ASSERT_FALSE(ref.sole_vertices.empty());
  for (int v : ref.sole_vertices) EXPECT_LT(body.rest_vertices(v, 1), -0.05 + 0.002 + 1e-12);

  MatrixX3dR method = body.rest_vertices;
  for (int v : ref.foot_vertices) method(v, 1) -= 0.01;
  const SoleHeightError e = sole_height_error(ref, method, body.rest_vertices);
  EXPECT_NEAR(e.lowest_difference, -0.01, 1e-12);
  EXPECT_NEAR(e.mean_difference, -0.01, 1e-12);
  EXPECT_NEAR(e.max_abs_difference, 0.01, 1e-12);
  const SoleHeightError none = sole_height_error(ref, body.rest_vertices, body.rest_vertices);
  EXPECT_EQ(none.max_abs_difference, 0.0);

  test::TubeChainSpec plain;
  EXPECT_THROW(sole_reference(test::tube_chain(plain)), std::invalid_argument);
}

}  // namespace
}  // namespace osimskin::deform
