// The sphere kernel against closed-form strings round a great circle: the string lies in the
// plane through both ends and the centre, so it is the planar string round a circle of the
// sphere's radius. Also misses, ends inside, and a quadrant forcing the far side.
#include "osimskin/osim/wrap_sphere.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "osimskin/osim/wrap_test_geometry.hpp"

namespace osimskin::osim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using test_geometry::string_round_circle;

constexpr double kR = 0.03;

// The ends and the string's length in the plane through them and the centre.
double planar_answer(const Vector3d& p1, const Vector3d& p2, bool short_way) {
  const Vector3d e1 = p1.normalized();
  const Vector3d e2 = (p2 - p2.dot(e1) * e1).normalized();
  const Vector2d a(p1.dot(e1), p1.dot(e2)), b(p2.dot(e1), p2.dot(e2));
  const double ccw = string_round_circle(a, b, kR, true), cw = string_round_circle(a, b, kR, false);
  return short_way ? std::min(ccw, cw) : std::max(ccw, cw);
}

TEST(WrapSphere, ALineThroughTheSphereWrapsOverTheGreatCircle) {
  // A segment tilted out of every coordinate plane, cutting the sphere off its centre.
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  const Vector3d p1 = turn * Vector3d(-0.08, 0.01, 0.004), p2 = turn * Vector3d(0.06, 0.012, -0.002);
  const WrapResult r = wrap_sphere(p1, p2, kR, Quadrant{});
  ASSERT_TRUE(r.counts());
  EXPECT_EQ(r.code, WrapCode::wrapped);  // OpenSim's unconstrained sphere never says "mandatory"
  EXPECT_NEAR(r.r1.norm(), kR, 1e-12);
  EXPECT_NEAR(r.r2.norm(), kR, 1e-12);
  EXPECT_NEAR((p1 - r.r1).dot(r.r1), 0.0, 1e-12);  // tangent
  EXPECT_NEAR((p2 - r.r2).dot(r.r2), 0.0, 1e-12);
  EXPECT_NEAR((r.r1 - p1).norm() + r.length + (p2 - r.r2).norm(), planar_answer(p1, p2, true), 1e-12);
  // The drawn arc stays on the sphere and ends at the tangent points.
  EXPECT_LT((arc_point(r.arc, 1.0) - r.r2).norm(), 1e-12);
  for (double t : {0.25, 0.5, 0.75}) EXPECT_NEAR(arc_point(r.arc, t).norm(), kR, 1e-12);
}

TEST(WrapSphere, ALineThatMissesOrStopsShortOrEndsInsideDoesNotWrap) {
  EXPECT_EQ(wrap_sphere(Vector3d(-0.1, 0.05, 0), Vector3d(0.1, 0.05, 0), kR, Quadrant{}).code, WrapCode::no_wrap);
  EXPECT_EQ(wrap_sphere(Vector3d(-0.1, 0.01, 0), Vector3d(-0.05, 0.01, 0), kR, Quadrant{}).code, WrapCode::no_wrap);
  EXPECT_EQ(wrap_sphere(Vector3d(-0.1, 0.01, 0), Vector3d(0.0, 0.01, 0), kR, Quadrant{}).code, WrapCode::inside_radius);
}

TEST(WrapSphere, AQuadrantTakesTheStringRoundItsSide) {
  // Above the centre the short way is over +y; quadrant -y turns the tangent points to -y, and
  // the string goes under the sphere: the planar string the long way round.
  const Vector3d p1(-0.1, 0.01, 0), p2(0.1, 0.01, 0);
  const WrapResult r = wrap_sphere(p1, p2, kR, Quadrant{1, -1});
  ASSERT_TRUE(r.counts());
  EXPECT_LT(r.r1.y(), 0.0);
  EXPECT_LT(r.r2.y(), 0.0);
  EXPECT_NEAR((r.r1 - p1).norm() + r.length + (p2 - r.r2).norm(), planar_answer(p1, p2, false), 1e-12);
  // Constrained to +y, the short way stands.
  const WrapResult up = wrap_sphere(p1, p2, kR, Quadrant{1, 1});
  ASSERT_TRUE(up.counts());
  EXPECT_NEAR((up.r1 - p1).norm() + up.length + (p2 - up.r2).norm(), planar_answer(p1, p2, true), 1e-12);
}

}  // namespace
}  // namespace osimskin::osim
