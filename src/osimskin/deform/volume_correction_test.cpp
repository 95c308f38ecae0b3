// The volume correction (volume_correction.hpp) on synthetic tube chains, and the joints it finds
// on a real model (skin_joints.hpp).
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/deform/bone_transforms.hpp"
#include "osimskin/deform/dual_quaternion_skinning.hpp"
#include "osimskin/deform/linear_blend_skinning.hpp"
#include "osimskin/deform/skin_deformer.hpp"
#include "osimskin/deform/skin_joints.hpp"
#include "osimskin/deform/volume_correction.hpp"
#include "osimskin/geometry/mesh_volume.hpp"
#include "osimskin/osim/model.hpp"
#include "support/synthetic_body.hpp"
#include "support/test_data.hpp"

namespace osimskin::deform {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Matrix3d rotation(const Eigen::Vector3d& axis, double angle) {
  return axis_angle_rotation(axis.normalized(), angle);
}

struct Chain {
  test::TubeChainSpec spec;
  fit::FittedBody body;
  std::vector<SkinJoint> joints;
};

// A tube of `segments` segments; joint s joins body s and s + 1 at the start of segment s.
Chain chain(int segments) {
  Chain c;
  c.spec.segments = segments;
  c.body = test::tube_chain(c.spec);
  for (int s = 1; s < segments; ++s) {
    c.joints.push_back({s, s + 1, Eigen::Vector3d(s * c.spec.segment_length, 0, 0)});
  }
  return c;
}

std::vector<RigidTransform> bones_for(const Chain& c, const std::vector<Eigen::Matrix3d>& joints) {
  const auto x = test::tube_chain_ground_transforms(c.spec, joints);
  std::vector<RigidTransform> bones(x.size());
  bone_transforms(x, inverse_bind(c.body.bind), bones);
  return bones;
}

double volume(const MatrixX3dR& v, const MatrixX3iR& f) { return geometry::signed_volume(v, f); }

TEST(VolumeCorrection, LeavesTheRestPoseAndRigidMotionsAlone) {
  const Chain c = chain(2);
  VolumeCorrection correction(c.body, c.joints);
  ASSERT_EQ(correction.joints().size(), 1u);
  // At rest: nothing moves.
  MatrixX3dR skin = c.body.rest_vertices;
  correction.apply(bones_for(c, {Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()}), skin);
  EXPECT_LT((skin - c.body.rest_vertices).cwiseAbs().maxCoeff(), 1e-12);
  // The whole chain turned as one: a rigid motion, nothing to restore.
  const auto bones = bones_for(c, {rotation({0, 1, 1}, 1.1), Eigen::Matrix3d::Identity()});
  MatrixX3dR lbs(skin.rows(), 3);
  linear_blend_skinning(c.body, bones, lbs);
  skin = lbs;
  correction.apply(bones, skin);
  EXPECT_LT((skin - lbs).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(VolumeCorrection, RestoresWhatLinearBlendSkinningLosesAtABentJoint) {
  const Chain c = chain(2);
  VolumeCorrectionOptions unbounded;
  unbounded.max_displacement = 0.03;  // the 8 mm default binds on this 5 cm tube past 90 degrees
  VolumeCorrection correction(c.body, c.joints, unbounded);
  VolumeCorrection bounded(c.body, c.joints);
  const double rest = volume(c.body.rest_vertices, c.body.triangles);
  for (const double degrees : {30.0, 60.0, 90.0, 120.0}) {
    const auto bones = bones_for(c, {Eigen::Matrix3d::Identity(), rotation({0, 0, 1}, degrees * kPi / 180.0)});
    MatrixX3dR skin(c.body.rest_vertices.rows(), 3);
    linear_blend_skinning(c.body, bones, skin);
    const MatrixX3dR lbs = skin;
    const double lost = 1.0 - volume(lbs, c.body.triangles) / rest;
    EXPECT_GT(lost, 0.002) << degrees << " degrees: LBS collapses the bend";
    correction.apply(bones, skin);
    // The joint's volume is restored exactly (Newton, two steps); the whole tube's within 0.1 %
    // of rest, where LBS lost up to 6 %.
    const double after = std::abs(volume(skin, c.body.triangles) / rest - 1.0);
    EXPECT_LT(after, 0.1 * lost) << degrees << " degrees";
    EXPECT_LT(after, 1e-3) << degrees << " degrees";
    // Only the blend zone moves: a vertex carried by one body alone keeps its place.
    for (Eigen::Index v = 0; v < skin.rows(); ++v) {
      if (c.body.weight_values(v, 0) == 1.0f || c.body.weight_bodies(v, 1) < 0) {
        EXPECT_EQ((skin.row(v) - lbs.row(v)).norm(), 0.0) << "vertex " << v;
      }
    }
    EXPECT_GT(correction.last_stats().largest_displacement, 0.0);
    EXPECT_LT(correction.last_stats().largest_displacement, 0.5 * c.spec.radius);
    // The default bound: no vertex moves more than 8 mm (one joint, influence <= 1), and the
    // loss still shrinks.
    MatrixX3dR b = lbs;
    bounded.apply(bones, b);
    EXPECT_LE(bounded.last_stats().largest_displacement, 0.008 + 1e-12);
    EXPECT_LT(std::abs(volume(b, c.body.triangles) / rest - 1.0), lost);
  }
}

TEST(VolumeCorrection, TakesDualQuaternionBulgeOutAndSolvesOverlappingJointsTogether) {
  const Chain c = chain(3);
  VolumeCorrectionOptions unbounded;
  unbounded.max_displacement = 0.03;
  VolumeCorrection correction(c.body, c.joints, unbounded);
  ASSERT_EQ(correction.joints().size(), 2u);
  const double rest = volume(c.body.rest_vertices, c.body.triangles);
  const auto bones = bones_for(c, {Eigen::Matrix3d::Identity(), rotation({0, 0, 1}, 1.4), rotation({0, 1, 0}, -1.2)});
  std::vector<DualQuaternion> q(bones.size());
  bone_dual_quaternions(bones, q);
  MatrixX3dR skin(c.body.rest_vertices.rows(), 3);
  dual_quaternion_skinning(c.body, q, skin);
  const double before = std::abs(volume(skin, c.body.triangles) / rest - 1.0);
  EXPECT_GT(before, 1e-3) << "DQS changes a bent tube's volume too";
  correction.apply(bones, skin);
  EXPECT_LT(std::abs(volume(skin, c.body.triangles) / rest - 1.0), 0.1 * before);
}

TEST(VolumeCorrection, TheWholeSkinStepMakesTheVolumeExact) {
  const Chain c = chain(3);
  VolumeCorrectionOptions options;
  options.whole_skin = true;
  options.max_displacement = 0.05;
  VolumeCorrection correction(c.body, c.joints, options);
  const double rest = volume(c.body.rest_vertices, c.body.triangles);
  const auto bones = bones_for(c, {Eigen::Matrix3d::Identity(), rotation({0, 0, 1}, 1.6), rotation({0, 0, 1}, 1.6)});
  MatrixX3dR skin(c.body.rest_vertices.rows(), 3);
  linear_blend_skinning(c.body, bones, skin);
  correction.apply(bones, skin);
  EXPECT_NEAR(volume(skin, c.body.triangles) / rest, 1.0, 1e-6);
  EXPECT_NEAR(correction.last_stats().volume_after, volume(skin, c.body.triangles), 1e-15);
}

TEST(VolumeCorrection, DropsJointsWithoutABlendZoneAndRejectsMismatchedInput) {
  const Chain c = chain(2);
  // Bodies 1 and 3: no vertex carries both.
  const std::vector<SkinJoint> none{{1, 3, Eigen::Vector3d::Zero()}};
  VolumeCorrection correction(c.body, none);
  EXPECT_TRUE(correction.empty());
  MatrixX3dR skin = c.body.rest_vertices;
  correction.apply(bones_for(c, {Eigen::Matrix3d::Identity(), rotation({0, 0, 1}, 1.0)}), skin);
  EXPECT_EQ(skin, c.body.rest_vertices);
  VolumeCorrection real(c.body, c.joints);
  MatrixX3dR wrong(3, 3);
  EXPECT_THROW(real.apply(bones_for(c, {Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()}), wrong),
               std::invalid_argument);
  EXPECT_THROW(real.apply(std::vector<RigidTransform>(1), skin), std::invalid_argument);
}

// gait2392: one joint per skinned body under another skinned body; the talus carries no skin, so
// the calcaneus joins the tibia at the ankle.
TEST(SkinJoints, FollowTheModelTreeOverBodiesWithoutSkin) {
  const osim::Model model = osim::read_model(test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim"));
  // A skin with two vertices a body (weights 1), on every body but ground and the tali.
  fit::FittedBody body;
  for (const auto& b : model.bodies) body.body_names.push_back(b.name);
  body.bind.assign(model.bodies.size(), RigidTransform{});
  std::vector<int> skinned;
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    if (model.bodies[b].name.find("talus") == std::string::npos) skinned.push_back(static_cast<int>(b));
  }
  body.rest_vertices = MatrixX3dR::Zero(static_cast<Eigen::Index>(skinned.size()), 3);
  body.weight_bodies = MatrixX4iR::Constant(static_cast<Eigen::Index>(skinned.size()), 4, -1);
  body.weight_values = MatrixX4fR::Zero(static_cast<Eigen::Index>(skinned.size()), 4);
  for (std::size_t i = 0; i < skinned.size(); ++i) {
    body.weight_bodies(static_cast<Eigen::Index>(i), 0) = skinned[i];
    body.weight_values(static_cast<Eigen::Index>(i), 0) = 1.0f;
  }
  const auto joints = skin_joints(model, body);
  auto index = [&](const char* name) {
    for (std::size_t b = 0; b < model.bodies.size(); ++b) {
      if (model.bodies[b].name == name) return static_cast<int>(b);
    }
    return -1;
  };
  ASSERT_EQ(joints.size(), skinned.size() - 1) << "every skinned body but the pelvis, the root";
  bool ankle = false;
  for (const SkinJoint& j : joints) {
    EXPECT_NE(j.child_body, index("pelvis"));
    if (j.child_body == index("calcn_r")) {
      ankle = true;
      EXPECT_EQ(j.parent_body, index("tibia_r"));
      // The ankle's centre in the tibia: gait2392's ankle_r location_in_parent (0, -0.43, 0),
      // with identity bind transforms.
      const auto& talus_joint =
          model.joints[static_cast<std::size_t>(model.bodies[static_cast<std::size_t>(index("talus_r"))].joint)];
      EXPECT_LT((j.rest_centre - talus_joint.child_offset.translation).norm(), 1e-12);
    }
  }
  EXPECT_TRUE(ankle);
}

TEST(SkinDeformer, KeepsVolumeByDefaultWithDqsAndScapeNotLbs) {
  EXPECT_FALSE(keeps_volume(Method::lbs, VolumeMode::automatic));
  EXPECT_TRUE(keeps_volume(Method::dqs, VolumeMode::automatic));
  EXPECT_TRUE(keeps_volume(Method::scape, VolumeMode::automatic));
  EXPECT_TRUE(keeps_volume(Method::lbs, VolumeMode::keep));
  EXPECT_FALSE(keeps_volume(Method::dqs, VolumeMode::free));
  EXPECT_EQ(parse_volume_mode("auto"), VolumeMode::automatic);
  EXPECT_EQ(parse_volume_mode("keep"), VolumeMode::keep);
  EXPECT_EQ(parse_volume_mode("free"), VolumeMode::free);
  EXPECT_THROW(parse_volume_mode("some"), InputError);
}

}  // namespace
}  // namespace osimskin::deform
