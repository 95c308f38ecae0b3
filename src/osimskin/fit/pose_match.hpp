// The fit's pose matching (step 5 of fit.hpp): the model's coordinates that put its joint
// centres, markers and bone samples onto the template's, solved by the pose solver
// (osim/pose_solver.hpp) with the fit's options.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "osimskin/osim/model.hpp"
#include "osimskin/osim/pose_solver.hpp"

namespace osimskin::fit {

// The pose solver's options for the fit: Levenberg-Marquardt steps only (the damping adapts
// from step to step; no secant curvature, no active set, an LDLT solve), each step limited to
// 0.3 rad a rotational coordinate and 0.1 m a translational one, so that the pose moves
// continuously from where it starts and what the targets leave almost free (a straight leg's
// roll about itself) stays near its start instead of jumping to a far, mirrored minimum (the leg
// turned half a turn, the knee bent backwards); the weights as given (no normalisation); the
// goal in the transforms the fit stores (osim::body_transforms); stopped when a step lowers
// |r|^2 by less than 1e-14 of max(1, |r|^2); no bound restart.
osim::PoseSolverOptions fit_pose_solver_options();

// The pose matching |weighted point distances|^2, from q, plus, with prior_weight > 0, a pull
// of each free rotational coordinate below the root joint towards prior (prior_weight per
// rad^2). Returns every coordinate (couplers applied).
Eigen::VectorXd match_pose(const osim::Model& model, const std::vector<osim::PointTarget>& targets,
                           const Eigen::VectorXd& q, const Eigen::VectorXd* prior = nullptr, double prior_weight = 0.0);

}  // namespace osimskin::fit
