// The torus kernel: a string through the ring wraps round the inner side of the tube. For a
// line parallel to the torus's axis the core circle's nearest point is known, and the string is
// the planar one round the tube's cross-section.
#include "osimskin/osim/wrap_torus.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "osimskin/osim/wrap_test_geometry.hpp"

namespace osimskin::osim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kRing = 0.05, kTube = 0.01, kH = 0.05;  // m

TEST(WrapTorus, AStringThroughTheRingWrapsRoundTheInsideOfTheTube) {
  const double x = kRing - 0.3 * kTube;  // cuts the tube's inner half
  // In the tube's cross-section (centre (kRing, 0), axes x and z) the ends are (-0.3 r, +-h),
  // and the string goes round the side facing the torus's axis (-x): counter-clockwise.
  const double expected =
      test_geometry::string_round_circle(Vector2d(x - kRing, kH), Vector2d(x - kRing, -kH), kTube, true);
  for (double turn : {0.0, 0.9, -2.5}) {
    const Eigen::Matrix3d rz = Eigen::AngleAxisd(turn, Vector3d::UnitZ()).toRotationMatrix();
    const Vector3d p1 = rz * Vector3d(x, 0, kH), p2 = rz * Vector3d(x, 0, -kH);
    for (bool single : {true, false}) {
      const WrapResult r = wrap_torus(p1, p2, kTube, kRing, Quadrant{}, single);
      ASSERT_TRUE(r.counts()) << turn;
      EXPECT_EQ(r.code, WrapCode::wrapped);
      EXPECT_NEAR((r.r1 - p1).norm() + r.length + (p2 - r.r2).norm(), expected, 1e-12) << turn;
      // The tangent points lie on the torus, nearer the axis than the core circle.
      for (const Vector3d& t : {r.r1, r.r2}) {
        EXPECT_NEAR(std::hypot(std::hypot(t.x(), t.y()) - kRing, t.z()), kTube, 1e-12);
        EXPECT_LT(std::hypot(t.x(), t.y()), kRing);
      }
      EXPECT_LT((arc_point(r.arc, 0.0) - r.r1).norm(), 1e-12);
      EXPECT_LT((arc_point(r.arc, 1.0) - r.r2).norm(), 1e-12);
      EXPECT_NEAR(std::hypot(std::hypot(arc_point(r.arc, 0.5).x(), arc_point(r.arc, 0.5).y()) - kRing,
                             arc_point(r.arc, 0.5).z()),
                  kTube, 1e-12);
    }
  }
}

TEST(WrapTorus, AStringClearOfTheTubeDoesNotWrap) {
  // Through the hole, clear of the tube.
  EXPECT_FALSE(wrap_torus(Vector3d(0.01, 0, kH), Vector3d(0.01, 0, -kH), kTube, kRing, Quadrant{}, true).counts());
  // (A string outside the ring is not clear: OpenSim's cylinder, constrained to the side facing
  // the axis, wraps when both ends lie on the other side, and so takes it round the inside.)
  const WrapResult outside = wrap_torus(Vector3d(0.1, 0, kH), Vector3d(0.1, 0, -kH), kTube, kRing, Quadrant{}, true);
  ASSERT_TRUE(outside.counts());
  EXPECT_LT(std::hypot(outside.r1.x(), outside.r1.y()), kRing);
  // A quadrant that excludes the near side of the ring.
  EXPECT_FALSE(
      wrap_torus(Vector3d(kRing - 0.003, 0, kH), Vector3d(kRing - 0.003, 0, -kH), kTube, kRing, Quadrant{0, -1}, true)
          .counts());
}

}  // namespace
}  // namespace osimskin::osim
