// The bone cloud the fit holds under the skin: only bones OpenSim draws.
#include "osimskin/fit/bone_containment.hpp"

#include <gtest/gtest.h>

#include "osimskin/osim/model.hpp"
#include "support/test_data.hpp"

namespace osimskin::fit {
namespace {

// OpenCap's Lai-Arnold model hides its phantom scapula blocks: those bodies give no samples,
// while a body with a visible bone (the right femur) gives its full share.
TEST(BoneCloud, GeometryTheModelHidesGivesNoSamples) {
  const osim::Model model = osim::read_model(
      test::data("field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim"));
  const int phantom_r = model.body_index("scapulaPhantom_r"), phantom_l = model.body_index("scapulaPhantom_l");
  const int femur = model.body_index("femur_r");
  ASSERT_GE(phantom_r, 0);
  ASSERT_GE(phantom_l, 0);
  ASSERT_GE(femur, 0);
  EXPECT_TRUE(load_bone_cloud(model, {phantom_r, phantom_l}, test::data_dir(), 200, 1.0).empty());
  const BoneCloud femur_cloud = load_bone_cloud(model, {femur}, test::data_dir(), 200, 1.0);
  EXPECT_GE(femur_cloud.body.size(), 100u);
  for (int b : femur_cloud.body) EXPECT_EQ(b, femur);
}

}  // namespace
}  // namespace osimskin::fit
