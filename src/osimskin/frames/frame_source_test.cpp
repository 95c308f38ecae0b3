// The frame source's time sampler and coordinate rule: one grid for every command, the export's
// end kept exactly, and dependent coordinates from their couplers between rows as at rows.
#include "osimskin/frames/frame_source.hpp"

#include <gtest/gtest.h>

#include "osimskin/osim/model.hpp"
#include "support/test_data.hpp"

namespace osimskin::frames {
namespace {

TEST(SampleTimes, FollowsTheGridAndKeepsTheEndWhenAsked) {
  EXPECT_EQ(sample_times(0.0, 1.0, 4.0), (std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0}));
  EXPECT_EQ(sample_times(0.0, 0.9, 4.0), (std::vector<double>{0.0, 0.25, 0.5, 0.75}));
  EXPECT_EQ(sample_times(0.0, 0.9, 4.0, 1.0, true), (std::vector<double>{0.0, 0.25, 0.5, 0.75, 0.9}));
  // A grid time within a thousandth of a step of the end gives way to the end itself.
  EXPECT_EQ(sample_times(0.0, 0.7502, 4.0, 1.0, true), (std::vector<double>{0.0, 0.25, 0.5, 0.7502}));
  // Twice as fast: every other step of motion time.
  EXPECT_EQ(sample_times(0.0, 1.0, 2.0, 2.0), (std::vector<double>{0.0, 1.0}));
}

TEST(CoordinatesAt, IsTheRowAtItsTimeAndFollowsTheCouplersBetweenRows) {
  const osim::Model model = osim::read_model(
      test::data("field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim"));
  const osim::Motion motion = osim::read_motion(model, test::data("field-models/opencap-processing/walk.mot"));
  ASSERT_FALSE(model.couplers.empty());
  std::vector<double> q(model.dof());
  for (const std::size_t row : {std::size_t{0}, std::size_t{30}, motion.frames() - 1}) {
    coordinates_at(model, motion, motion.time[row], q);
    for (std::size_t c = 0; c < model.dof(); ++c)
      EXPECT_EQ(q[c], motion.frame(row)[c]) << "row " << row << " coordinate " << c;
  }
  const double t = 0.5 * (motion.time[30] + motion.time[31]);
  coordinates_at(model, motion, t, q);
  for (const auto& cc : model.couplers) {
    const auto dep = static_cast<std::size_t>(cc.dependent);
    if (motion.column_of[dep] >= 0 && !cc.enforced) continue;
    EXPECT_DOUBLE_EQ(q[dep], cc.scale_factor * cc.function->value(q[static_cast<std::size_t>(cc.independents[0])]))
        << cc.name;
  }
}

}  // namespace
}  // namespace osimskin::frames
