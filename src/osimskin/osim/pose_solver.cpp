#include "osimskin/osim/pose_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "osimskin/osim/kinematics.hpp"

namespace osimskin::osim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

PoseSolver::PoseSolver(const Model& model, PoseSolverOptions options) : model_(&model), options_(options), ws_(model) {
  const std::size_t dof = model.dof();
  column_of_.assign(dof, -1);
  for (std::size_t c = 0; c < dof; ++c) {
    const Coordinate& coord = model.coordinates[c];
    if (coord.coupler >= 0 || coord.locked) continue;
    column_of_[c] = static_cast<int>(free_.size());
    free_.push_back(static_cast<int>(c));
    angular_.push_back(coord.angular ? 1 : 0);
  }
  const auto n = static_cast<Eigen::Index>(free_.size());
  lower_.resize(n);
  upper_.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Coordinate& coord = model.coordinates[static_cast<std::size_t>(free_[static_cast<std::size_t>(k)])];
    lower_[k] = coord.clamped ? coord.range_min : -kInf;
    upper_[k] = coord.clamped ? coord.range_max : kInf;
  }
  if (options_.tree_kinematics) tree_x_.assign(model.bodies.size(), RigidTransform::identity());
  q_ = default_coordinates(model);
  H_ = Eigen::MatrixXd::Zero(n, n);
  A_ = Eigen::MatrixXd::Zero(n, n);
  g_ = Eigen::VectorXd::Zero(n);
  x_ = Eigen::VectorXd::Zero(n);
  x_trial_ = Eigen::VectorXd::Zero(n);
  step_ = Eigen::VectorXd::Zero(n);
  rhs_ = Eigen::VectorXd::Zero(n);
  g_prev_ = Eigen::VectorXd::Zero(n);
  gy_ = Eigen::VectorXd::Zero(n);
  ss_ = Eigen::VectorXd::Zero(n);
  S_ = Eigen::MatrixXd::Zero(n, n);
  s_before_restart_ = S_;
  restart_start_ = q_;
  restart_result_.q = q_;
  fixed_.assign(static_cast<std::size_t>(n), 0);
  // Sizes the factorizations' storage once.
  if (options_.ldlt) {
    ldlt_.compute(Eigen::MatrixXd::Identity(n, n));
  } else {
    llt_.compute(Eigen::MatrixXd::Identity(n, n));
  }
}

void PoseSolver::prepare() {
  const Model& model = *model_;
  const auto n = static_cast<Eigen::Index>(free_.size());
  const auto rows = static_cast<Eigen::Index>(3 * points_.size() + goals_.size());
  if (J_.rows() != rows || J_.cols() != n) {
    r_ = Eigen::VectorXd::Zero(rows);
    r_trial_ = Eigen::VectorXd::Zero(rows);
    J_ = Eigen::MatrixXd::Zero(rows, n);
  }
  row_scale_.resize(points_.size(), 0.0);
  positions_.resize(points_.size(), Eigen::Vector3d::Zero());
  counted_weight_ = 0.0;
  for (const PointTarget& p : points_) {
    if (p.body < 0 || static_cast<std::size_t>(p.body) >= model.bodies.size()) {
      throw std::invalid_argument(fmt::format("PoseSolver: a point target's body {} is out of range", p.body));
    }
    if (p.weight > 0.0 && p.target.allFinite()) counted_weight_ += p.weight;
  }
  for (const CoordinateGoal& g : goals_) {
    if (g.coordinate < 0 || static_cast<std::size_t>(g.coordinate) >= model.dof()) {
      throw std::invalid_argument(
          fmt::format("PoseSolver: a coordinate goal's coordinate {} is out of range", g.coordinate));
    }
  }
}

double PoseSolver::residual() {
  const Model& model = *model_;
  if (options_.tree_kinematics) body_transforms(model, q_.data(), tree_x_);
  const std::span<const RigidTransform> x_gb =
      options_.tree_kinematics ? std::span<const RigidTransform>(tree_x_) : ws_.body_transforms();
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const PointTarget& p = points_[i];
    positions_[i] = x_gb[static_cast<std::size_t>(p.body)].apply(p.in_body);
    const auto r = static_cast<Eigen::Index>(3 * i);
    if (p.weight > 0.0 && p.target.allFinite()) {
      const double s = options_.normalize_point_weights ? std::sqrt(p.weight / counted_weight_) : std::sqrt(p.weight);
      row_scale_[i] = s;
      r_trial_.segment<3>(r) = s * (positions_[i] - p.target);
    } else {
      row_scale_[i] = 0.0;
      r_trial_.segment<3>(r).setZero();
    }
  }
  const auto base = static_cast<Eigen::Index>(3 * points_.size());
  for (std::size_t j = 0; j < goals_.size(); ++j) {
    const CoordinateGoal& g = goals_[j];
    r_trial_[base + static_cast<Eigen::Index>(j)] = std::sqrt(g.weight) * (q_[g.coordinate] - g.value);
  }
  return 0.5 * r_trial_.squaredNorm();
}

void PoseSolver::jacobian() {
  // With the tree's transforms the workspace has not followed q_ yet; the points' Jacobians are
  // taken where the workspace puts them.
  if (options_.tree_kinematics) ws_.update(q_.data(), CouplerMode::fold);
  const auto x_gb = ws_.body_transforms();
  for (std::size_t i = 0; i < points_.size(); ++i) {
    auto block = J_.middleRows(static_cast<Eigen::Index>(3 * i), 3);
    if (row_scale_[i] == 0.0) {
      block.setZero();
      continue;
    }
    const PointTarget& p = points_[i];
    const Eigen::Vector3d at =
        options_.tree_kinematics ? x_gb[static_cast<std::size_t>(p.body)].apply(p.in_body) : positions_[i];
    point_jacobian(ws_, p.body, at, column_of_, block);
    block *= row_scale_[i];
  }
  const auto base = static_cast<Eigen::Index>(3 * points_.size());
  for (std::size_t j = 0; j < goals_.size(); ++j) {
    const auto row = base + static_cast<Eigen::Index>(j);
    J_.row(row).setZero();
    const CoordinateDependence d = ws_.dependence(goals_[j].coordinate);
    const int col = column_of_[static_cast<std::size_t>(d.independent)];
    if (col >= 0) J_(row, col) = std::sqrt(goals_[j].weight) * d.factor;
  }
}

void PoseSolver::set_free(const Eigen::VectorXd& x) {
  for (std::size_t k = 0; k < free_.size(); ++k) q_[free_[k]] = x[static_cast<Eigen::Index>(k)];
  apply_couplers(*model_, q_);
  if (!options_.tree_kinematics) ws_.update(q_.data(), CouplerMode::fold);
}

PoseSolution PoseSolver::solve(const Eigen::VectorXd& initial) {
  PoseSolution out;
  solve(initial, out);
  return out;
}

void PoseSolver::solve(const Eigen::VectorXd& initial, PoseSolution& out, bool keep_curvature) {
  if (static_cast<std::size_t>(initial.size()) != model_->dof()) {
    throw std::invalid_argument(fmt::format("PoseSolver::solve: initial has {} values, the model {} coordinates",
                                            initial.size(), model_->dof()));
  }
  prepare();
  solve_from(initial, out, keep_curvature);
  out.restarted = false;
  if (!options_.bound_restart) return;
  restart_start_ = out.q;
  bool at_bound = false;
  for (std::size_t k = 0; k < free_.size(); ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    const double v = out.q[free_[k]];
    if (v <= lower_[kk] || v >= upper_[kk]) {  // only finite bounds can be reached
      restart_start_[free_[k]] = 0.5 * (lower_[kk] + upper_[kk]);
      at_bound = true;
    }
  }
  if (!at_bound) return;
  s_before_restart_ = S_;
  solve_from(restart_start_, restart_result_, true);
  const int iterations = out.iterations + restart_result_.iterations;
  // A margin above round-off, so that two starts reaching one minimum do not swap.
  if (restart_result_.goal < out.goal * (1.0 - 1e-9)) {
    std::swap(out, restart_result_);
    out.restarted = true;
  } else {
    S_ = s_before_restart_;
    // Back to the kept solution, for positions().
    q_ = out.q;
    if (!options_.tree_kinematics) ws_.update(q_.data(), CouplerMode::fold);
    residual();
  }
  out.iterations = iterations;
}

void PoseSolver::solve_from(const Eigen::VectorXd& initial, PoseSolution& out, bool keep_curvature) {
  const Model& model = *model_;
  q_ = initial;
  for (std::size_t c = 0; c < model.dof(); ++c) {
    if (model.coordinates[c].locked && model.coordinates[c].coupler < 0) {
      q_[static_cast<Eigen::Index>(c)] = model.coordinates[c].default_value;
    }
  }
  const auto n = static_cast<Eigen::Index>(free_.size());
  for (Eigen::Index k = 0; k < n; ++k) {
    x_[k] = std::clamp(q_[free_[static_cast<std::size_t>(k)]], lower_[k], upper_[k]);
  }
  set_free(x_);
  double goal = residual();
  r_.swap(r_trial_);
  jacobian();
  g_.noalias() = J_.transpose() * r_;
  H_.noalias() = J_.transpose() * J_;
  if (!options_.secant || !keep_curvature) S_.setZero();

  const PoseSolverOptions& o = options_;
  int iterations = 0, trials = 0;
  bool converged = n == 0;
  bool at_x = true;  // whether q_, the workspace and positions_ are those of x_
  double lambda = o.damping_start;
  const bool limit_steps = o.max_rotation_step < kInf || o.max_translation_step < kInf;

  // Tries one step on the model (H + S or H, plus damping mu); on success moves there,
  // relinearises, updates S and returns true. `tiny`: the step was below the tolerance (not
  // taken), or, when taken, lowered the goal by a negligible fraction. `stop`: taken, and it
  // lowered the goal by less than decrease_tolerance says.
  auto attempt = [&](double mu, bool with_s, bool& tiny, bool& stop) {
    ++trials;
    tiny = false;
    stop = false;
    A_ = H_;
    if (with_s) A_ += S_;
    double max_diag = 0.0;
    for (Eigen::Index k = 0; k < n; ++k) max_diag = std::max(max_diag, H_(k, k));
    const double floor = std::max(max_diag, 1e-300) * o.damping_floor;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (fixed_[static_cast<std::size_t>(k)]) {
        A_.row(k).setZero();
        A_.col(k).setZero();
        A_(k, k) = 1.0;
        rhs_[k] = 0.0;
      } else {
        A_(k, k) += mu * (std::max(H_(k, k), floor) + o.damping_shift) + floor;
        rhs_[k] = -g_[k];
      }
    }
    if (o.ldlt) {
      ldlt_.compute(A_);
      if (ldlt_.info() != Eigen::Success) return false;
      step_ = ldlt_.solve(rhs_);
    } else {
      llt_.compute(A_);
      if (llt_.info() != Eigen::Success) return false;
      step_ = llt_.solve(rhs_);
    }
    if (limit_steps) {
      double over = 1.0;
      for (Eigen::Index k = 0; k < n; ++k) {
        over = std::max(over, std::abs(step_[k]) / (angular_[static_cast<std::size_t>(k)] ? o.max_rotation_step
                                                                                          : o.max_translation_step));
      }
      step_ /= over;
    }
    x_trial_ = (x_ + step_).cwiseMax(lower_).cwiseMin(upper_);
    if ((x_trial_ - x_).cwiseAbs().maxCoeff() < o.step_tolerance) {
      tiny = true;
      return false;
    }
    set_free(x_trial_);
    at_x = false;
    const double trial_goal = residual();
    if (!(trial_goal < goal)) return false;
    tiny = goal - trial_goal <= o.relative_goal_tolerance * goal ||
           (x_trial_ - x_).cwiseAbs().maxCoeff() < 10.0 * o.step_tolerance;
    // In |r|^2 = 2 goal, as the tolerance is stated (doubling is exact).
    stop = 2.0 * goal - 2.0 * trial_goal < o.decrease_tolerance * std::max(1.0, 2.0 * trial_goal);
    goal = trial_goal;
    x_.swap(x_trial_);  // x_trial_ now holds the previous point
    r_.swap(r_trial_);
    at_x = true;
    if (o.secant) gy_.noalias() = J_.transpose() * r_;  // old Jacobian, new residual
    g_prev_ = g_;
    jacobian();
    g_.noalias() = J_.transpose() * r_;
    H_.noalias() = J_.transpose() * J_;
    if (o.secant) {
      // Structured secant update of S ~ sum r_i Hess(r_i) (Dennis, Gay & Welsch 1981, NL2SOL):
      // S s should match y# = (J_new - J_old)^T r_new, with y = g_new - g_old.
      step_ = x_ - x_trial_;
      gy_ = g_ - gy_;          // y#
      g_prev_ = g_ - g_prev_;  // y
      const double ys = g_prev_.dot(step_);
      if (ys > 1e-300) {
        ss_.noalias() = S_ * step_;
        const double sss = step_.dot(ss_);
        if (sss != 0.0) {
          const double tau = std::min(1.0, std::abs(step_.dot(gy_)) / std::abs(sss));  // size S down
          S_ *= tau;
          ss_ *= tau;
        }
        rhs_ = gy_ - ss_;  // v = y# - S s
        const double c = rhs_.dot(step_) / (ys * ys);
        for (Eigen::Index j = 0; j < n; ++j) {
          for (Eigen::Index i = 0; i < n; ++i) {
            S_(i, j) += (rhs_[i] * g_prev_[j] + g_prev_[i] * rhs_[j]) / ys - c * g_prev_[i] * g_prev_[j];
          }
        }
      }
    }
    return true;
  };
  auto decrease_damping = [&] { lambda = std::max(lambda * o.damping_decrease, o.damping_min); };

  while (!converged && iterations < o.max_iterations && trials < o.max_trials) {
    ++iterations;
    // Bounds: a variable at a bound whose descent direction points outside stays there.
    bool any_free = false;
    for (Eigen::Index k = 0; k < n; ++k) {
      const bool hold =
          o.hold_at_bounds && ((x_[k] <= lower_[k] && g_[k] > 0.0) || (x_[k] >= upper_[k] && g_[k] < 0.0));
      fixed_[static_cast<std::size_t>(k)] = hold ? 1 : 0;
      if (!hold && g_[k] != 0.0) any_free = true;
    }
    if (!any_free) {
      converged = true;
      break;
    }
    bool tiny = false, stop = false;
    if (o.undamped_first) {
      // 1. The full step of the augmented model (Gauss-Newton plus the secant curvature).
      if (o.secant && attempt(0.0, true, tiny, stop)) {
        if (tiny || stop) converged = true;
        decrease_damping();
        continue;
      }
      if (tiny) {
        converged = true;
        break;
      }
      if (o.secant) S_.setZero();  // the augmented model failed: drop its curvature
      // 2. The Gauss-Newton step.
      if (attempt(0.0, false, tiny, stop)) {
        if (tiny || stop) converged = true;
        decrease_damping();
        continue;
      }
      if (tiny) {
        converged = true;
        break;
      }
    }
    // 3. Levenberg-Marquardt: raise the damping until the goal goes down.
    bool improved = false;
    int tries = 0;
    while (trials < o.max_trials) {
      if (attempt(lambda, false, tiny, stop)) {
        improved = true;
        decrease_damping();
        break;
      }
      lambda *= o.damping_increase;
      if (lambda > o.damping_max || ++tries >= o.damping_tries) break;
    }
    if (!improved) {
      // No step lowers the goal, however short: a minimum to within round-off.
      converged = true;
      break;
    }
    if (stop) converged = true;
  }
  if (!at_x) {
    set_free(x_);
    goal = residual();
    r_.swap(r_trial_);
  }
  out.q = q_;
  out.goal = goal;
  out.iterations = iterations;
  out.converged = converged;
}

double PoseSolver::evaluate(const Eigen::VectorXd& q) {
  if (static_cast<std::size_t>(q.size()) != model_->dof()) {
    throw std::invalid_argument(
        fmt::format("PoseSolver::evaluate: q has {} values, the model {} coordinates", q.size(), model_->dof()));
  }
  prepare();
  q_ = q;
  apply_couplers(*model_, q_);
  if (!options_.tree_kinematics) ws_.update(q_.data(), CouplerMode::fold);
  return residual();
}

}  // namespace osimskin::osim
