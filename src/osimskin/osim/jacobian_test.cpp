// Analytic point Jacobians against central finite differences of forward kinematics, at random
// poses, on models that exercise every case: gait2392 (knee rotation and spline translations
// driven by one coordinate), Rajagopal 2016 (coupler constraints, the patella driven by a
// coupled coordinate) and the Hamner running model (37 coordinates, arms).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "osimskin/osim/jacobian.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"
#include "support/test_data.hpp"

namespace osimskin::osim {
namespace {

// A random pose: every coordinate uniform in its range (ranges wider than a turn are cut to
// +-pi or +-1 m), couplers applied.
Eigen::VectorXd random_pose(const Model& model, std::mt19937& rng) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(model.dof()));
  for (std::size_t c = 0; c < model.dof(); ++c) {
    const auto& coord = model.coordinates[c];
    const double span = coord.motion_type == MotionType::rotational ? 3.14159 : 1.0;
    const double lo = std::max(coord.range_min, -span), hi = std::min(coord.range_max, span);
    std::uniform_real_distribution<double> u(std::min(lo, hi), std::max(lo, hi));
    q[static_cast<Eigen::Index>(c)] = u(rng);
  }
  apply_couplers(model, q);
  return q;
}

// The points whose Jacobians are checked: every marker, and every body's origin and mass centre.
struct TestPoint {
  int body;
  Eigen::Vector3d in_body;
};

std::vector<TestPoint> test_points(const Model& model) {
  std::vector<TestPoint> points;
  for (const auto& m : model.markers) points.push_back({m.body, m.location});
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    points.push_back({static_cast<int>(b), Eigen::Vector3d::Zero()});
    points.push_back({static_cast<int>(b), model.bodies[b].mass_center + Eigen::Vector3d(0.01, -0.02, 0.03)});
  }
  return points;
}

// Central differences of the point's ground position with respect to each coordinate. With
// `fold`, the perturbed coordinate's dependents follow through the couplers (and dependent
// coordinates' own columns are zero, since they are not free); otherwise each coordinate is
// perturbed alone.
Eigen::MatrixXd finite_difference(const Model& model, const Eigen::VectorXd& q, const TestPoint& point, bool fold) {
  const double h = 1e-6;
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(3, q.size());
  std::vector<RigidTransform> x(model.bodies.size());
  for (Eigen::Index c = 0; c < q.size(); ++c) {
    if (fold && model.coordinates[static_cast<std::size_t>(c)].coupler >= 0) continue;
    Eigen::Vector3d plus, minus;
    for (const double sign : {1.0, -1.0}) {
      Eigen::VectorXd qp = q;
      qp[c] += sign * h;
      if (fold) apply_couplers(model, qp);
      body_transforms(model, qp.data(), x);
      (sign > 0 ? plus : minus) = x[static_cast<std::size_t>(point.body)].apply(point.in_body);
    }
    j.col(c) = (plus - minus) / (2 * h);
  }
  return j;
}

struct Agreement {
  double worst = 0.0;  // largest |analytic - numeric| over every entry (m/rad or m/m)
  double largest_entry = 0.0;
  std::size_t nonzero_columns = 0;  // summed over points: columns with an entry above 1e-6
};

Agreement compare_at_random_poses(const Model& model, int poses, CouplerMode mode, unsigned seed) {
  std::mt19937 rng(seed);
  const auto points = test_points(model);
  JacobianWorkspace ws(model);
  Eigen::MatrixXd analytic(3, static_cast<Eigen::Index>(model.dof()));
  std::vector<RigidTransform> x(model.bodies.size());
  Agreement a;
  for (int pose = 0; pose < poses; ++pose) {
    const Eigen::VectorXd q = random_pose(model, rng);
    ws.update(q.data(), mode);
    // The workspace's transforms are forward kinematics' transforms.
    body_transforms(model, q.data(), x);
    for (std::size_t b = 0; b < x.size(); ++b) {
      EXPECT_LT((ws.body_transforms()[b].rotation - x[b].rotation).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((ws.body_transforms()[b].translation - x[b].translation).cwiseAbs().maxCoeff(), 1e-12);
    }
    for (const auto& point : points) {
      const Eigen::Vector3d p = ws.body_transforms()[static_cast<std::size_t>(point.body)].apply(point.in_body);
      point_jacobian(ws, point.body, p, analytic);
      const Eigen::MatrixXd numeric = finite_difference(model, q, point, mode == CouplerMode::fold);
      a.worst = std::max(a.worst, (analytic - numeric).cwiseAbs().maxCoeff());
      a.largest_entry = std::max(a.largest_entry, analytic.cwiseAbs().maxCoeff());
      for (Eigen::Index c = 0; c < analytic.cols(); ++c) a.nonzero_columns += analytic.col(c).norm() > 1e-6 ? 1 : 0;
    }
  }
  std::cout << "jacobian worst diff " << a.worst << " largest " << a.largest_entry << "\n";
  return a;
}

// Finite differences with h = 1e-6 are good to about 1e-9 here (truncation h^2 * f''' and
// round-off 1e-16 / h); the analytic Jacobian must agree to 1e-7 in every entry.
constexpr double kTolerance = 1e-7;

TEST(Jacobian, Gait2392KneeSplinesMatchFiniteDifferences) {
  const Model model = read_model(test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim"));
  // The knee coordinate drives a rotation and spline translations of one joint.
  const auto& knee = model.joints[static_cast<std::size_t>(model.joint_index("knee_r"))];
  int knee_axes = 0;
  bool spline_translation = false;
  for (const auto& a : knee.rotations) knee_axes += a.coordinate == model.coordinate_index("knee_angle_r");
  for (const auto& a : knee.translations) {
    if (a.coordinate == model.coordinate_index("knee_angle_r")) {
      ++knee_axes;
      spline_translation |= a.function != nullptr;
    }
  }
  ASSERT_GE(knee_axes, 3);
  ASSERT_TRUE(spline_translation);
  const Agreement a = compare_at_random_poses(model, 20, CouplerMode::fold, 1);
  EXPECT_LT(a.worst, kTolerance);
  EXPECT_GT(a.largest_entry, 0.5);
  EXPECT_GT(a.nonzero_columns, 1000u);
}

TEST(Jacobian, Gait2392TibiaPointMovesWithKneeTranslationsToo) {
  // The knee column of a point at the knee centre is not zero: only the spline translations
  // move it (a rotation-only Jacobian would give zero there).
  const Model model = read_model(test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim"));
  const int tibia = model.body_index("tibia_r");
  const int knee_angle = model.coordinate_index("knee_angle_r");
  Eigen::VectorXd q = default_coordinates(model);
  q[knee_angle] = -1.0;
  const auto& knee = model.joints[static_cast<std::size_t>(model.joint_index("knee_r"))];
  const Eigen::MatrixXd j = point_jacobian(model, q, tibia, knee.child_offset.translation);
  EXPECT_GT(j.col(knee_angle).norm(), 1e-4);
  const TestPoint tp{tibia, knee.child_offset.translation};
  EXPECT_LT((j - finite_difference(model, q, tp, true)).cwiseAbs().maxCoeff(), kTolerance);
}

TEST(Jacobian, Rajagopal2016CouplersFoldIntoTheIndependentCoordinate) {
  const Model model = read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  ASSERT_FALSE(model.couplers.empty());
  const Agreement folded = compare_at_random_poses(model, 10, CouplerMode::fold, 2);
  EXPECT_LT(folded.worst, kTolerance);
  EXPECT_GT(folded.largest_entry, 0.5);
  const Agreement partial = compare_at_random_poses(model, 10, CouplerMode::partial, 3);
  EXPECT_LT(partial.worst, kTolerance);

  // A point on the patella: under fold its dependent coordinate's column is zero and the knee
  // column carries the motion; under partial it is the other way round for the patella joint.
  const int patella = model.body_index("patella_r");
  ASSERT_GE(patella, 0);
  std::mt19937 rng(4);
  const Eigen::VectorXd q = random_pose(model, rng);
  int patella_dependent = -1;
  for (const auto& cc : model.couplers) {
    const auto& pj = model.joints[static_cast<std::size_t>(model.bodies[static_cast<std::size_t>(patella)].joint)];
    for (const auto& a : pj.rotations) {
      if (a.coordinate == cc.dependent) patella_dependent = cc.dependent;
    }
    for (const auto& a : pj.translations) {
      if (a.coordinate == cc.dependent) patella_dependent = cc.dependent;
    }
  }
  ASSERT_GE(patella_dependent, 0) << "the patella joint is driven by a coupled coordinate";
  const Eigen::Vector3d on_patella(0.01, 0.02, 0.0);
  const Eigen::MatrixXd jf = point_jacobian(model, q, patella, on_patella, CouplerMode::fold);
  const Eigen::MatrixXd jp = point_jacobian(model, q, patella, on_patella, CouplerMode::partial);
  EXPECT_EQ(jf.col(patella_dependent).norm(), 0.0);
  EXPECT_GT(jp.col(patella_dependent).norm(), 1e-4);
}

TEST(Jacobian, HamnerRunningModelMatchesFiniteDifferences) {
  const Model model =
      read_model(test::data("opensim-models/Pipelines/Hamner/outputReference/subject02_registered.osim"));
  ASSERT_EQ(model.dof(), 37u);
  const Agreement a = compare_at_random_poses(model, 10, CouplerMode::fold, 5);
  EXPECT_LT(a.worst, kTolerance);
  EXPECT_GT(a.largest_entry, 0.5);
}

TEST(Jacobian, ColumnMapDropsAndMovesColumns) {
  const Model model =
      read_model(test::data("opensim-models/Pipelines/Hamner/outputReference/subject02_registered.osim"));
  std::mt19937 rng(6);
  const Eigen::VectorXd q = random_pose(model, rng);
  JacobianWorkspace ws(model);
  ws.update(q.data());
  const auto& marker = model.markers.back();
  const Eigen::Vector3d p = ws.body_transforms()[static_cast<std::size_t>(marker.body)].apply(marker.location);
  Eigen::MatrixXd full(3, static_cast<Eigen::Index>(model.dof()));
  point_jacobian(ws, marker.body, p, full);
  // Keep every other coordinate, in reverse order.
  std::vector<int> column_of(model.dof(), -1);
  std::vector<int> kept;
  for (std::size_t c = 0; c < model.dof(); c += 2) kept.push_back(static_cast<int>(c));
  for (std::size_t k = 0; k < kept.size(); ++k)
    column_of[static_cast<std::size_t>(kept[k])] = static_cast<int>(kept.size() - 1 - k);
  Eigen::MatrixXd mapped(3, static_cast<Eigen::Index>(kept.size()));
  point_jacobian(ws, marker.body, p, column_of, mapped);
  for (std::size_t k = 0; k < kept.size(); ++k) {
    EXPECT_EQ(mapped.col(static_cast<Eigen::Index>(kept.size() - 1 - k)), full.col(kept[k]));
  }
  EXPECT_GT(full.norm(), 0.1);
}

}  // namespace
}  // namespace osimskin::osim
