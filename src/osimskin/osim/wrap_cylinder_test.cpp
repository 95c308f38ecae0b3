// The cylinder kernel against closed-form strings round a circle: lines across the cylinder in
// a plane normal to its axis (where OpenSim's tangent points are exact), lines that miss, ends
// inside, tangent points beyond the cylinder's ends, a quadrant forcing the far side, and
// oblique lines, whose exact answer is the string on the cylinder unrolled.
#include "osimskin/osim/wrap_cylinder.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "osimskin/osim/wrap_test_geometry.hpp"

namespace osimskin::osim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using test_geometry::string_round_circle;

constexpr double kR = 0.04;  // m
constexpr double kL = 0.2;   // m
const Quadrant kAll{};

TEST(WrapCylinder, ALineAcrossTheCylinderWrapsTheShortWayWithExactTangentPoints) {
  const Vector3d p1(-0.1, -0.01, 0.02), p2(0.12, -0.015, 0.02);
  for (bool single : {true, false}) {
    const WrapResult r = wrap_cylinder(p1, p2, kR, kL, kAll, single);
    ASSERT_TRUE(r.counts());
    EXPECT_EQ(r.code, WrapCode::mandatory);
    // Below the axis, so round the -y side: clockwise from p2 to p1 is counter-clockwise from p1.
    const double expected = string_round_circle(p1.head<2>(), p2.head<2>(), kR, true);
    const double ours = (r.r1 - p1).norm() + r.length + (p2 - r.r2).norm();
    EXPECT_NEAR(ours, expected, 1e-12) << "single wrap " << single;
    // Tangent: on the surface, and the line to each end meets the radius at a right angle.
    EXPECT_NEAR(r.r1.head<2>().norm(), kR, 1e-12);
    EXPECT_NEAR(r.r2.head<2>().norm(), kR, 1e-12);
    EXPECT_NEAR((p1 - r.r1).head<2>().dot(r.r1.head<2>()), 0.0, 1e-12);
    EXPECT_NEAR((p2 - r.r2).head<2>().dot(r.r2.head<2>()), 0.0, 1e-12);
    EXPECT_LT(r.r1.y(), 0.0);
    EXPECT_LT(r.r2.y(), 0.0);
  }
}

TEST(WrapCylinder, TheArcRunsOnTheSurfaceFromOneTangentPointToTheOther) {
  const Vector3d p1(-0.1, 0.02, -0.03), p2(0.09, 0.01, 0.05);
  const WrapResult r = wrap_cylinder(p1, p2, kR, kL, kAll, false);
  ASSERT_TRUE(r.counts());
  EXPECT_LT((arc_point(r.arc, 0.0) - r.r1).norm(), 1e-12);
  EXPECT_LT((arc_point(r.arc, 1.0) - r.r2).norm(), 1e-9);
  const int pieces = arc_draw_segments(r.arc);
  EXPECT_GE(pieces, 2);
  double drawn = 0.0;
  for (int k = 1; k <= pieces; ++k) {
    const Vector3d a = arc_point(r.arc, (k - 1.0) / pieces), b = arc_point(r.arc, static_cast<double>(k) / pieces);
    EXPECT_NEAR(b.head<2>().norm(), kR, 1e-12);
    drawn += (b - a).norm();
  }
  // Chords of 5 degrees are within 0.04% of the helix they draw.
  EXPECT_NEAR(drawn, r.length, 4e-4 * r.length);
  EXPECT_LE(drawn, r.length);
}

TEST(WrapCylinder, AnObliqueLineWrapsAlongTheUnrolledStraightLine) {
  // Unrolled, the string is straight: its length is the hypotenuse of the planar length and the
  // axial rise. OpenSim slides the tangent points only with several wraps on the path (to 0.1
  // degree of tangency); with one, its plane construction is exact in the plane only.
  const Vector3d p1(-0.1, -0.01, -0.04), p2(0.12, -0.015, 0.05);
  const double planar = string_round_circle(p1.head<2>(), p2.head<2>(), kR, true);
  const double exact = std::hypot(planar, p2.z() - p1.z());
  for (bool single : {true, false}) {
    const WrapResult r = wrap_cylinder(p1, p2, kR, kL, kAll, single);
    ASSERT_TRUE(r.counts());
    const double ours = (r.r1 - p1).norm() + r.length + (p2 - r.r2).norm();
    EXPECT_GE(ours, exact - 1e-12) << "single wrap " << single;  // nothing beats the geodesic
    EXPECT_NEAR(ours, exact, single ? 2e-6 : 2e-7) << "single wrap " << single;
  }
}

TEST(WrapCylinder, ALineThatMissesOrEndsInsideDoesNotWrap) {
  EXPECT_EQ(wrap_cylinder(Vector3d(-0.1, -0.05, 0), Vector3d(0.1, -0.05, 0), kR, kL, kAll, true).code,
            WrapCode::no_wrap);
  EXPECT_EQ(wrap_cylinder(Vector3d(-0.1, 0.01, 0), Vector3d(0.01, 0.0, 0), kR, kL, kAll, true).code,
            WrapCode::inside_radius);
  // The segment stops short of the cylinder.
  EXPECT_EQ(wrap_cylinder(Vector3d(-0.3, -0.01, 0), Vector3d(-0.1, -0.01, 0), kR, kL, kAll, true).code,
            WrapCode::no_wrap);
  // It passes beyond the cylinder's end (z > L/2).
  EXPECT_EQ(wrap_cylinder(Vector3d(-0.1, -0.01, 0.15), Vector3d(0.1, -0.01, 0.15), kR, kL, kAll, true).code,
            WrapCode::no_wrap);
}

TEST(WrapCylinder, AQuadrantSendsTheStringRoundItsOwnSide) {
  // Above the axis the short way is over +y; quadrant -y allows only the -y side: the long way.
  const Vector3d p1(-0.1, 0.01, 0), p2(0.1, 0.01, 0);
  const WrapResult free = wrap_cylinder(p1, p2, kR, kL, kAll, true);
  ASSERT_TRUE(free.counts());
  EXPECT_GT(free.r1.y(), 0.0);
  EXPECT_NEAR((free.r1 - p1).norm() + free.length + (p2 - free.r2).norm(),
              string_round_circle(p1.head<2>(), p2.head<2>(), kR, false), 1e-12);
  const WrapResult below = wrap_cylinder(p1, p2, kR, kL, Quadrant{1, -1}, true);
  ASSERT_TRUE(below.counts());
  EXPECT_LT(below.r1.y(), 0.0);
  EXPECT_LT(below.r2.y(), 0.0);
  EXPECT_NEAR((below.r1 - p1).norm() + below.length + (p2 - below.r2).norm(),
              string_round_circle(p1.head<2>(), p2.head<2>(), kR, true), 1e-12);
  // With quadrant +y the short way stands.
  const WrapResult above = wrap_cylinder(p1, p2, kR, kL, Quadrant{1, 1}, true);
  ASSERT_TRUE(above.counts());
  EXPECT_NEAR(above.length, free.length, 1e-12);
  // Both ends on the active side and no crossing: no wrap, as in OpenSim.
  EXPECT_EQ(wrap_cylinder(Vector3d(-0.1, -0.05, 0), Vector3d(0.1, -0.05, 0), kR, kL, Quadrant{1, -1}, true).code,
            WrapCode::no_wrap);
}

TEST(WrapCylinder, QuadrantNamesReadAsOpenSimReadsThem) {
  EXPECT_EQ(parse_quadrant("-y")->axis, 1);
  EXPECT_EQ(parse_quadrant("-y")->sign, -1);
  EXPECT_EQ(parse_quadrant("+Z")->axis, 2);
  EXPECT_EQ(parse_quadrant("x")->sign, 1);
  EXPECT_EQ(parse_quadrant(" all ")->sign, 0);
  EXPECT_EQ(parse_quadrant("Unassigned")->sign, 0);
  EXPECT_FALSE(parse_quadrant("north").has_value());
  EXPECT_FALSE(parse_quadrant("-w").has_value());
}

}  // namespace
}  // namespace osimskin::osim
