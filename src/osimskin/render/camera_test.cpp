#include "osimskin/render/camera.hpp"

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"

namespace osimskin::render {
namespace {

Eigen::Vector3f project(const Camera& c, float aspect, const Eigen::Vector3f& p) {
  const Eigen::Vector4f clip = projection_matrix(c, aspect) * view_matrix(c) * p.homogeneous();
  return clip.head<3>() / clip.w();
}

TEST(Camera, ViewMatrixPutsTheTargetStraightAheadAndUpUp) {
  Camera c;
  c.eye = {1, 2, 3};
  c.target = {0, 1, 0};
  const Eigen::Vector4f t = view_matrix(c) * c.target.homogeneous();
  EXPECT_NEAR(t.x(), 0.0f, 1e-6f);
  EXPECT_NEAR(t.y(), 0.0f, 1e-6f);
  EXPECT_NEAR(t.z(), -(c.eye - c.target).norm(), 1e-5f);
  const Eigen::Vector3f above = project(c, 1.0f, c.target + Eigen::Vector3f(0, 0.1f, 0));
  EXPECT_GT(above.y(), 0.0f);
}

TEST(Camera, ParsesPresetsAndOrbitsAndRefusesTheRest) {
  EXPECT_EQ(parse_camera_spec("front").kind, CameraSpec::Kind::front);
  EXPECT_EQ(parse_camera_spec(" side ").kind, CameraSpec::Kind::side);
  EXPECT_EQ(parse_camera_spec("follow").kind, CameraSpec::Kind::follow);
  const CameraSpec o = parse_camera_spec("30,10,4.5");
  EXPECT_EQ(o.kind, CameraSpec::Kind::orbit);
  EXPECT_FLOAT_EQ(o.azimuth_degrees, 30.0f);
  EXPECT_FLOAT_EQ(o.elevation_degrees, 10.0f);
  EXPECT_FLOAT_EQ(o.distance, 4.5f);
  EXPECT_EQ(parse_camera_spec("45,20").distance, 0.0f);
  for (const char* bad : {"", "frontal", "1", "1,2,3,4", "a,b", "10,10,-1"}) {
    EXPECT_THROW(parse_camera_spec(bad), InputError) << bad;
  }
}

TEST(Camera, EveryPresetFramesTheWholeSubject) {
  Eigen::AlignedBox3f body(Eigen::Vector3f(-0.2f, 0.0f, -0.3f), Eigen::Vector3f(0.3f, 1.8f, 0.3f));
  for (const char* name : {"front", "side", "back", "top", "follow", "30,15", "-120,40"}) {
    for (float aspect : {16.0f / 9.0f, 0.5f}) {
      const Camera c = frame_subject(parse_camera_spec(name), body, aspect);
      float extent = 0.0f;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3f p = project(c, aspect, body.corner(static_cast<Eigen::AlignedBox3f::CornerType>(k)));
        EXPECT_LE(std::abs(p.x()), 1.0f) << name << " corner " << k;
        EXPECT_LE(std::abs(p.y()), 1.0f) << name << " corner " << k;
        EXPECT_GT(p.z(), -1.0f);
        EXPECT_LT(p.z(), 1.0f);
        extent = std::max({extent, std::abs(p.x()), std::abs(p.y())});
      }
      EXPECT_GT(extent, 0.6f) << name << ": the subject should fill the frame, not float in it";
    }
  }
  // Front looks along -X (from in front of the subject), side along -Z (from its right).
  const Camera front = frame_subject(parse_camera_spec("front"), body, 1.0f);
  EXPECT_GT(front.eye.x() - front.target.x(), 0.9f * (front.eye - front.target).norm());
  const Camera side = frame_subject(parse_camera_spec("side"), body, 1.0f);
  EXPECT_GT(side.eye.z() - side.target.z(), 0.9f * (side.eye - side.target).norm());
}

TEST(Camera, FollowCameraTracksThePointSmoothlyAndKeepsItsOffset) {
  Camera base;
  base.eye = {0, 1, 4};
  base.target = {0, 1, 0};
  FollowCamera follow(base, {0, 1, 0});
  Camera c = follow.at({0, 1, 0}, 0.0);
  EXPECT_NEAR((c.eye - c.target - (base.eye - base.target)).norm(), 0.0f, 1e-6f);
  // Walking at 1.2 m/s for 3 s, swaying 3 cm at the step frequency: the camera keeps up with
  // no lag to speak of and smooths the sway out...
  float sway_seen = 0.0f;
  for (int k = 1; k <= 90; ++k) {
    const float t = k / 30.0f;
    c = follow.at({1.2f * t + 0.03f * std::sin(2.0f * 3.14159f * 2.0f * t), 1, 0}, t);
    if (k > 45) sway_seen = std::max(sway_seen, std::abs(c.target.x() - 1.2f * t));
  }
  EXPECT_LT(sway_seen, 0.05f);
  EXPECT_NEAR(c.target.y(), 1.0f, 1e-6f);  // height is not followed
  // ...and after the point stops, it settles on it with a small overshoot.
  float most = 0.0f;
  for (int k = 91; k <= 400; ++k) {
    c = follow.at({3.6f, 1, 0}, k / 30.0);
    most = std::max(most, c.target.x());
  }
  EXPECT_NEAR(c.target.x(), 3.6f, 0.01f);
  EXPECT_LE(most, 3.6f + 0.35f);
}

}  // namespace
}  // namespace osimskin::render
