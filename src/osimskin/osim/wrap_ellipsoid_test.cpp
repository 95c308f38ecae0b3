// The ellipsoid kernel against answers computed here: a line in a principal plane (the string
// lies in that plane: exact tangent points of the ellipse, arc length by Simpson's rule), a
// round ellipsoid (the great circle, drawn as OpenSim's fan of 1 mm chords), the three methods,
// misses and ends inside.
#include "osimskin/osim/wrap_ellipsoid.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "osimskin/osim/wrap_sphere.hpp"

namespace osimskin::osim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kA = 0.05, kB = 0.03, kC = 0.04;  // m
const Vector3d kRadii(kA, kB, kC);

// The parameter t of the ellipse (a cos t, b sin t) where the line from p touches it, on the
// lower (y < 0) side: b px cos t + a py sin t = a b.
double lower_tangent(const Vector2d& p) {
  const double r = std::hypot(kB * p.x(), kA * p.y()), phi = std::atan2(kA * p.y(), kB * p.x());
  const double t1 = phi + std::acos(kA * kB / r), t2 = phi - std::acos(kA * kB / r);
  return std::sin(t1) < std::sin(t2) ? std::remainder(t1, 2 * std::numbers::pi)
                                     : std::remainder(t2, 2 * std::numbers::pi);
}

Vector2d ellipse(double t) { return {kA * std::cos(t), kB * std::sin(t)}; }

double ellipse_arc(double t0, double t1) {
  const int n = 20000;  // Simpson, even
  const auto speed = [](double t) { return std::hypot(kA * std::sin(t), kB * std::cos(t)); };
  const double h = (t1 - t0) / n;
  double sum = speed(t0) + speed(t1);
  for (int i = 1; i < n; ++i) sum += speed(t0 + i * h) * (i % 2 ? 4.0 : 2.0);
  return sum * h / 3.0;
}

TEST(WrapEllipsoid, ALineInAPrincipalPlaneWrapsOverTheEllipseWithExactTangentPoints) {
  const Vector3d p1(-0.1, -0.01, 0.0), p2(0.12, -0.015, 0.0);
  const double t1 = lower_tangent(p1.head<2>()), t2 = lower_tangent(p2.head<2>());
  const Vector2d e1 = ellipse(t1), e2 = ellipse(t2);
  const double exact_arc = ellipse_arc(t1, t2);
  for (WrapMethod method : {WrapMethod::hybrid, WrapMethod::midpoint, WrapMethod::axial}) {
    const WrapResult r = wrap_ellipsoid(p1, p2, kRadii, Quadrant{}, method);
    ASSERT_TRUE(r.counts());
    EXPECT_EQ(r.code, WrapCode::mandatory);
    // OpenSim stops its tangent-point solve at a squared residual of 1e-8 in units scaled by
    // 3 / (a + b + c): each residual under 1e-4, a few micrometres here.
    EXPECT_LT((r.r1.head<2>() - e1).norm(), 5e-6);
    EXPECT_LT((r.r2.head<2>() - e2).norm(), 5e-6);
    EXPECT_NEAR(r.r1.z(), 0.0, 1e-12);
    // OpenSim's surface length is a polyline of ~1 mm chords inscribed in the arc: at most the
    // arc, and short of it by at most the chords' sagitta sum, n s^3 / (24 rho^2) with the
    // ellipse's smallest radius of curvature rho = b^2 / a: under 2e-5 m here (and 1e-6 m for
    // the tangent points' few micrometres).
    EXPECT_LE(r.length, exact_arc + 1e-6);
    EXPECT_GE(r.length, exact_arc - 2e-5);
    // The drawn fan runs on the ellipse from r1 to r2.
    EXPECT_LT((arc_point(r.arc, 0.0) - r.r1).norm(), 5e-6);
    EXPECT_LT((arc_point(r.arc, 1.0) - r.r2).norm(), 5e-6);
    for (double t : {0.3, 0.6}) EXPECT_NEAR(arc_point(r.arc, t).cwiseQuotient(kRadii).norm(), 1.0, 1e-12);
  }
}

TEST(WrapEllipsoid, ARoundEllipsoidGivesTheSpheresGreatCircleInOneMillimetreChords) {
  const double radius = 0.03;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Vector3d p1 = turn * Vector3d(-0.08, 0.01, 0.004), p2 = turn * Vector3d(0.06, 0.012, -0.002);
  const WrapResult sphere = wrap_sphere(p1, p2, radius, Quadrant{});
  const WrapResult round = wrap_ellipsoid(p1, p2, Vector3d::Constant(radius), Quadrant{}, WrapMethod::hybrid);
  ASSERT_TRUE(sphere.counts());
  ASSERT_TRUE(round.counts());
  EXPECT_LT((round.r1 - sphere.r1).norm(), 5e-6);  // the tangent-point solve's tolerance, as above
  EXPECT_LT((round.r2 - sphere.r2).norm(), 5e-6);
  // n chords over the great-circle angle, n = floor(|r1 - r2| / 1 mm); 1e-6 m for the tangent
  // points' micrometres.
  const double angle = sphere.length / radius;
  const int n = static_cast<int>((sphere.r1 - sphere.r2).norm() / 0.001);
  EXPECT_NEAR(round.length, n * 2.0 * radius * std::sin(angle / (2.0 * n)), 1e-6);
}

TEST(WrapEllipsoid, ALineThatMissesOrEndsInsideDoesNotWrap) {
  EXPECT_EQ(
      wrap_ellipsoid(Vector3d(-0.1, -0.04, 0), Vector3d(0.1, -0.04, 0), kRadii, Quadrant{}, WrapMethod::hybrid).code,
      WrapCode::no_wrap);
  EXPECT_EQ(wrap_ellipsoid(Vector3d(-0.1, -0.01, 0), Vector3d(0.01, 0, 0), kRadii, Quadrant{}, WrapMethod::hybrid).code,
            WrapCode::inside_radius);
  EXPECT_EQ(
      wrap_ellipsoid(Vector3d(-0.2, -0.01, 0), Vector3d(-0.1, -0.01, 0), kRadii, Quadrant{}, WrapMethod::hybrid).code,
      WrapCode::no_wrap);
}

TEST(WrapEllipsoid, AQuadrantMirrorsTheStringToItsSide) {
  const Vector3d p1(-0.1, -0.01, 0.0), p2(0.12, -0.015, 0.0);
  const WrapResult below = wrap_ellipsoid(p1, p2, kRadii, Quadrant{1, -1}, WrapMethod::hybrid);
  const WrapResult above = wrap_ellipsoid(p1, p2, kRadii, Quadrant{1, 1}, WrapMethod::hybrid);
  ASSERT_TRUE(below.counts());
  ASSERT_TRUE(above.counts());
  EXPECT_LT(below.r1.y(), 0.0);
  EXPECT_GT(above.r1.y(), 0.0);
  EXPECT_GT(above.r2.y(), 0.0);
  EXPECT_GT(above.length, below.length);  // over the top is the long way for a line below the centre
}

TEST(WrapEllipsoid, MethodNamesReadAsOpenSimReadsThem) {
  EXPECT_EQ(parse_wrap_method("hybrid"), WrapMethod::hybrid);
  EXPECT_EQ(parse_wrap_method("Unassigned"), WrapMethod::hybrid);
  EXPECT_EQ(parse_wrap_method("MIDPOINT"), WrapMethod::midpoint);
  EXPECT_EQ(parse_wrap_method("Axial"), WrapMethod::axial);
  EXPECT_FALSE(parse_wrap_method("geodesic").has_value());
}

}  // namespace
}  // namespace osimskin::osim
