// Feet and hands by body name, and the registration weights that pin the feet.
#include "osimskin/deform/body_roles.hpp"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace osimskin::deform {
namespace {

TEST(BodyRoles, FeetAndHandsByName) {
  EXPECT_TRUE(is_foot_body("calcn_r"));
  EXPECT_TRUE(is_foot_body("Toes_L"));
  EXPECT_TRUE(is_foot_body("talus_l"));
  EXPECT_FALSE(is_foot_body("tibia_r"));
  EXPECT_FALSE(is_foot_body("pelvis"));
  EXPECT_TRUE(is_hand_body("hand_r"));
  EXPECT_FALSE(is_hand_body("radius_r"));
}

TEST(BodyRoles, FootEmphasisWeighsTheFeetOnly) {
  const std::vector<std::string> names{"ground", "pelvis", "tibia_r", "calcn_r", "toes_r"};
  EXPECT_EQ(foot_emphasis_weights(names, 50.0), (std::vector<double>{1, 1, 1, 50, 50}));
  EXPECT_EQ(foot_emphasis_weights(names), (std::vector<double>{1, 1, 1, 100, 100}));
}

}  // namespace
}  // namespace osimskin::deform
