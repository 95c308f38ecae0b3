// The joint measures of `osimskin quality` on a synthetic limb: region volumes, the smallest
// cross-section below a joint and the candy-wrapper ratio stay at their rest values when the whole
// body moves rigidly; the enclosing-only rule of the cross-sections.
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/deform/body_regions.hpp"
#include "osimskin/deform/bone_transforms.hpp"
#include "osimskin/deform/dual_quaternion_skinning.hpp"
#include "osimskin/deform/linear_blend_skinning.hpp"
#include "osimskin/deform/quality.hpp"
#include "support/synthetic_body.hpp"

namespace osimskin::deform {
namespace {

constexpr double kPi = std::numbers::pi;

// As cmd_quality.cpp measures a joint: 9 planes over the first 8 cm of the child bone, counting
// only loops around the bone axis.
geometry::CrossSection below_joint(Eigen::Ref<const MatrixX3dR> v, Eigen::Ref<const MatrixX3iR> t,
                                   const Eigen::Vector3d& centre, const Eigen::Vector3d& distal) {
  const Eigen::Vector3d n = (distal - centre).normalized();
  return geometry::min_cross_section(v, t, centre + 0.04 * n, n, 0.04, 9, true);
}

TEST(QualityJointMeasures, RigidMotionOfTheWholeBodyKeepsEveryRegionAndSection) {
  test::TubeChainSpec spec;
  spec.segments = 3;
  spec.ring_vertices = 40;
  const fit::FittedBody tube = test::tube_chain(spec);
  const std::vector<Eigen::Matrix3d> none(3, Eigen::Matrix3d::Identity());
  const std::vector<RigidTransform> rest_x = test::tube_chain_ground_transforms(spec, none);
  // Every body carried by the same rigid motion: M_B = X for all B.
  RigidTransform motion;
  motion.rotation = axis_angle_rotation(Eigen::Vector3d(0.3, -1.0, 0.5).normalized(), 2.1);
  motion.translation = {0.4, 1.1, -0.7};
  std::vector<RigidTransform> x(rest_x.size()), bones(rest_x.size());
  for (std::size_t b = 0; b < x.size(); ++b) x[b] = motion * rest_x[b];
  bone_transforms(x, inverse_bind(tube.bind), bones);
  std::vector<DualQuaternion> dq(bones.size());
  bone_dual_quaternions(bones, dq);
  MatrixX3dR lbs(tube.rest_vertices.rows(), 3), dqs(tube.rest_vertices.rows(), 3);
  linear_blend_skinning(tube, bones, lbs);
  dual_quaternion_skinning(tube, dq, dqs);

  const std::vector<int> regions = triangle_dominant_body(tube);
  const std::vector<double> rest_volumes = geometry::region_volumes(tube.rest_vertices, tube.triangles, regions, 4);
  const std::vector<Eigen::Vector3d> rest_centres = test::tube_chain_joint_centres(spec, rest_x);
  const std::vector<Eigen::Vector3d> centres = test::tube_chain_joint_centres(spec, x);
  ASSERT_EQ(centres.size(), 4u);
  for (const MatrixX3dR* skin : {&lbs, &dqs}) {
    // Tolerance 1e-9 (relative): rounding of the rotated coordinates only.
    const std::vector<double> volumes = geometry::region_volumes(*skin, tube.triangles, regions, 4);
    for (int r = 1; r < 4; ++r) {
      ASSERT_GT(rest_volumes[static_cast<std::size_t>(r)], 0.0);
      EXPECT_NEAR(volumes[static_cast<std::size_t>(r)] / rest_volumes[static_cast<std::size_t>(r)], 1.0, 1e-9) << r;
    }
    for (std::size_t j = 1; j <= 2; ++j) {  // the two interior joints
      const geometry::CrossSection rest =
          below_joint(tube.rest_vertices, tube.triangles, rest_centres[j], rest_centres[j + 1]);
      const geometry::CrossSection posed = below_joint(*skin, tube.triangles, centres[j], centres[j + 1]);
      ASSERT_GT(rest.loop_count, 0);
      ASSERT_GT(posed.loop_count, 0);
      EXPECT_NEAR(posed.area / rest.area, 1.0, 1e-9) << "joint " << j;
    }
    const geometry::CandyWrapper cw =
        geometry::candy_wrapper(tube.rest_vertices, *skin, tube.triangles, rest_centres[1], rest_centres[2], centres[1],
                                centres[2], 9, 0.1, true);
    EXPECT_NEAR(cw.min_ratio, 1.0, 1e-9);
  }
}

TEST(QualityJointMeasures, EnclosingOnlyCountsNoLoopBesideTheAxis) {
  test::TubeChainSpec spec;
  spec.ring_vertices = 40;
  const fit::FittedBody tube = test::tube_chain(spec);
  const double area = 0.5 * 40 * 0.05 * 0.05 * std::sin(2.0 * kPi / 40);
  // The axis point 20 cm beside the tube: by default the nearest loop, the tube's, is taken.
  const Eigen::Vector3d beside(0.2, 0.2, 0.0), x = Eigen::Vector3d::UnitX();
  const geometry::CrossSection nearest =
      geometry::min_cross_section(tube.rest_vertices, tube.triangles, beside, x, 0.02, 3);
  EXPECT_EQ(nearest.loop_count, 1);
  EXPECT_NEAR(nearest.area, area, 1e-12);
  const geometry::CrossSection none =
      geometry::min_cross_section(tube.rest_vertices, tube.triangles, beside, x, 0.02, 3, true);
  EXPECT_EQ(none.loop_count, 0);
  EXPECT_EQ(none.area, 0.0);
  // On the axis the rule changes nothing.
  const geometry::CrossSection on_axis =
      geometry::min_cross_section(tube.rest_vertices, tube.triangles, {0.2, 0, 0}, x, 0.02, 3, true);
  EXPECT_TRUE(on_axis.encloses_axis);
  EXPECT_NEAR(on_axis.area, area, 1e-12);
  const Eigen::Vector3d a(0, 0.2, 0), b(0.6, 0.2, 0);
  EXPECT_NEAR(geometry::candy_wrapper(tube.rest_vertices, tube.rest_vertices, tube.triangles, a, b, a, b, 5).min_ratio,
              1.0, 1e-12);
  EXPECT_TRUE(std::isnan(
      geometry::candy_wrapper(tube.rest_vertices, tube.rest_vertices, tube.triangles, a, b, a, b, 5, 0.1, true)
          .min_ratio));
}

TEST(QualityJointMeasures, EnclosingOnlyStillSeesTheCandyWrapper) {
  // LBS on a 170-degree twist shrinks the ring at the joint to radius * cos(85 deg), still around
  // the axis: the enclosing-only rule keeps it.
  test::TubeChainSpec spec;
  spec.ring_vertices = 48;
  spec.rings_per_segment = 48;
  const fit::FittedBody tube = test::tube_chain(spec);
  const std::vector<Eigen::Matrix3d> joints{Eigen::Matrix3d::Identity(),
                                            axis_angle_rotation(Eigen::Vector3d::UnitX(), kPi * 170.0 / 180.0)};
  std::vector<RigidTransform> bones(3);
  bone_transforms(test::tube_chain_ground_transforms(spec, joints), inverse_bind(tube.bind), bones);
  MatrixX3dR lbs(tube.rest_vertices.rows(), 3);
  linear_blend_skinning(tube, bones, lbs);
  const Eigen::Vector3d a(0, 0, 0), e(0.6, 0, 0);
  const geometry::CandyWrapper cw =
      geometry::candy_wrapper(tube.rest_vertices, lbs, tube.triangles, a, e, a, e, 41, 0.05, true);
  EXPECT_LT(cw.min_ratio, 0.05);
  EXPECT_NEAR(cw.at_fraction, 0.5, 0.05);
}

}  // namespace
}  // namespace osimskin::deform
