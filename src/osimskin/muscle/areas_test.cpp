// Areas of influence on the gait2392 model fitted with the MakeHuman template: the areas stay on
// the limb the muscle spans and on its side of the bone, where the paper's leaked.
#include <algorithm>

#include <gtest/gtest.h>

#include "osimskin/fit/fit.hpp"
#include "osimskin/muscle/areas.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "support/gait2392_walk.hpp"
#include "support/test_data.hpp"

namespace osimskin::muscle {
namespace {

const test::FittedWalk& gait2392() { return test::fitted_gait2392_walk(); }

bool on_left_leg(const std::string& body) { return body.size() > 2 && body.substr(body.size() - 2) == "_l"; }

TEST(MuscleAreas, ThighMusclesStayOffTheOtherLeg) {
  const auto& f = gait2392();
  const auto areas = muscle_areas(f.model, f.body);
  std::size_t checked = 0;
  for (const char* name : {"grac_r", "add_brev_r", "add_long_r", "add_mag1_r", "add_mag2_r", "add_mag3_r", "semimem_r",
                           "semiten_r", "bifemlh_r", "bifemsh_r"}) {
    const int m = f.model.muscle_index(name);
    ASSERT_GE(m, 0) << name;
    const auto& area = areas[static_cast<std::size_t>(m)];
    EXPECT_GT(area.vertices.size(), 50u) << name;
    for (int v : area.vertices) {
      for (int k = 0; k < 4; ++k) {
        const int b = f.body.weight_bodies(v, k);
        if (b < 0 || f.body.weight_values(v, k) <= 0.0f) continue;
        ASSERT_FALSE(on_left_leg(f.model.bodies[b].name))
            << name << " vertex " << v << " is skinned to " << f.model.bodies[b].name;
      }
    }
    ++checked;
  }
  EXPECT_EQ(checked, 10u);
}

TEST(MuscleAreas, PeroneusLongusStaysOnTheLateralShank) {
  const auto& f = gait2392();
  const auto areas = muscle_areas(f.model, f.body);
  const int m = f.model.muscle_index("per_long_r");
  ASSERT_GE(m, 0);
  const auto& area = areas[static_cast<std::size_t>(m)];
  ASSERT_GT(area.vertices.size(), 30u);
  // Lateral on the right leg is +Z (OpenSim's Z is the subject's right) of the shank's axis.
  const auto x = osim::body_transforms(f.model, f.body.q0);
  const int tibia = f.model.body_index("tibia_r");
  const Eigen::Vector3d knee = x[tibia].translation;
  std::size_t lateral = 0, shank = 0;
  for (int v : area.vertices) {
    if (fit::dominant_body(f.body)[static_cast<std::size_t>(v)] != tibia) continue;
    ++shank;
    if (f.body.rest_vertices(v, 2) > knee.z()) ++lateral;
  }
  ASSERT_GT(shank, 20u);
  EXPECT_GE(static_cast<double>(lateral) / static_cast<double>(shank), 0.9) << lateral << " of " << shank;
}

TEST(MuscleAreas, FalloffIsSmoothAndWithinTheHardArea) {
  const auto& f = gait2392();
  const auto hard = muscle_areas(f.model, f.body);
  AreaOptions soft_options;
  soft_options.falloff = true;
  const auto soft = muscle_areas(f.model, f.body, soft_options);
  const int m = f.model.muscle_index("soleus_r");
  const auto& h = hard[static_cast<std::size_t>(m)];
  const auto& s = soft[static_cast<std::size_t>(m)];
  EXPECT_LE(s.vertices.size(), h.vertices.size());
  EXPECT_TRUE(std::includes(h.vertices.begin(), h.vertices.end(), s.vertices.begin(), s.vertices.end()));
  float lo = 1.0f, hi = 0.0f;
  for (float w : s.weights) {
    lo = std::min(lo, w);
    hi = std::max(hi, w);
  }
  EXPECT_EQ(hi, 1.0f);
  EXPECT_LT(lo, 0.5f);
  EXPECT_GT(lo, 0.0f);
  for (float w : h.weights) ASSERT_EQ(w, 1.0f);
}

TEST(MuscleAreas, SpannedBodiesFollowTheTree) {
  const auto& f = gait2392();
  const auto span = spanned_bodies(f.model, f.model.muscles[static_cast<std::size_t>(f.model.muscle_index("grac_r"))]);
  std::vector<std::string> names;
  for (int b : span) names.push_back(f.model.bodies[b].name);
  EXPECT_NE(std::find(names.begin(), names.end(), "pelvis"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "femur_r"), names.end());  // between pelvis and tibia
  EXPECT_NE(std::find(names.begin(), names.end(), "tibia_r"), names.end());
  EXPECT_EQ(std::find(names.begin(), names.end(), "femur_l"), names.end());
}

}  // namespace
}  // namespace osimskin::muscle
