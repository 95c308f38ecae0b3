// The wrapped path on small models written here: a muscle over a drum centred on a pin joint
// (a pulley: its moment arm is the drum's radius, its length a closed-form string), ranges,
// inactive objects, two wraps on one path, drawn arcs; and the reader's refusals of wraps it
// cannot compute.
#include "osimskin/osim/wrapped_path.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/wrap_test_geometry.hpp"

namespace osimskin::osim {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using test_geometry::string_round_circle;

constexpr double kDrum = 0.05;  // m

// A pin joint about ground z at the origin; a muscle from ground (-0.3, 0, 0) to the arm's
// (0.3, 0, 0) (or through `points`), over the wrap objects `wraps` (XML) as `path_wraps`.
std::string pulley_xml(const std::string& wraps, const std::string& path_wraps,
                       const std::string& points =
                           "<PathPoint name=\"o\"><socket_parent_frame>/ground</socket_parent_frame>"
                           "<location>-0.3 0 0</location></PathPoint>"
                           "<PathPoint name=\"i\"><socket_parent_frame>/bodyset/arm</socket_parent_frame>"
                           "<location>0.3 0 0</location></PathPoint>") {
  return "<OpenSimDocument Version=\"40000\"><Model name=\"pulley\"><Ground name=\"ground\"><WrapObjectSet><objects>" +
         wraps +
         "</objects></WrapObjectSet></Ground>"
         "<BodySet><objects><Body name=\"arm\"><mass>1</mass></Body></objects></BodySet>"
         "<JointSet><objects><PinJoint name=\"pin\"><socket_parent_frame>/ground</socket_parent_frame>"
         "<socket_child_frame>/bodyset/arm</socket_child_frame><coordinates><Coordinate name=\"angle\"/></coordinates>"
         "</PinJoint></objects></JointSet>"
         "<ForceSet><objects><Thelen2003Muscle name=\"m\"><GeometryPath name=\"path\"><PathPointSet><objects>" +
         points + "</objects></PathPointSet><PathWrapSet><objects>" + path_wraps +
         "</objects></PathWrapSet></GeometryPath></Thelen2003Muscle></objects></ForceSet></Model></OpenSimDocument>";
}

std::string drum(const std::string& name = "drum", const std::string& extra = "") {
  return "<WrapCylinder name=\"" + name + "\"><radius>0.05</radius><length>0.2</length>" + extra + "</WrapCylinder>";
}

std::string path_wrap(const std::string& object, const std::string& range = "-1 -1",
                      const std::string& method = "hybrid") {
  return "<PathWrap name=\"w_" + object + "\"><wrap_object>" + object + "</wrap_object><method>" + method +
         "</method><range>" + range + "</range></PathWrap>";
}

struct Posed {
  Model model;
  Eigen::VectorXd q;
  std::vector<RigidTransform> x;
  WrappedPath path;
  void at(double angle) {
    q = default_coordinates(model);
    q[0] = angle;
    x = body_transforms(model, q);
    compute_wrapped_path(model, model.muscles[0], q.data(), x, path);
  }
};

Posed posed(const std::string& xml, double angle) {
  Posed p{parse_model(xml, "pulley.osim"), {}, {}, {}};
  p.at(angle);
  return p;
}

TEST(WrappedPath, AMuscleOverADrumOnItsJointIsAPulleyWhoseMomentArmIsTheRadius) {
  Posed p = posed(pulley_xml(drum(), path_wrap("drum")), 0.0);
  MomentArmScratch scratch;
  for (double angle : {0.1, 0.25, -0.1, -0.25}) {
    p.at(angle);
    ASSERT_EQ(p.path.elements.size(), 4u) << angle;  // origin, two tangent points, insertion
    EXPECT_TRUE(p.path.wraps[0].present);
    // Over the top (+y) for a positive angle, under for a negative one.
    const Vector2d insertion(0.3 * std::cos(angle), 0.3 * std::sin(angle));
    const double expected = string_round_circle(Vector2d(-0.3, 0), insertion, kDrum, angle < 0);
    EXPECT_NEAR(p.path.length, expected, 1e-12) << angle;
    EXPECT_NEAR(muscle_length(p.model, p.model.muscles[0], p.q.data(), p.x), expected, 1e-12);
    // The insertion turning up shortens the string by R per radian: moment arm +R (and -R below).
    const double ma = moment_arm(p.model, p.model.muscles[0], p.path, p.q.data(), 0, scratch);
    EXPECT_NEAR(ma, angle > 0 ? kDrum : -kDrum, 1e-8) << angle;
  }
}

TEST(WrappedPath, WithoutAWrapTheMomentArmIsThatOfTheStraightLine) {
  // Straight from (-0.3, 0) to the arm's (0.3 cos q, 0.3 sin q): L = 0.6 cos(q / 2), so
  // -dL/dq = 0.3 sin(q / 2).
  Posed p = posed(pulley_xml(drum("drum", "<active>false</active>"), path_wrap("drum")), 0.8);
  MomentArmScratch scratch;
  EXPECT_EQ(p.path.elements.size(), 2u);
  EXPECT_NEAR(p.path.length, 0.6 * std::cos(0.4), 1e-12);
  EXPECT_NEAR(moment_arm(p.model, p.model.muscles[0], p.path, p.q.data(), 0, scratch), 0.3 * std::sin(0.4), 1e-8);
}

TEST(WrappedPath, ARangeThatExcludesTheCrossingSegmentLeavesItStraight) {
  const std::string points =
      "<PathPoint name=\"o\"><socket_parent_frame>/ground</socket_parent_frame><location>-0.3 0 0</location></PathPoint>"
      "<PathPoint name=\"v\"><socket_parent_frame>/ground</socket_parent_frame><location>-0.2 0 0</location></PathPoint>"
      "<PathPoint name=\"i\"><socket_parent_frame>/bodyset/arm</socket_parent_frame><location>0.3 0 0</location></PathPoint>";
  const double angle = 0.2;
  const Vector2d insertion(0.3 * std::cos(angle), 0.3 * std::sin(angle));
  // Range 1 2: only the segment o-v (which misses the drum) is offered.
  const Posed excluded = posed(pulley_xml(drum(), path_wrap("drum", "1 2"), points), angle);
  EXPECT_FALSE(excluded.path.wraps[0].present);
  EXPECT_NEAR(excluded.path.length, 0.1 + (insertion - Vector2d(-0.2, 0)).norm(), 1e-12);
  // Range 2 3 (and -1 -1) take the segment v-i over the drum.
  for (const char* range : {"2 3", "-1 -1"}) {
    const Posed included = posed(pulley_xml(drum(), path_wrap("drum", range), points), angle);
    EXPECT_TRUE(included.path.wraps[0].present) << range;
    EXPECT_NEAR(included.path.length, 0.1 + string_round_circle(Vector2d(-0.2, 0), insertion, kDrum, false), 1e-12)
        << range;
  }
}

TEST(WrappedPath, TwoWrapsOnSeparateSegmentsBothApplyInPathOrder) {
  // o -> v over drum a (centred at (-0.21, 0.02)), v -> i over drum b (on the joint).
  const std::string points =
      "<PathPoint name=\"o\"><socket_parent_frame>/ground</socket_parent_frame><location>-0.3 0.04 0</location></PathPoint>"
      "<PathPoint name=\"v\"><socket_parent_frame>/ground</socket_parent_frame><location>-0.12 -0.01 0</location></PathPoint>"
      "<PathPoint name=\"i\"><socket_parent_frame>/bodyset/arm</socket_parent_frame><location>0.3 0 0</location></PathPoint>";
  const std::string a =
      "<WrapCylinder name=\"a\"><translation>-0.21 0.02 0</translation><radius>0.05</radius><length>0.2</length></WrapCylinder>";
  const Posed p = posed(pulley_xml(a + drum(), path_wrap("a", "1 2") + path_wrap("drum", "2 3"), points), 0.3);
  ASSERT_TRUE(p.path.wraps[0].present);
  ASSERT_TRUE(p.path.wraps[1].present);
  ASSERT_EQ(p.path.elements.size(), 7u);
  EXPECT_EQ(p.path.elements[1].wrap, 0);
  EXPECT_EQ(p.path.elements[4].wrap, 1);
  const Vector2d o(-0.3, 0.04), v(-0.12, -0.01), centre_a(-0.21, 0.02);
  const Vector2d insertion(0.3 * std::cos(0.3), 0.3 * std::sin(0.3));
  const double over_a = std::min(string_round_circle(o - centre_a, v - centre_a, kDrum, true),
                                 string_round_circle(o - centre_a, v - centre_a, kDrum, false));
  const double over_b =
      std::min(string_round_circle(v, insertion, kDrum, true), string_round_circle(v, insertion, kDrum, false));
  EXPECT_NEAR(p.path.length, over_a + over_b, 1e-12);
}

TEST(WrappedPath, TheDrawnPathFollowsTheDrumInFiveDegreeSteps) {
  const Posed p = posed(pulley_xml(drum(), path_wrap("drum")), 0.1);
  std::vector<Vector3d> points;
  const std::size_t n = muscle_path_points(p.model, p.model.muscles[0], p.q.data(), p.x, points);
  ASSERT_EQ(n, points.size());
  const WrapArc& arc = p.path.wraps[0].result.arc;
  const int pieces = arc_draw_segments(arc);
  EXPECT_EQ(pieces, static_cast<int>(std::ceil(std::abs(arc.angle) / (5.0 * std::numbers::pi / 180.0))));
  ASSERT_EQ(n, 4u + static_cast<std::size_t>(pieces - 1));
  EXPECT_TRUE(points.front().isApprox(Vector3d(-0.3, 0, 0)));
  for (std::size_t k = 1; k + 1 < n; ++k) EXPECT_NEAR(points[k].head<2>().norm(), kDrum, 1e-12) << k;
  for (std::size_t k = 2; k + 1 < n; ++k)
    EXPECT_LE((points[k] - points[k - 1]).norm(), kDrum * 5.0 * std::numbers::pi / 180.0);
  // Only the model's two path points are marked (the renderer draws OpenSim's path-point spheres
  // there, not on every arc sample).
  std::vector<Vector3d> again;
  std::vector<char> marked;
  ASSERT_EQ(muscle_path_points(p.model, p.model.muscles[0], p.q.data(), p.x, again, &marked), n);
  ASSERT_EQ(marked.size(), n);
  EXPECT_EQ(marked.front(), 1);
  EXPECT_EQ(marked.back(), 1);
  for (std::size_t k = 1; k + 1 < n; ++k) EXPECT_EQ(marked[k], 0) << k;
}

std::string reader_error(const std::string& xml) {
  try {
    parse_model(xml, "bad.osim");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(WrappedPath, TheReaderRefusesWrapsItCannotCompute) {
  const std::string missing = reader_error(pulley_xml(drum(), path_wrap("barrel")));
  EXPECT_NE(missing.find("wrap object \"barrel\" is not a wrap object of the model"), std::string::npos) << missing;
  EXPECT_NE(missing.find("PathWrap[@name='w_barrel']"), std::string::npos) << missing;
  const std::string obst = reader_error(pulley_xml("<WrapDoubleCylinderObst name=\"drum\"/>", path_wrap("drum")));
  EXPECT_NE(obst.find("wrap object \"drum\" is a WrapDoubleCylinderObst, which osimskin does not compute"),
            std::string::npos)
      << obst;
  const std::string quadrant = reader_error(pulley_xml(drum("drum", "<quadrant>up</quadrant>"), path_wrap("drum")));
  EXPECT_NE(quadrant.find("quadrant \"up\""), std::string::npos) << quadrant;
  const std::string method = reader_error(pulley_xml(drum(), path_wrap("drum", "-1 -1", "geodesic")));
  EXPECT_NE(method.find("method \"geodesic\""), std::string::npos) << method;
  const std::string range = reader_error(pulley_xml(drum(), path_wrap("drum", "1 5")));
  EXPECT_NE(range.find("range 1 5 goes past the path's 2 points"), std::string::npos) << range;
  const std::string radius = reader_error(pulley_xml(
      "<WrapCylinder name=\"drum\"><radius>-0.05</radius><length>0.2</length></WrapCylinder>", path_wrap("drum")));
  EXPECT_NE(radius.find("cannot be negative"), std::string::npos) << radius;
  const std::string ellipsoid = reader_error(pulley_xml(
      "<WrapEllipsoid name=\"drum\"><dimensions>0.05 0 0.05</dimensions></WrapEllipsoid>", path_wrap("drum")));
  EXPECT_NE(ellipsoid.find("three positive <dimensions>"), std::string::npos) << ellipsoid;
  // A wrap object on a frame the model does not have.
  const std::string frame = reader_error(pulley_xml(
      "<WrapCylinder name=\"drum\"><socket_frame>/bodyset/forearm</socket_frame><radius>0.05</radius><length>0.2</length></WrapCylinder>",
      path_wrap("drum")));
  EXPECT_NE(frame.find("/bodyset/forearm"), std::string::npos) << frame;
  EXPECT_NE(frame.find("WrapCylinder[@name='drum']"), std::string::npos) << frame;
}

TEST(WrappedPath, AThreeXWrapObjectOnABodyNoJointConnectsIsRefused) {
  // 3.x layout: wrap objects live inside their Body; the reader refuses the unconnected body
  // (naming it) before its wrap objects are read.
  const std::string xml =
      "<OpenSimDocument Version=\"30000\"><Model name=\"m\"><BodySet><objects>"
      "<Body name=\"ground\"><mass>0</mass></Body>"
      "<Body name=\"loose\"><mass>1</mass><WrapObjectSet><objects>" +
      drum() +
      "</objects></WrapObjectSet></Body>"
      "</objects></BodySet></Model></OpenSimDocument>";
  const std::string e = reader_error(xml);
  EXPECT_NE(e.find("body \"loose\" has no joint"), std::string::npos) << e;
}

}  // namespace
}  // namespace osimskin::osim
