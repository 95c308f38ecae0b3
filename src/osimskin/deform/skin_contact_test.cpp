// Contact between skin parts (skin_contact.hpp) on synthetic shapes and a real model's names.
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/deform/bone_transforms.hpp"
#include "osimskin/deform/linear_blend_skinning.hpp"
#include "osimskin/deform/skin_contact.hpp"
#include "osimskin/deform/skin_deformer.hpp"
#include "osimskin/geometry/mesh_volume.hpp"
#include "osimskin/geometry/self_intersection.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"
#include "support/synthetic_body.hpp"
#include "support/test_data.hpp"

namespace osimskin::deform {
namespace {

constexpr double kPi = std::numbers::pi;

// A tube of two segments bent at its joint by `degrees` and skinned by LBS: the inside of the bend
// passes through itself (a knee's crease).
MatrixX3dR bent_tube(const fit::FittedBody& tube, const test::TubeChainSpec& spec, double degrees) {
  std::vector<RigidTransform> bones(3);
  const std::vector<Eigen::Matrix3d> joints{Eigen::Matrix3d::Identity(),
                                            axis_angle_rotation(Eigen::Vector3d::UnitZ(), kPi * degrees / 180.0)};
  bone_transforms(test::tube_chain_ground_transforms(spec, joints), inverse_bind(tube.bind), bones);
  MatrixX3dR lbs(tube.rest_vertices.rows(), 3);
  linear_blend_skinning(tube, bones, lbs);
  return lbs;
}

// Two meshes as one fitted body whose vertices all follow body 1 (no skin weights are read
// unless rigid_parts).
fit::FittedBody body_of(const test::SimpleMesh& mesh) {
  fit::FittedBody body;
  body.rest_vertices = mesh.vertices;
  body.triangles = mesh.triangles;
  body.weight_bodies = MatrixX4iR::Constant(mesh.vertices.rows(), 4, -1);
  body.weight_bodies.col(0).setConstant(1);
  body.weight_values = MatrixX4fR::Zero(mesh.vertices.rows(), 4);
  body.weight_values.col(0).setConstant(1.0f);
  return body;
}

TEST(SkinContact, FlattensTheCreaseOfABentTube) {
  test::TubeChainSpec spec;
  const fit::FittedBody tube = test::tube_chain(spec);
  MatrixX3dR skin = bent_tube(tube, spec, 120.0);
  const MatrixX3dR skinned = skin;
  const std::size_t crossing = geometry::count_self_intersections(skin, tube.triangles);
  ASSERT_GT(crossing, 0u) << "LBS folds the inside of the bend";
  SkinContact contact(tube, std::vector<bool>(static_cast<std::size_t>(tube.rest_vertices.rows()), false),
                      std::vector<int>(static_cast<std::size_t>(tube.triangles.rows()), -1));
  contact.apply(skin);
  const SkinContactStats& s = contact.last_stats();
  EXPECT_EQ(s.pairs_before, crossing);
  EXPECT_EQ(s.pairs_after, 0u);
  EXPECT_EQ(geometry::count_self_intersections(skin, tube.triangles), 0u);
  EXPECT_GT(s.passes, 0);
  EXPECT_GT(s.max_push, 0.0);
  EXPECT_LE(s.max_push, SkinContactOptions{}.max_push);
  // Only the skin about the crease moves: the bend's inner sides overlap for r / tan(30 deg) =
  // 8.7 cm from the joint (at x = 0.3), the pushes spread a few rings (1.9 cm each) beyond;
  // nothing moves 15 cm away, or on the outside of the bend.
  double far_moved = 0.0, near_moved = 0.0, outside_moved = 0.0;
  for (Eigen::Index v = 0; v < skin.rows(); ++v) {
    const double moved = (skin.row(v) - skinned.row(v)).norm();
    const double from_joint = (tube.rest_vertices.row(v) - Eigen::RowVector3d(0.3, 0, 0)).norm();
    double& bin = from_joint > 0.15 ? far_moved : near_moved;
    bin = std::max(bin, moved);
    if (tube.rest_vertices(v, 1) < -0.03) outside_moved = std::max(outside_moved, moved);
  }
  EXPECT_EQ(far_moved, 0.0);
  EXPECT_EQ(outside_moved, 0.0);
  EXPECT_GT(near_moved, 0.0);
  EXPECT_LE(s.max_move, 2.0 * SkinContactOptions{}.max_push);
  // Contact dents: some volume goes (measured 5.6 % of this thin tube; the volume correction gives
  // it back in a skin, skin_deformer.hpp).
  const double loss =
      1.0 - geometry::signed_volume(skin, tube.triangles) / geometry::signed_volume(skinned, tube.triangles);
  EXPECT_GT(loss, 0.0);
  EXPECT_LT(loss, 0.08);
}

TEST(SkinContact, AFirmPartDentsASoftOneAndKeepsItsShape) {
  // A small firm sphere 6 mm into a large soft one.
  const test::SimpleMesh soft = test::icosphere(4, 0.1), firm = test::icosphere(2, 0.02, {0.114, 0, 0});
  const test::SimpleMesh both = test::concatenate(soft, firm);
  const fit::FittedBody body = body_of(both);
  std::vector<bool> is_firm(static_cast<std::size_t>(both.vertices.rows()), false);
  for (Eigen::Index v = soft.vertices.rows(); v < both.vertices.rows(); ++v)
    is_firm[static_cast<std::size_t>(v)] = true;
  MatrixX3dR skin = both.vertices;
  SkinContact contact(body, is_firm, std::vector<int>(static_cast<std::size_t>(both.triangles.rows()), -1));
  contact.apply(skin);
  EXPECT_GT(contact.last_stats().pairs_before, 0u);
  EXPECT_EQ(contact.last_stats().pairs_after, 0u);
  EXPECT_EQ(geometry::count_self_intersections(skin, both.triangles), 0u);
  // The firm sphere did not move at all; the soft one is dented where it met it, at least as deep
  // as the firm sphere went in (6 mm), and round elsewhere.
  for (Eigen::Index v = soft.vertices.rows(); v < both.vertices.rows(); ++v)
    EXPECT_EQ(skin.row(v), both.vertices.row(v));
  double deepest = 0.0, far_moved = 0.0;
  for (Eigen::Index v = 0; v < soft.vertices.rows(); ++v) {
    const double depth = 0.1 - skin.row(v).norm();
    if (both.vertices(v, 0) > 0.08) deepest = std::max(deepest, depth);
    if (both.vertices(v, 0) < 0.0) far_moved = std::max(far_moved, std::abs(depth));
  }
  EXPECT_GT(deepest, 0.006);
  EXPECT_LT(deepest, 0.02);
  EXPECT_LT(far_moved, 1e-12);
}

TEST(SkinContact, AHandBuriedDeeperThanTheTissueGivesMovesOutAsAWhole) {
  // A firm sphere (a hand) 3 cm into a soft one that gives at most 1 cm.
  const test::SimpleMesh soft = test::icosphere(4, 0.1), firm = test::icosphere(2, 0.02, {0.09, 0, 0});
  const test::SimpleMesh both = test::concatenate(soft, firm);
  const fit::FittedBody body = body_of(both);
  const auto nv = static_cast<std::size_t>(both.vertices.rows());
  std::vector<bool> is_firm(nv, false);
  YieldingParts hand;
  hand.count = 1;
  hand.part.assign(nv, -1);
  hand.weight.assign(nv, 0.0);
  for (auto v = static_cast<std::size_t>(soft.vertices.rows()); v < nv; ++v) {
    is_firm[v] = true;
    hand.part[v] = 0;
    hand.weight[v] = 1.0;
  }
  SkinContactOptions options;
  options.max_push = 0.01;
  const std::vector<int> no_digits(static_cast<std::size_t>(both.triangles.rows()), -1);
  // Held in place, the hand stays buried.
  {
    MatrixX3dR skin = both.vertices;
    SkinContact contact(body, is_firm, no_digits, options);
    contact.apply(skin);
    EXPECT_GT(contact.last_stats().pairs_after, 0u);
    EXPECT_EQ(contact.last_stats().max_hand_shift, 0.0);
  }
  MatrixX3dR skin = both.vertices;
  SkinContact contact(body, is_firm, no_digits, options, hand);
  contact.apply(skin);
  const SkinContactStats& stats = contact.last_stats();
  EXPECT_EQ(stats.pairs_after, 0u);
  EXPECT_EQ(geometry::count_self_intersections(skin, both.triangles), 0u);
  // Moved out along +x as a whole, by what the soft sphere could not take (3 cm less its 1 cm),
  // within the frame's bound, and the shift reported is the move.
  const Eigen::RowVector3d shift = skin.row(soft.vertices.rows()) - both.vertices.row(soft.vertices.rows());
  for (Eigen::Index v = soft.vertices.rows(); v < both.vertices.rows(); ++v) {
    EXPECT_LT((skin.row(v) - both.vertices.row(v) - shift).norm(), 1e-12);
  }
  EXPECT_GT(shift.x(), 0.015);
  EXPECT_LT(shift.x(), options.max_hand_shift + 1e-12);
  EXPECT_LT(std::hypot(shift.y(), shift.z()), 0.2 * shift.x());
  EXPECT_NEAR(stats.max_hand_shift, shift.norm(), 1e-12);
  // Applied again to the same frame, the shift goes on from where it was (the frame's bound holds).
  contact.apply(skin, true);
  EXPECT_NEAR(contact.last_stats().max_hand_shift, shift.norm(), 1e-12);
  hand.weight.pop_back();
  EXPECT_THROW(SkinContact(body, is_firm, no_digits, options, hand), std::invalid_argument);
}

TEST(SkinContact, LeavesTheDigitsAndCountsWhatItCouldNotMend) {
  const test::SimpleMesh crossing =
      test::concatenate(test::box_mesh({0, 0, 0}, {0.5, 0.5, 0.5}), test::box_mesh({0.6, 0.3, 0.2}, {0.5, 0.5, 0.5}));
  const fit::FittedBody body = body_of(crossing);
  const std::vector<bool> soft(8 * 2, false);
  // One group of digits: nothing to do.
  {
    MatrixX3dR skin = crossing.vertices;
    SkinContact contact(body, soft, std::vector<int>(24, 3));
    contact.apply(skin);
    EXPECT_EQ(contact.last_stats().pairs_before, 0u);
    EXPECT_EQ(contact.last_stats().passes, 0);
    EXPECT_EQ(skin, crossing.vertices);
  }
  // Two boxes 40 cm into each other: more than max_push mends; the pairs left are counted as a
  // full recount finds them (one pass, so the incremental count is what is compared).
  {
    MatrixX3dR skin = crossing.vertices;
    SkinContactOptions one;
    one.max_passes = 1;
    SkinContact contact(body, soft, std::vector<int>(24, -1), one);
    contact.apply(skin);
    EXPECT_GT(contact.last_stats().pairs_after, 0u);
    EXPECT_EQ(contact.last_stats().pairs_after, geometry::count_self_intersections(skin, crossing.triangles));
  }
  EXPECT_THROW(SkinContact(body, std::vector<bool>(3), std::vector<int>(24, -1)), std::invalid_argument);
  SkinContact contact(body, soft, std::vector<int>(24, -1));
  MatrixX3dR wrong(3, 3);
  EXPECT_THROW(contact.apply(wrong), std::invalid_argument);
}

TEST(SkinContact, HandsAndFeetOfARealModelAreFirmAndTheirDigitsGrouped) {
  const osim::Model model =
      osim::read_model(test::data("opensim-models/Models/Hamner/FullBodyModel_Hamner2010_v2_0.osim"));
  // One vertex a body and a triangle of three vertices of one body each: enough for the names.
  auto index = [&](const char* name) {
    for (std::size_t b = 0; b < model.bodies.size(); ++b) {
      if (model.bodies[b].name == name) return static_cast<int>(b);
    }
    return -1;
  };
  const std::vector<const char*> names{"hand_r", "hand_l", "toes_r", "toes_l", "calcn_r", "femur_r"};
  fit::FittedBody body;
  const auto n = static_cast<Eigen::Index>(names.size() * 3);
  body.rest_vertices = MatrixX3dR::Zero(n, 3);
  body.triangles.resize(static_cast<Eigen::Index>(names.size()), 3);
  body.weight_bodies = MatrixX4iR::Constant(n, 4, -1);
  body.weight_values = MatrixX4fR::Zero(n, 4);
  for (std::size_t i = 0; i < names.size(); ++i) {
    ASSERT_GE(index(names[i]), 0) << names[i];
    for (int k = 0; k < 3; ++k) {
      const auto v = static_cast<Eigen::Index>(3 * i + static_cast<std::size_t>(k));
      body.weight_bodies(v, 0) = index(names[i]);
      body.weight_values(v, 0) = 1.0f;
      body.triangles(static_cast<Eigen::Index>(i), k) = static_cast<int>(v);
    }
  }
  const std::vector<bool> firm = firm_vertices(model, body);
  const std::vector<int> digits = triangle_digit_groups(model, body);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(firm[static_cast<std::size_t>(3 * i)]) << names[static_cast<std::size_t>(i)];
  EXPECT_FALSE(firm[15]) << "the thigh is soft";
  EXPECT_GE(digits[0], 0);
  EXPECT_EQ(digits[0], digits[1]) << "both hands are one group";
  EXPECT_GE(digits[2], 0);
  EXPECT_GE(digits[3], 0);
  EXPECT_NE(digits[2], digits[3]) << "each toes body its own";
  EXPECT_NE(digits[2], digits[0]);
  EXPECT_EQ(digits[4], -1) << "the heel is no digit";
  EXPECT_EQ(digits[5], -1);
}

TEST(SkinContact, TheArmsOfARealModelYieldFromTheShoulderToTheHand) {
  const osim::Model model =
      osim::read_model(test::data("opensim-models/Models/Hamner/FullBodyModel_Hamner2010_v2_0.osim"));
  fit::FittedBody body;
  body.bind = osim::body_transforms(model, osim::default_coordinates(model));
  const auto centre = [&](const char* name) {  // the rest position of the joint a body hangs from
    const int b = model.body_index(name);
    for (const osim::Joint& joint : model.joints) {
      if (joint.child_body == b) return body.bind[static_cast<std::size_t>(b)].apply(joint.child_offset.translation);
    }
    return Eigen::Vector3d(Eigen::Vector3d::Constant(std::nan("")));
  };
  const Eigen::Vector3d shoulder = centre("humerus_l"), wrist = centre("hand_l");
  // Vertices: on the torso; at the left shoulder; halfway down the left arm (forearm); at the left
  // wrist and beyond (the hand); half torso, half upper arm a quarter down; the right hand.
  const std::vector<std::pair<std::vector<std::pair<const char*, float>>, Eigen::Vector3d>> vertices{
      {{{"torso", 1.0f}}, shoulder},
      {{{"humerus_l", 1.0f}}, shoulder},
      {{{"radius_l", 1.0f}}, 0.5 * (shoulder + wrist)},
      {{{"hand_l", 1.0f}}, wrist + 0.05 * (wrist - shoulder)},
      {{{"torso", 0.5f}, {"humerus_l", 0.5f}}, shoulder + 0.25 * (wrist - shoulder)},
      {{{"hand_r", 1.0f}}, centre("hand_r")},
  };
  const auto n = static_cast<Eigen::Index>(vertices.size());
  body.rest_vertices.resize(n, 3);
  body.weight_bodies = MatrixX4iR::Constant(n, 4, -1);
  body.weight_values = MatrixX4fR::Zero(n, 4);
  for (Eigen::Index v = 0; v < n; ++v) {
    const auto& [weights, position] = vertices[static_cast<std::size_t>(v)];
    body.rest_vertices.row(v) = position.transpose();
    for (std::size_t k = 0; k < weights.size(); ++k) {
      body.weight_bodies(v, static_cast<Eigen::Index>(k)) = model.body_index(weights[k].first);
      body.weight_values(v, static_cast<Eigen::Index>(k)) = weights[k].second;
    }
  }
  const YieldingParts arms = hand_parts(model, body);
  EXPECT_EQ(arms.count, 2);
  EXPECT_EQ(arms.part[0], -1) << "the torso stays";
  EXPECT_GE(arms.part[1], 0);
  EXPECT_NEAR(arms.weight[1], 0.0, 1e-12) << "the shoulder joint is the pivot";
  EXPECT_EQ(arms.part[2], arms.part[1]) << "the forearm is on the hand's arm";
  EXPECT_NEAR(arms.weight[2], 0.5, 1e-9);
  EXPECT_EQ(arms.part[3], arms.part[1]);
  EXPECT_NEAR(arms.weight[3], 1.0, 1e-12) << "the hand moves whole";
  EXPECT_NEAR(arms.weight[4], 0.125, 1e-6) << "half the weight, a quarter down the arm";
  EXPECT_GE(arms.part[5], 0);
  EXPECT_NE(arms.part[5], arms.part[1]) << "each arm its own part";
  EXPECT_NEAR(arms.weight[5], 1.0, 1e-12);

  // An arm-only model: the forearm-and-hand body and the upper arm yield, not the base it hangs
  // from (the model's root, which carries the trunk's skin).
  const osim::Model arm26 = osim::read_model(test::data("opensim-models/Models/Arm26/arm26.osim"));
  fit::FittedBody arm;
  arm.bind = osim::body_transforms(arm26, osim::default_coordinates(arm26));
  const std::vector<const char*> names{"base", "r_humerus", "r_ulna_radius_hand"};
  arm.rest_vertices = MatrixX3dR::Zero(3, 3);
  arm.weight_bodies = MatrixX4iR::Constant(3, 4, -1);
  arm.weight_values = MatrixX4fR::Zero(3, 4);
  for (Eigen::Index v = 0; v < 3; ++v) {
    ASSERT_GE(arm26.body_index(names[static_cast<std::size_t>(v)]), 0) << names[static_cast<std::size_t>(v)];
    arm.weight_bodies(v, 0) = arm26.body_index(names[static_cast<std::size_t>(v)]);
    arm.weight_values(v, 0) = 1.0f;
  }
  const YieldingParts arm_parts = hand_parts(arm26, arm);
  EXPECT_EQ(arm_parts.count, 1);
  EXPECT_EQ(arm_parts.part[0], -1) << "the base stays";
  EXPECT_EQ(arm_parts.part[1], 0);
  EXPECT_EQ(arm_parts.part[2], 0);
}

TEST(SkinDeformer, ResolvesContactByDefaultWithDqsAndScapeNotLbs) {
  EXPECT_FALSE(resolves_contact(Method::lbs, ContactMode::automatic));
  EXPECT_TRUE(resolves_contact(Method::dqs, ContactMode::automatic));
  EXPECT_TRUE(resolves_contact(Method::scape, ContactMode::automatic));
  EXPECT_TRUE(resolves_contact(Method::lbs, ContactMode::on));
  EXPECT_FALSE(resolves_contact(Method::dqs, ContactMode::off));
  EXPECT_EQ(parse_contact_mode("auto"), ContactMode::automatic);
  EXPECT_EQ(parse_contact_mode("on"), ContactMode::on);
  EXPECT_EQ(parse_contact_mode("off"), ContactMode::off);
  EXPECT_THROW(parse_contact_mode("some"), InputError);
}

}  // namespace
}  // namespace osimskin::deform
