#include "osimskin/fit/pose_match.hpp"

#include <climits>
#include <limits>

namespace osimskin::fit {

osim::PoseSolverOptions fit_pose_solver_options() {
  osim::PoseSolverOptions o;
  o.max_iterations = 200;
  o.max_trials = INT_MAX;
  o.undamped_first = false;
  o.secant = false;
  o.step_tolerance = 0.0;
  o.relative_goal_tolerance = 0.0;
  o.decrease_tolerance = 1e-14;
  o.damping_start = 1e-3;
  o.damping_decrease = 0.3;
  o.damping_min = 1e-9;
  o.damping_increase = 10.0;
  o.damping_max = std::numeric_limits<double>::infinity();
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

Eigen::VectorXd match_pose(const osim::Model& model, const std::vector<osim::PointTarget>& targets,
                           const Eigen::VectorXd& q, const Eigen::VectorXd* prior, double prior_weight) {
  osim::PoseSolver solver(model, fit_pose_solver_options());
  solver.points() = targets;
  if (prior != nullptr && prior_weight > 0.0) {
    for (const int c : solver.free_coordinates()) {
      const auto& coord = model.coordinates[static_cast<std::size_t>(c)];
      if (coord.angular && model.joints[coord.joint].parent_body != 0)
        solver.goals().push_back({c, prior_weight, (*prior)[c]});
    }
  }
  return solver.solve(q).q;
}

}  // namespace osimskin::fit
