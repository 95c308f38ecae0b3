// The pose solver on its own: a synthetic pose recovered from point targets on the Rajagopal
// model (its patellae coupled to the knees), with IK's options and with the fit's; coordinate
// goals; bounds; bad targets refused.
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/pose_solver.hpp"
#include "support/test_data.hpp"

namespace osimskin::osim {
namespace {

const Model& rajagopal() {
  static const Model m = read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  return m;
}

// A pose away from the default, inside every range, couplers applied.
Eigen::VectorXd synthetic_pose(const Model& model) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  Eigen::VectorXd q = default_coordinates(model);
  for (std::size_t c = 0; c < model.dof(); ++c) {
    const auto& coord = model.coordinates[c];
    if (coord.locked || coord.coupler >= 0) continue;
    double& v = q[static_cast<Eigen::Index>(c)];
    v += coord.angular ? 3 * noise(rng) : noise(rng);
    v = std::clamp(v, coord.range_min + 0.05, coord.range_max - 0.05);
  }
  q[model.coordinate_index("knee_angle_r")] = 1.0;
  apply_couplers(model, q);
  return q;
}

// Every marker of the model as a point target at its place in pose q.
std::vector<PointTarget> marker_targets(const Model& model, const Eigen::VectorXd& q) {
  const auto x = body_transforms(model, q);
  std::vector<PointTarget> out;
  for (const auto& mk : model.markers) out.push_back({mk.body, mk.location, x[mk.body].apply(mk.location), 1.0});
  return out;
}

PoseSolverOptions fit_like() {
  PoseSolverOptions o;
  o.max_iterations = 200;
  o.undamped_first = false;
  o.secant = false;
  o.decrease_tolerance = 1e-14;
  o.damping_decrease = 0.3;
  o.damping_min = 1e-9;
  o.damping_tries = 12;
  o.damping_floor = 0.0;
  o.damping_shift = 1e-9;
  o.ldlt = true;
  o.max_rotation_step = 0.3;
  o.max_translation_step = 0.1;
  o.hold_at_bounds = false;
  o.normalize_point_weights = false;
  o.tree_kinematics = true;
  o.bound_restart = false;
  return o;
}

TEST(PoseSolver, RecoversASyntheticPoseWithEitherMethod) {
  const Model& model = rajagopal();
  const Eigen::VectorXd truth = synthetic_pose(model);
  Eigen::VectorXd start = truth;
  const PoseSolver free_of(model);
  for (const int c : free_of.free_coordinates()) start[c] += 0.05;
  for (const PoseSolverOptions& options : {PoseSolverOptions{}, fit_like()}) {
    PoseSolver solver(model, options);
    solver.points() = marker_targets(model, truth);
    const PoseSolution s = solver.solve(start);
    EXPECT_TRUE(s.converged || !options.undamped_first);
    // The fit's rule stops once a step gains less than 1e-14 in |r|^2.
    EXPECT_LT(s.goal, options.undamped_first ? 1e-16 : 1e-12);
    EXPECT_NEAR(s.q[model.coordinate_index("knee_angle_r")], 1.0, 1e-5);
    for (const auto& cc : model.couplers) {
      EXPECT_NEAR(s.q[cc.dependent], cc.scale_factor * cc.function->value(s.q[cc.independents[0]]), 1e-14);
    }
    // positions() are the targets' points at the solution.
    const auto x = body_transforms(model, s.q);
    for (std::size_t i = 0; i < solver.points().size(); ++i) {
      const auto& p = solver.points()[i];
      EXPECT_NEAR((solver.positions()[i] - x[p.body].apply(p.in_body)).norm(), 0.0, 1e-12);
    }
  }
}

TEST(PoseSolver, CoordinateGoalsLockedAndClampedCoordinates) {
  Model model = rajagopal();
  const int hip = model.coordinate_index("hip_flexion_r");
  const int knee = model.coordinate_index("knee_angle_l");
  model.coordinates[static_cast<std::size_t>(knee)].locked = true;
  model.coordinates[static_cast<std::size_t>(knee)].default_value = 0.4;
  auto& h = model.coordinates[static_cast<std::size_t>(hip)];
  h.clamped = true;
  h.range_min = -0.1;
  h.range_max = 0.2;
  PoseSolver solver(model);
  EXPECT_EQ(std::count(solver.free_coordinates().begin(), solver.free_coordinates().end(), knee), 0);
  // Only a goal: the hip is pulled to 1 rad but stops at its bound; the locked knee stays.
  solver.goals().push_back({hip, 1.0, 1.0});
  const PoseSolution s = solver.solve(default_coordinates(model));
  EXPECT_TRUE(s.converged);
  EXPECT_EQ(s.q[hip], 0.2);
  EXPECT_EQ(s.q[knee], 0.4);
  EXPECT_NEAR(s.goal, 0.5 * 0.8 * 0.8, 1e-12);
  EXPECT_NEAR(solver.evaluate(s.q), s.goal, 1e-15);
}

TEST(PoseSolver, TargetsOutOfRangeAreRefused) {
  const Model& model = rajagopal();
  PoseSolver solver(model);
  solver.points().push_back(
      {static_cast<int>(model.bodies.size()), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 1.0});
  EXPECT_THROW(solver.solve(default_coordinates(model)), std::invalid_argument);
  solver.points().clear();
  solver.goals().push_back({-1, 1.0, 0.0});
  EXPECT_THROW(solver.solve(default_coordinates(model)), std::invalid_argument);
  EXPECT_THROW(solver.solve(Eigen::VectorXd::Zero(2)), std::invalid_argument);
}

}  // namespace
}  // namespace osimskin::osim
