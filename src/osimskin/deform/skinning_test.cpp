// Bone transforms, linear blend skinning and dual quaternion skinning, on the gait2392 model and
// on synthetic tube chains built here.
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/deform/bone_transforms.hpp"
#include "osimskin/deform/dual_quaternion_skinning.hpp"
#include "osimskin/deform/linear_blend_skinning.hpp"
#include "osimskin/geometry/cross_section.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"
#include "support/synthetic_body.hpp"
#include "support/test_data.hpp"

namespace osimskin::deform {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Matrix3d rotation(const Eigen::Vector3d& axis, double angle) {
  return axis_angle_rotation(axis.normalized(), angle);
}

RigidTransform random_rigid(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  RigidTransform x;
  x.rotation = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  x.translation = {n(rng), n(rng), n(rng)};
  return x;
}

std::vector<RigidTransform> chain_bones(const test::TubeChainSpec& spec, const fit::FittedBody& body,
                                        const std::vector<Eigen::Matrix3d>& joints) {
  const auto x = test::tube_chain_ground_transforms(spec, joints);
  std::vector<RigidTransform> bones(x.size());
  bone_transforms(x, inverse_bind(body.bind), bones);
  return bones;
}

TEST(DeformBoneTransforms, MapBindFramesOntoPosedFrames) {
  const osim::Model model = osim::read_model(
      test::data("opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_simbody_adjusted_StaticOp.osim"));
  const Eigen::VectorXd q0 = osim::default_coordinates(model);
  const std::vector<RigidTransform> bind = osim::body_transforms(model, q0);
  const std::vector<RigidTransform> inv = inverse_bind(bind);

  std::vector<RigidTransform> m(model.bodies.size());
  bone_transforms(model, q0.data(), inv, m);
  for (const auto& x : m) {
    EXPECT_LT((x.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_LT(x.translation.norm(), 1e-12);
  }

  Eigen::VectorXd q1 = q0;
  for (Eigen::Index i = 0; i < q1.size(); ++i) q1[i] += 0.3 * std::sin(1.7 * static_cast<double>(i) + 0.4);
  osim::apply_couplers(model, q1);
  const std::vector<RigidTransform> x1 = osim::body_transforms(model, q1);
  bone_transforms(model, q1.data(), inv, m);
  std::vector<RigidTransform> m2(model.bodies.size());
  bone_transforms(x1, inv, m2);
  const Eigen::Vector3d local(0.03, -0.1, 0.02);  // a skin point fixed in each body
  for (std::size_t b = 0; b < m.size(); ++b) {
    const RigidTransform carried = m[b] * bind[b];
    EXPECT_LT((carried.rotation - x1[b].rotation).norm(), 1e-12) << model.bodies[b].name;
    EXPECT_LT((carried.translation - x1[b].translation).norm(), 1e-12) << model.bodies[b].name;
    EXPECT_LT((m[b].apply(bind[b].apply(local)) - x1[b].apply(local)).norm(), 1e-12);
    EXPECT_LT((m2[b].translation - m[b].translation).norm(), 1e-15);
  }
  std::vector<RigidTransform> wrong(3);
  EXPECT_THROW(bone_transforms(x1, inv, wrong), std::invalid_argument);
}

TEST(LinearBlendSkinning, IdentityTransformsReturnTheRestMesh) {
  test::TubeChainSpec spec;
  spec.segments = 3;
  const fit::FittedBody body = test::tube_chain(spec);
  const std::vector<RigidTransform> bones(body.bind.size());
  MatrixX3dR out(body.rest_vertices.rows(), 3);
  linear_blend_skinning(body, bones, out);
  EXPECT_LT((out - body.rest_vertices).cwiseAbs().maxCoeff(), 1e-15);

  // Radial unit normals of the tube come back unchanged.
  MatrixX3dR normals = body.rest_vertices;
  normals.col(0).setZero();
  normals.rowwise().normalize();
  normals.bottomRows(2) << -1, 0, 0, 1, 0, 0;
  MatrixX3dR out_n(normals.rows(), 3);
  linear_blend_skinning_normals(normals, body.weight_bodies, body.weight_values, bones, out_n);
  EXPECT_LT((out_n - normals).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(LinearBlendSkinning, BlendsTransformsByWeight) {
  test::TubeChainSpec spec;
  const fit::FittedBody body = test::tube_chain(spec);
  std::vector<RigidTransform> bones(body.bind.size());
  bones[2].translation = {0.0, 0.1, 0.0};  // only the child segment moves
  MatrixX3dR out(body.rest_vertices.rows(), 3);
  linear_blend_skinning(body, bones, out);
  int blended = 0;
  for (Eigen::Index v = 0; v < out.rows(); ++v) {
    double child = 0.0, sum = 0.0;
    for (int k = 0; k < 4; ++k) {
      if (body.weight_bodies(v, k) == 2) child = body.weight_values(v, k);
      if (body.weight_bodies(v, k) >= 0) sum += body.weight_values(v, k);
    }
    child /= sum;  // float weights: LBS divides by their sum
    if (child > 0.0 && child < 1.0) ++blended;
    EXPECT_NEAR(out(v, 1) - body.rest_vertices(v, 1), 0.1 * child, 1e-9) << "vertex " << v;
    EXPECT_NEAR(out(v, 0), body.rest_vertices(v, 0), 1e-15);
  }
  EXPECT_GT(blended, 0) << "the tube must have vertices in the blend zone";

  // The same rigid transform on every bone moves the mesh rigidly.
  std::mt19937 rng(7);
  const RigidTransform x = random_rigid(rng);
  std::vector<RigidTransform> same(body.bind.size(), x);
  linear_blend_skinning(body, same, out);
  for (Eigen::Index v = 0; v < out.rows(); ++v)
    EXPECT_LT((out.row(v).transpose() - x.apply(body.rest_vertices.row(v).transpose())).norm(), 1e-6);
}

TEST(LinearBlendSkinning, RejectsMismatchedInput) {
  const fit::FittedBody body = test::tube_chain({});
  const std::vector<RigidTransform> too_few(2);  // bodies 0 and 1 only: segment 2 has no transform
  MatrixX3dR out(body.rest_vertices.rows(), 3);
  EXPECT_THROW(linear_blend_skinning(body, too_few, out), std::invalid_argument);
  MatrixX3dR short_out(3, 3);
  EXPECT_THROW(linear_blend_skinning(body, std::vector<RigidTransform>(3), short_out), std::invalid_argument);
}

TEST(DualQuaternionSkinning, RoundTripsRigidTransforms) {
  std::mt19937 rng(3);
  for (int i = 0; i < 20; ++i) {
    const RigidTransform x = random_rigid(rng);
    const DualQuaternion q = to_dual_quaternion(x);
    EXPECT_NEAR(q.real.norm(), 1.0, 1e-14);
    EXPECT_NEAR(q.real.coeffs().dot(q.dual.coeffs()), 0.0, 1e-14) << "a unit dual quaternion";
    const RigidTransform back = to_rigid_transform(q);
    EXPECT_LT((back.rotation - x.rotation).norm(), 1e-12);
    EXPECT_LT((back.translation - x.translation).norm(), 1e-12);
  }
  // A scaled rotation contributes only its rotation.
  RigidTransform scaled;
  scaled.rotation = 2.0 * rotation({0, 0, 1}, 0.5);
  EXPECT_LT((to_rigid_transform(to_dual_quaternion(scaled)).rotation - rotation({0, 0, 1}, 0.5)).norm(), 1e-12);
}

TEST(DualQuaternionSkinning, IdentityTransformsReturnTheRestMesh) {
  const fit::FittedBody body = test::tube_chain({});
  std::vector<DualQuaternion> q(body.bind.size());
  bone_dual_quaternions(std::vector<RigidTransform>(body.bind.size()), q);
  MatrixX3dR out(body.rest_vertices.rows(), 3);
  dual_quaternion_skinning(body, q, out);
  EXPECT_LT((out - body.rest_vertices).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(DualQuaternionSkinning, EqualsLinearBlendSkinningForSingleBoneVertices) {
  test::TubeChainSpec spec;
  spec.segments = 3;
  spec.blend = 0.0;  // every vertex on exactly one bone
  const fit::FittedBody body = test::tube_chain(spec);
  std::mt19937 rng(11);
  std::vector<RigidTransform> bones(body.bind.size());
  for (auto& b : bones) b = random_rigid(rng);
  std::vector<DualQuaternion> q(bones.size());
  bone_dual_quaternions(bones, q);
  MatrixX3dR lbs(body.rest_vertices.rows(), 3), dqs(body.rest_vertices.rows(), 3);
  linear_blend_skinning(body, bones, lbs);
  dual_quaternion_skinning(body, q, dqs);
  EXPECT_LT((lbs - dqs).cwiseAbs().maxCoeff(), 1e-12);

  // Normals: rotated by the bone's rotation.
  MatrixX3dR normals = MatrixX3dR::Zero(body.rest_vertices.rows(), 3);
  normals.col(2).setOnes();
  MatrixX3dR nl(normals.rows(), 3), nd(normals.rows(), 3);
  linear_blend_skinning_normals(normals, body.weight_bodies, body.weight_values, bones, nl);
  dual_quaternion_skinning_normals(normals, body.weight_bodies, body.weight_values, q, nd);
  EXPECT_LT((nl - nd).cwiseAbs().maxCoeff(), 1e-12);
  const int b0 = body.weight_bodies(0, 0);
  EXPECT_LT((nd.row(0).transpose() - bones[static_cast<std::size_t>(b0)].rotation * Eigen::Vector3d::UnitZ()).norm(),
            1e-12);
}

TEST(DualQuaternionSkinning, AlignsAntipodalQuaternions) {
  const fit::FittedBody body = test::tube_chain({});
  std::vector<RigidTransform> bones(body.bind.size());
  bones[2].rotation = rotation({1, 0, 0}, 1.2);
  bones[2].translation = {0.0, 0.02, 0.0};
  std::vector<DualQuaternion> q(bones.size()), flipped(bones.size());
  bone_dual_quaternions(bones, q);
  flipped = q;
  flipped[2].real.coeffs() *= -1.0;  // the same rigid motion
  flipped[2].dual.coeffs() *= -1.0;
  MatrixX3dR a(body.rest_vertices.rows(), 3), b(body.rest_vertices.rows(), 3);
  dual_quaternion_skinning(body, q, a);
  dual_quaternion_skinning(body, flipped, b);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(DualQuaternionSkinning, KeepsTwistedCylinderCrossSectionWhereLbsCollapses) {
  test::TubeChainSpec spec;
  spec.ring_vertices = 48;
  spec.rings_per_segment = 48;  // fine enough that the twist between two rings stays small
  const fit::FittedBody body = test::tube_chain(spec);
  const auto bones = chain_bones(spec, body, {Eigen::Matrix3d::Identity(), rotation({1, 0, 0}, kPi * 170.0 / 180.0)});
  std::vector<DualQuaternion> q(bones.size());
  bone_dual_quaternions(bones, q);
  MatrixX3dR lbs(body.rest_vertices.rows(), 3), dqs(body.rest_vertices.rows(), 3);
  linear_blend_skinning(body, bones, lbs);
  dual_quaternion_skinning(body, q, dqs);
  const Eigen::Vector3d a(0, 0, 0), e(2 * spec.segment_length, 0, 0);  // the twist leaves the axis in place
  const geometry::CandyWrapper l =
      geometry::candy_wrapper(body.rest_vertices, lbs, body.triangles, a, e, a, e, 41, 0.05);
  const geometry::CandyWrapper d =
      geometry::candy_wrapper(body.rest_vertices, dqs, body.triangles, a, e, a, e, 41, 0.05);
  EXPECT_LT(l.min_ratio, 0.05) << "LBS at 170 degrees of twist: radius * cos(85 deg) at the joint";
  EXPECT_NEAR(l.at_fraction, 0.5, 0.05);
  EXPECT_GT(d.min_ratio, 0.95) << "DQS: only the chords of the twisted triangles between two rings";
  // DQS keeps every vertex at its rest distance from the twist axis.
  for (Eigen::Index v = 0; v < dqs.rows(); ++v)
    EXPECT_NEAR(dqs.row(v).tail<2>().norm(), body.rest_vertices.row(v).tail<2>().norm(), 1e-12);
}

}  // namespace
}  // namespace osimskin::deform
