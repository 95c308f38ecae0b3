// The pose solver: the generalized coordinates q of an osim::Model that minimise
//
//   goal(q) = sum_i s w_i |p_i(q) - o_i|^2 / 2  +  sum_j w_j (q_j - v_j)^2 / 2
//
// over point targets (a point fixed in a body, p_i(q) in ground, and where it should be, o_i)
// and coordinate goals (coordinate j towards the value v_j), with s = 1 / W, W the sum of w_i
// over the points counted (OpenSim's assembly goal, PoseSolverOptions::normalize_point_weights)
// or s = 1. A point counts when its weight is > 0 and its target finite (a marker missing from a
// frame). Locked coordinates are held at their default value, clamped ones kept inside their
// range (box constraints), coupled ones follow their CoordinateCouplerConstraint and are no
// free variables (their derivatives are folded into the independent coordinate's, jacobian.hpp).
//
// Users: inverse kinematics (ik.hpp: a marker table and a setup give the targets, one frame at a
// time) and the fit's pose matching (fit/pose_match.hpp: joint centres, skin markers and bone
// samples at fixed targets).
//
// The minimiser works on the residual form of the goal with the analytic Jacobian
// (jacobian.hpp): bounded Gauss-Newton steps on the model J^T J + S, where S is a structured
// secant estimate of the residuals' curvature (Dennis, Gay & Welsch's NL2SOL update; real
// marker data leaves residuals of centimetres, where plain Gauss-Newton converges only
// linearly), falling back to plain Gauss-Newton and then Levenberg-Marquardt damping when a step
// does not lower the goal; variables at a bound that the gradient pushes outward are held there
// for the step, and every step is projected into the box. The options select the parts: the fit
// uses damped steps only, each limited in size (see PoseSolverOptions).
//
// A projected method can stop at a corner of the box that an interior-point method (OpenSim's
// IPOPT) steps around: on the Rajagopal walk the default pose's elbow starts at its lower bound
// and the first frame settled with the left arm at two bounds (elbow 0, arm rotation -90 deg),
// a minimum 7.7 mm RMS worse than OpenSim's, which warm starts then carried for 78 frames. So,
// with PoseSolverOptions::bound_restart, a solution that holds any free coordinate at a bound is
// solved once more from there with those coordinates moved to the middle of their ranges, and
// the lower goal is kept.
#pragma once

#include <climits>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "osimskin/osim/jacobian.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::osim {

struct PointTarget {
  int body = 0;                                       // into Model::bodies
  Eigen::Vector3d in_body = Eigen::Vector3d::Zero();  // the point in the body's frame, m
  Eigen::Vector3d target = Eigen::Vector3d::Zero();   // where it should be, ground, m (not finite: not counted)
  double weight = 1.0;                                // >= 0 (0: not counted)
};

struct CoordinateGoal {
  int coordinate = -1;  // into Model::coordinates; a coupled one pulls its independent coordinate
  double weight = 0.0;  // per rad^2 or m^2
  double value = 0.0;   // rad or m
};

// The defaults are inverse kinematics' (ik.hpp). Each option says what it selects; the fit's
// choices are in fit/pose_match.cpp.
struct PoseSolverOptions {
  int max_iterations = 100;
  int max_trials = 1000;  // linear solves in one solve, over all iterations
  // Undamped steps first: the secant-augmented step (when `secant`), then the Gauss-Newton
  // step, and Levenberg-Marquardt damping only when neither lowers the goal. Off: every step is
  // damped (the damping adapts from step to step).
  bool undamped_first = true;
  // Add a structured secant estimate of the residuals' curvature to the Gauss-Newton model
  // (NL2SOL's augmented model), which turns Gauss-Newton's linear convergence on problems with
  // large residuals into nearly superlinear convergence; solve() may carry it to the next solve.
  bool secant = true;
  // Converged when an undamped step would move no free coordinate by more than step_tolerance
  // (rad or m), when an accepted undamped step moved none by more than 10 times it
  // (convergence is superlinear, so the remaining error is far smaller), or when it lowered the
  // goal by no more than relative_goal_tolerance of the goal before it. A damped step is short
  // because of its damping, so these say nothing there.
  double step_tolerance = 1e-9;
  double relative_goal_tolerance = 1e-12;
  // Converged when any accepted step lowers |r|^2 = 2 goal by less than this times
  // max(1, |r|^2 after it). 0: never.
  double decrease_tolerance = 0.0;
  // Levenberg-Marquardt: the damped model's diagonal is H_kk + mu (max(H_kk, f) + shift) + f,
  // f = damping_floor * the largest H_kk. mu starts at damping_start each solve, goes down to
  // max(mu * damping_decrease, damping_min) after an accepted step and up by damping_increase
  // after a refused one; an iteration gives up (a minimum to within round-off) when mu passes
  // damping_max or after damping_tries refused steps.
  double damping_start = 1e-3;
  double damping_decrease = 0.1;
  double damping_min = 1e-8;
  double damping_increase = 10.0;
  double damping_max = 1e12;
  int damping_tries = INT_MAX;
  double damping_floor = 1e-14;
  double damping_shift = 0.0;
  // The linear solve of the (damped) model: Cholesky (LLT) or LDLT with pivoting.
  bool ldlt = false;
  // A step that would turn a rotational coordinate by more than max_rotation_step (rad) or move
  // a translational one by more than max_translation_step (m) is shortened as a whole to the
  // limit, so that the pose moves continuously from where it starts.
  double max_rotation_step = std::numeric_limits<double>::infinity();
  double max_translation_step = std::numeric_limits<double>::infinity();
  // Variables at a bound that the gradient pushes outward are held there for the step (an
  // active set); off, the step is only projected into the box.
  bool hold_at_bounds = true;
  bool normalize_point_weights = true;  // s = 1 / W (see the top of this file); off: s = 1
  // The goal's point positions from osim::body_transforms (the transforms the fit stores as its
  // bind pose) instead of the Jacobian workspace's own (the same transforms composed in another
  // order, equal to round-off, and free with the Jacobian).
  bool tree_kinematics = false;
  // Solve again from mid-range when the solution holds a free coordinate at a bound, keeping the
  // lower goal (see the top of this file).
  bool bound_restart = true;
};

struct PoseSolution {
  Eigen::VectorXd q;   // every coordinate, radians and metres, couplers applied
  double goal = 0.0;   // the goal above at q
  int iterations = 0;  // both solves' when the bound restart ran
  bool converged = false;
  bool restarted = false;  // the bound restart found the lower goal and was kept
};

class PoseSolver {
 public:
  // Keeps a reference to `model`, which must outlive the solver.
  explicit PoseSolver(const Model& model, PoseSolverOptions options = {});

  const Model& model() const { return *model_; }
  const PoseSolverOptions& options() const { return options_; }
  // Coordinate indices of the free variables (not locked, not coupled), and their bounds
  // (the range of a clamped coordinate, else infinite).
  const std::vector<int>& free_coordinates() const { return free_; }
  const Eigen::VectorXd& lower_bounds() const { return lower_; }
  const Eigen::VectorXd& upper_bounds() const { return upper_; }

  // The targets and goals, set or edited between solves. Buffers follow their counts (a solve
  // with the counts of the previous one allocates nothing).
  std::vector<PointTarget>& points() { return points_; }
  const std::vector<PointTarget>& points() const { return points_; }
  std::vector<CoordinateGoal>& goals() { return goals_; }
  const std::vector<CoordinateGoal>& goals() const { return goals_; }

  // Solves from `initial` (every coordinate; locked ones are reset to their default, clamped
  // ones put in range, couplers re-applied). keep_curvature: start from the secant curvature
  // estimate the previous solve ended with (a warm start of a neighbouring problem; the
  // solution is the same to within the step tolerance either way). std::invalid_argument when
  // `initial` is not model.dof() long or a target names a body or coordinate out of range.
  void solve(const Eigen::VectorXd& initial, PoseSolution& out, bool keep_curvature = false);
  PoseSolution solve(const Eigen::VectorXd& initial);

  // The goal at q as is (couplers applied, nothing else changes), without solving.
  double evaluate(const Eigen::VectorXd& q);

  // At the q of the last solve's solution or the last evaluate: each point target's position
  // in ground (m), and W, the sum of the weights of the points counted.
  std::span<const Eigen::Vector3d> positions() const { return positions_; }
  double counted_weight() const { return counted_weight_; }

 private:
  // Checks the targets and sizes the buffers for their counts; computes W.
  void prepare();
  // q_ from the free variables x (couplers applied); the workspace updated there unless the
  // goal uses the tree's transforms.
  void set_free(const Eigen::VectorXd& x);
  // Point positions at q_ and the residual in r_trial_; returns the goal (|r|^2 / 2).
  double residual();
  // J_ at the point residual() last saw.
  void jacobian();
  // One local solve from `initial` (solve without the bound restart).
  void solve_from(const Eigen::VectorXd& initial, PoseSolution& out, bool keep_curvature);

  const Model* model_;
  PoseSolverOptions options_;
  std::vector<PointTarget> points_;
  std::vector<CoordinateGoal> goals_;
  std::vector<int> free_;          // free variable -> coordinate
  std::vector<int> column_of_;     // coordinate -> free variable or -1
  std::vector<char> angular_;      // per free variable: rotational
  Eigen::VectorXd lower_, upper_;  // per free variable

  JacobianWorkspace ws_;
  std::vector<RigidTransform> tree_x_;  // tree_kinematics: X_GB at q_
  Eigen::VectorXd q_;                   // full coordinates being iterated
  Eigen::VectorXd r_, r_trial_;
  Eigen::MatrixXd J_, H_, A_, S_;
  Eigen::VectorXd g_, g_prev_, gy_, ss_, x_, x_trial_, step_, rhs_;
  std::vector<char> fixed_;                 // per free variable: held at its bound this iteration
  std::vector<double> row_scale_;           // per point: sqrt(s w), 0 when not counted
  std::vector<Eigen::Vector3d> positions_;  // per point, ground
  double counted_weight_ = 0.0;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
  // The bound restart's start, result and the curvature estimate to put back when the restart
  // is not kept (so that a solve it does not improve continues exactly as without it).
  Eigen::VectorXd restart_start_;
  PoseSolution restart_result_;
  Eigen::MatrixXd s_before_restart_;
};

}  // namespace osimskin::osim
