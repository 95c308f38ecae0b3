#include "osimskin/osim/ik.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <numbers>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/core/progress.hpp"
#include "osimskin/io/xml.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::osim {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Setup file

namespace {

// A file property: empty when absent, empty or "Unassigned"; relative names resolve against
// the setup file's folder (OpenSim runs the tool from there).
fs::path file_property(pugi::xml_node tool, const char* child, const fs::path& folder) {
  const auto text = xml::child_text(tool, child);
  if (!text || text->empty() || *text == "Unassigned") return {};
  std::string name = *text;
  std::replace(name.begin(), name.end(), '\\', '/');  // setups written on Windows
  fs::path p(name);
  if (p.is_relative()) p = folder / p;
  return p.lexically_normal();
}

void read_tasks(const xml::Document& doc, pugi::xml_node task_set, IKSetup& setup) {
  const pugi::xml_node objects = task_set.child("objects");
  std::set<std::string> marker_names, coordinate_names;
  for (pugi::xml_node task = objects.first_child(); task; task = task.next_sibling()) {
    if (task.type() != pugi::node_element) continue;
    const std::string type = task.name();
    const std::string name = xml::name_of(task);
    if (type != "IKMarkerTask" && type != "IKCoordinateTask") {
      xml::fail(doc, task, "expected an <IKMarkerTask> or <IKCoordinateTask>, got <" + type + ">");
    }
    if (name.empty()) xml::fail(doc, task, "the task has no name attribute (the marker or coordinate it is for)");
    const bool apply = xml::child_bool(doc, task, "apply", true);
    const double weight = xml::child_double(doc, task, "weight", 0.0);
    if (!(weight >= 0.0)) xml::fail(doc, task.child("weight"), fmt::format("expected a weight >= 0, got {}", weight));
    if (type == "IKMarkerTask") {
      if (!marker_names.insert(name).second) {
        setup.warnings.push_back(fmt::format("{}: marker {} has more than one IKMarkerTask; the first is used",
                                             doc.file.string(), name));
      }
      setup.marker_tasks.push_back({name, apply, weight});
    } else {
      IKCoordinateTask t;
      t.name = name;
      t.apply = apply;
      t.weight = weight;
      if (const auto vt = xml::child_text(task, "value_type"); vt && !vt->empty()) {
        const std::string v = ascii_lower(*vt);
        if (v == "default_value") {
          t.value_type = IKValueType::default_value;
        } else if (v == "manual_value") {
          t.value_type = IKValueType::manual_value;
        } else if (v == "from_file") {
          t.value_type = IKValueType::from_file;
        } else {
          xml::fail(doc, task.child("value_type"),
                    "expected default_value, manual_value or from_file, got \"" + *vt + "\"");
        }
      }
      t.value = xml::child_double(doc, task, "value", 0.0);
      if (!coordinate_names.insert(name).second) {
        setup.warnings.push_back(fmt::format("{}: coordinate {} has more than one IKCoordinateTask; each is a goal",
                                             doc.file.string(), name));
      }
      setup.coordinate_tasks.push_back(t);
    }
  }
}

}  // namespace

std::map<std::string, double> IKSetup::marker_weights() const {
  std::map<std::string, double> out;
  for (const auto& t : marker_tasks) {
    if (t.apply) out.emplace(t.name, t.weight);
  }
  return out;
}

IKSetup read_ik_setup(const fs::path& file) {
  const auto doc = xml::load(file);
  IKSetup s;
  // As OpenSim's Object(file): the tool is the document's first element, whatever its name.
  const pugi::xml_node tool = xml::root_data_element(*doc, "InverseKinematicsTool", s.warnings);
  s.file = file;
  s.name = xml::name_of(tool);
  const fs::path folder = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  s.model_file = file_property(tool, "model_file", folder);
  s.marker_file = file_property(tool, "marker_file", folder);
  s.coordinate_file = file_property(tool, "coordinate_file", folder);
  s.output_motion_file = file_property(tool, "output_motion_file", folder);
  s.results_directory = file_property(tool, "results_directory", folder);
  if (s.results_directory.empty()) s.results_directory = folder.lexically_normal();
  s.accuracy = xml::child_double(*doc, tool, "accuracy", 1e-5);
  if (!(s.accuracy > 0.0)) xml::fail(*doc, tool.child("accuracy"), "expected an accuracy > 0");
  s.constraint_weight = xml::child_double(*doc, tool, "constraint_weight", s.constraint_weight);
  if (std::isfinite(s.constraint_weight)) {
    s.warnings.push_back(fmt::format(
        "{}: constraint_weight {} is ignored: OpenSim's IK enforces constraints strictly whatever it says, and so does "
        "osimskin",
        file.string(), s.constraint_weight));
  }
  s.report_errors = xml::child_bool(*doc, tool, "report_errors", true);
  if (const pugi::xml_node range = tool.child("time_range")) {
    const auto values = xml::doubles_of(*doc, range);
    if (!values.empty()) {
      if (values.size() != 2) {
        xml::fail(*doc, range, fmt::format("expected two times (start end), got {} numbers", values.size()));
      }
      if (!(values[0] <= values[1])) {
        xml::fail(*doc, range, fmt::format("the start time {} is after the end time {}", values[0], values[1]));
      }
      s.time_start = values[0];
      s.time_end = values[1];
    }
  }
  if (const pugi::xml_node task_set = tool.child("IKTaskSet")) {
    const std::string referenced = task_set.attribute("file").as_string();
    if (!referenced.empty() && referenced != "Unassigned") {
      fs::path other(referenced);
      if (other.is_relative()) other = folder / other;
      const auto tasks_doc = xml::load(other);
      read_tasks(*tasks_doc, xml::root_data_element(*tasks_doc, "IKTaskSet", s.warnings), s);
    } else {
      read_tasks(*doc, task_set, s);
    }
  }
  return s;
}

fs::path ik_marker_errors_file(const IKSetup& setup) {
  const fs::path dir = setup.results_directory.empty() ? fs::path(".") : setup.results_directory;
  return dir / (setup.name + "_ik_marker_errors.sto");
}

// ---------------------------------------------------------------------------------------------
// Solver

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

IKSolver::IKSolver(const Model& model, const io::MarkerTable& trc, const IKSetup& setup, IKOptions options)
    : model_(&model), trc_(&trc), options_(options), ws_(model) {
  const std::size_t dof = model.dof();
  for (const auto& w : setup.warnings) warnings_.push_back(w);

  // Markers in use: the .trc's, in column order, that the model has (and that have an applied
  // task, when the setup has any applied marker task: MarkersReference drops the others).
  const std::map<std::string, double> weights = setup.marker_weights();
  const bool filter = !weights.empty();
  std::set<std::string> in_trc;
  std::vector<std::string> not_in_model;
  for (std::size_t m = 0; m < trc.markers.size(); ++m) {
    const std::string& name = trc.markers[m];
    if (!in_trc.insert(name).second) {
      warnings_.push_back(fmt::format("{}: marker {} appears more than once; the first column is used", trc.file.string(), name));
      continue;
    }
    double weight = 1.0;
    if (filter) {
      const auto it = weights.find(name);
      if (it == weights.end()) continue;
      weight = it->second;
    }
    const int mm = model.marker_index(name);
    if (mm < 0) {
      not_in_model.push_back(name);
      continue;
    }
    markers_.push_back({name, mm, static_cast<int>(m), weight});
  }
  if (!not_in_model.empty()) {
    std::string list;
    for (const auto& n : not_in_model) list += (list.empty() ? "" : ", ") + n;
    warnings_.push_back(fmt::format("{}: the model has no marker {} (ignored)", trc.file.string(), list));
  }
  for (const auto& [name, weight] : weights) {
    if (in_trc.count(name)) continue;
    if (model.marker_index(name) >= 0) {
      warnings_.push_back(fmt::format("marker task {}: the model has this marker but {} has no data for it (ignored)",
                                      name, trc.file.string()));
    } else {
      warnings_.push_back(fmt::format("marker task {}: neither the model nor {} has this marker (ignored)", name,
                                      trc.file.string()));
    }
  }
  if (markers_.empty()) {
    throw InputError(trc.file.string(), "",
                     fmt::format("no marker of this file is a marker of the model {}{}; IK needs at least one shared marker",
                                 model.file.string(), filter ? " with an applied IKMarkerTask" : ""));
  }
  if (markers_.size() < 4) {
    warnings_.push_back(fmt::format("only {} marker(s) to track", markers_.size()));
  }

  // Free variables: coordinates that are neither locked nor coupled.
  defaults_ = default_coordinates(model);
  column_of_.assign(dof, -1);
  for (std::size_t c = 0; c < dof; ++c) {
    const Coordinate& coord = model.coordinates[c];
    if (coord.coupler >= 0) {
      if (coord.locked) {
        warnings_.push_back(fmt::format("coordinate {} is both locked and coupled; it follows its coupler", coord.name));
      }
      if (coord.clamped) {
        warnings_.push_back(fmt::format("coordinate {} is coupled; its range is not enforced (only free coordinates' are)",
                                        coord.name));
      }
      continue;
    }
    if (coord.locked) continue;
    column_of_[c] = static_cast<int>(free_.size());
    free_.push_back(static_cast<int>(c));
  }
  const auto n = static_cast<Eigen::Index>(free_.size());
  lower_.resize(n);
  upper_.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Coordinate& coord = model.coordinates[static_cast<std::size_t>(free_[static_cast<std::size_t>(k)])];
    lower_[k] = coord.clamped ? coord.range_min : -kInf;
    upper_[k] = coord.clamped ? coord.range_max : kInf;
  }

  // Coordinate goals (AssemblySolver::setupGoals): locked coordinates' references are dropped,
  // weight-0 goals do nothing.
  std::unique_ptr<Motion> reference;
  for (const auto& task : setup.coordinate_tasks) {
    if (!task.apply) continue;
    const int c = model.coordinate_index(task.name);
    if (c < 0) {
      throw InputError(setup.file.string(), "",
                       fmt::format("IKCoordinateTask {}: the model {} has no such coordinate", task.name, model.file.string()));
    }
    const Coordinate& coord = model.coordinates[static_cast<std::size_t>(c)];
    if (coord.locked && coord.coupler < 0) {
      warnings_.push_back(fmt::format("coordinate task {}: the coordinate is locked, so the task is ignored", task.name));
      continue;
    }
    if (task.weight == 0.0) continue;
    IKCoordinateGoal goal;
    goal.coordinate = c;
    goal.weight = task.weight;
    goal.value_type = task.value_type;
    if (task.value_type == IKValueType::default_value) {
      goal.value = coord.default_value;
    } else if (task.value_type == IKValueType::manual_value) {
      goal.value = task.value;
    } else {
      if (setup.coordinate_file.empty()) {
        throw InputError(setup.file.string(), "",
                         fmt::format("IKCoordinateTask {} takes its value from_file, but the setup names no coordinate_file",
                                     task.name));
      }
      if (!reference) reference = std::make_unique<Motion>(read_motion(model, setup.coordinate_file));
      const int column = reference->column_of[static_cast<std::size_t>(c)];
      if (column < 0 && coord.coupler < 0) {
        throw InputError(setup.coordinate_file.string(), "",
                         fmt::format("no column for coordinate {} (IKCoordinateTask {} takes its value from_file)",
                                     task.name, task.name));
      }
      std::vector<double> values(reference->frames());
      for (std::size_t f = 0; f < values.size(); ++f) values[f] = reference->q(static_cast<Eigen::Index>(f), c);
      try {
        // OpenSim: GCVSplineSet(5, coordinates): quintic (half order 3) with error variance 0.
        goal.reference = std::make_shared<GCVSpline>(3, 0.0, reference->time, std::move(values));
      } catch (const std::invalid_argument& e) {
        throw InputError(setup.coordinate_file.string(), "",
                         fmt::format("cannot fit the spline OpenSim uses for coordinate {}: {}", task.name, e.what()));
      }
    }
    goals_.push_back(std::move(goal));
  }

  // Buffers for the hot path.
  const auto rows = static_cast<Eigen::Index>(3 * markers_.size() + goals_.size());
  q_ = defaults_;
  r_ = Eigen::VectorXd::Zero(rows);
  r_trial_ = Eigen::VectorXd::Zero(rows);
  J_ = Eigen::MatrixXd::Zero(rows, n);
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
  row_scale_.assign(markers_.size(), 0.0);
  positions_.assign(markers_.size(), Eigen::Vector3d::Zero());
  llt_.compute(Eigen::MatrixXd::Identity(n, n));  // sizes its storage once
}

std::pair<std::size_t, std::size_t> IKSolver::frame_range(double time_start, double time_end) const {
  const io::MarkerTable& trc = *trc_;
  if (trc.frames() == 0) throw InputError(trc.file.string(), "", "the marker file has no frames");
  if (!(time_start <= time_end)) {
    throw InputError(trc.file.string(), "", fmt::format("the time range {}..{} s ends before it starts", time_start, time_end));
  }
  const double first = trc.time.front(), last = trc.time.back();
  const double t0 = std::max(first, time_start), t1 = std::min(last, time_end);
  if (t1 < t0) {
    throw InputError(trc.file.string(), "",
                     fmt::format("the time range {}..{} s is outside the marker data ({}..{} s)", time_start, time_end,
                                 first, last));
  }
  // TimeSeriesTable::getNearestRowIndexForTime: a tie goes to the later row.
  auto nearest = [&](double t) {
    const auto it = std::lower_bound(trc.time.begin(), trc.time.end(), t);
    if (it == trc.time.end()) return trc.time.size() - 1;
    if (it == trc.time.begin()) return std::size_t{0};
    const auto i = static_cast<std::size_t>(it - trc.time.begin());
    return (*it - t) <= (t - *std::prev(it)) ? i : i - 1;
  };
  return {nearest(t0), nearest(t1)};
}

void IKSolver::check_frame(std::size_t frame) const {
  if (frame >= trc_->frames()) {
    throw std::out_of_range(fmt::format("IKSolver: frame {} of a marker table with {} frames", frame, trc_->frames()));
  }
}

double IKSolver::residual(std::size_t frame, double time) {
  const io::MarkerTable& trc = *trc_;
  const Model& model = *model_;
  const auto row = static_cast<Eigen::Index>(frame);
  double total_weight = 0.0;
  for (const auto& m : markers_) {
    if (m.weight <= 0.0) continue;
    const auto c = static_cast<Eigen::Index>(3 * m.trc_marker);
    if (std::isfinite(trc.xyz(row, c)) && std::isfinite(trc.xyz(row, c + 1)) && std::isfinite(trc.xyz(row, c + 2))) {
      total_weight += m.weight;
    }
  }
  if (!(total_weight > 0.0)) {
    const int frame_number = frame < trc.frame_numbers.size() ? trc.frame_numbers[frame] : static_cast<int>(frame + 1);
    throw InputError(trc.file.string(), "",
                     fmt::format("frame {} (time {} s): none of the {} markers IK tracks has data there (all NaN, or "
                                 "weight 0); IK needs at least one",
                                 frame_number, trc.time[frame], markers_.size()));
  }
  const auto x_gb = ws_.body_transforms();
  for (std::size_t i = 0; i < markers_.size(); ++i) {
    const IKMarker& m = markers_[i];
    const Marker& mk = model.markers[static_cast<std::size_t>(m.model_marker)];
    positions_[i] = x_gb[static_cast<std::size_t>(mk.body)].apply(mk.location);
    const auto c = static_cast<Eigen::Index>(3 * m.trc_marker);
    const Eigen::Vector3d o(trc.xyz(row, c), trc.xyz(row, c + 1), trc.xyz(row, c + 2));
    const auto r = static_cast<Eigen::Index>(3 * i);
    if (m.weight > 0.0 && o.allFinite()) {
      const double s = std::sqrt(m.weight / total_weight);
      row_scale_[i] = s;
      r_trial_.segment<3>(r) = s * (positions_[i] - o);
    } else {
      row_scale_[i] = 0.0;
      r_trial_.segment<3>(r).setZero();
    }
  }
  const auto base = static_cast<Eigen::Index>(3 * markers_.size());
  for (std::size_t j = 0; j < goals_.size(); ++j) {
    const IKCoordinateGoal& g = goals_[j];
    const double v = g.reference ? g.reference->value(time) : g.value;
    r_trial_[base + static_cast<Eigen::Index>(j)] = std::sqrt(g.weight) * (q_[g.coordinate] - v);
  }
  return 0.5 * r_trial_.squaredNorm();
}

void IKSolver::jacobian() {
  const Model& model = *model_;
  for (std::size_t i = 0; i < markers_.size(); ++i) {
    auto block = J_.middleRows(static_cast<Eigen::Index>(3 * i), 3);
    if (row_scale_[i] == 0.0) {
      block.setZero();
      continue;
    }
    const Marker& mk = model.markers[static_cast<std::size_t>(markers_[i].model_marker)];
    point_jacobian(ws_, mk.body, positions_[i], column_of_, block);
    block *= row_scale_[i];
  }
  const auto base = static_cast<Eigen::Index>(3 * markers_.size());
  for (std::size_t j = 0; j < goals_.size(); ++j) {
    const auto row = base + static_cast<Eigen::Index>(j);
    J_.row(row).setZero();
    const CoordinateDependence d = ws_.dependence(goals_[j].coordinate);
    const int col = column_of_[static_cast<std::size_t>(d.independent)];
    if (col >= 0) J_(row, col) = std::sqrt(goals_[j].weight) * d.factor;
  }
}

void IKSolver::set_free(const Eigen::VectorXd& x) {
  for (std::size_t k = 0; k < free_.size(); ++k) q_[free_[k]] = x[static_cast<Eigen::Index>(k)];
  apply_couplers(*model_, q_);
  ws_.update(q_.data(), CouplerMode::fold);
}

void IKSolver::measure(IKFrameResult& out) const {
  const io::MarkerTable& trc = *trc_;
  out.q = q_;
  out.weighted_squared_error = 0.0;
  out.total_squared_error = 0.0;
  out.max_error = 0.0;
  out.max_marker = -1;
  out.markers_counted = 0;
  double max_squared = 0.0;
  const auto row = static_cast<Eigen::Index>(current_frame_);
  for (std::size_t i = 0; i < markers_.size(); ++i) {
    const auto c = static_cast<Eigen::Index>(3 * markers_[i].trc_marker);
    const Eigen::Vector3d o(trc.xyz(row, c), trc.xyz(row, c + 1), trc.xyz(row, c + 2));
    if (!o.allFinite()) continue;  // Simbody reports a missing observation's error as 0
    const double e2 = (positions_[i] - o).squaredNorm();
    out.total_squared_error += e2;
    if (markers_[i].weight > 0.0) {
      out.weighted_squared_error += markers_[i].weight * e2;
      ++out.markers_counted;
    }
    if (e2 > max_squared) {
      max_squared = e2;
      out.max_marker = static_cast<int>(i);
    }
  }
  out.rms_error = std::sqrt(out.total_squared_error / static_cast<double>(markers_.size()));
  out.max_error = std::sqrt(max_squared);
}

IKFrameResult IKSolver::solve_frame(std::size_t frame, const Eigen::VectorXd& initial) {
  IKFrameResult out;
  solve_frame(frame, initial, out);
  return out;
}

void IKSolver::solve_frame(std::size_t frame, const Eigen::VectorXd& initial, IKFrameResult& out) {
  check_frame(frame);
  if (static_cast<std::size_t>(initial.size()) != model_->dof()) {
    throw std::invalid_argument(fmt::format("IKSolver::solve_frame: initial has {} values, the model {} coordinates",
                                            initial.size(), model_->dof()));
  }
  solve_from(frame, initial, out);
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
  solve_from(frame, restart_start_, restart_result_);
  const int iterations = out.iterations + restart_result_.iterations;
  // A margin above round-off, so that two starts reaching one minimum do not swap.
  if (restart_result_.goal < out.goal * (1.0 - 1e-9)) {
    std::swap(out, restart_result_);
    out.restarted = true;
  } else {
    S_ = s_before_restart_;
  }
  out.iterations = iterations;
}

void IKSolver::solve_from(std::size_t frame, const Eigen::VectorXd& initial, IKFrameResult& out) {
  const Model& model = *model_;
  current_frame_ = frame;
  const double time = trc_->time[frame];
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
  double goal = residual(frame, time);
  r_.swap(r_trial_);
  jacobian();
  g_.noalias() = J_.transpose() * r_;
  H_.noalias() = J_.transpose() * J_;
  if (!options_.secant || frame_index_of_s_ == static_cast<std::size_t>(-1) ||
      (frame != frame_index_of_s_ + 1 && frame != frame_index_of_s_)) {
    S_.setZero();  // the curvature estimate is carried over only from the neighbouring frame
  }

  int iterations = 0, trials = 0;
  bool converged = n == 0;
  bool at_x = true;  // whether ws_, q_ and positions_ are those of x_
  double lambda = 1e-3;
  const int max_trials = 10 * options_.max_iterations;

  // Tries one step on the model (H + S or H, plus damping mu); on success moves there,
  // relinearises, updates S and returns true. `tiny`: the step was below the tolerance (not
  // taken), or, when taken, lowered the goal by a negligible fraction.
  auto attempt = [&](double mu, bool with_s, bool& tiny) {
    ++trials;
    tiny = false;
    A_ = H_;
    if (with_s) A_ += S_;
    double max_diag = 0.0;
    for (Eigen::Index k = 0; k < n; ++k) max_diag = std::max(max_diag, H_(k, k));
    const double floor = std::max(max_diag, 1e-300) * 1e-14;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (fixed_[static_cast<std::size_t>(k)]) {
        A_.row(k).setZero();
        A_.col(k).setZero();
        A_(k, k) = 1.0;
        rhs_[k] = 0.0;
      } else {
        A_(k, k) += mu * std::max(H_(k, k), floor) + floor;
        rhs_[k] = -g_[k];
      }
    }
    llt_.compute(A_);
    if (llt_.info() != Eigen::Success) return false;
    step_ = llt_.solve(rhs_);
    x_trial_ = (x_ + step_).cwiseMax(lower_).cwiseMin(upper_);
    if ((x_trial_ - x_).cwiseAbs().maxCoeff() < options_.step_tolerance) {
      tiny = true;
      return false;
    }
    set_free(x_trial_);
    at_x = false;
    const double trial_goal = residual(frame, time);
    if (!(trial_goal < goal)) return false;
    tiny = goal - trial_goal <= options_.relative_goal_tolerance * goal ||
           (x_trial_ - x_).cwiseAbs().maxCoeff() < 10.0 * options_.step_tolerance;
    goal = trial_goal;
    x_.swap(x_trial_);  // x_trial_ now holds the previous point
    r_.swap(r_trial_);
    at_x = true;
    if (options_.secant) gy_.noalias() = J_.transpose() * r_;  // old Jacobian, new residual
    g_prev_ = g_;
    jacobian();
    g_.noalias() = J_.transpose() * r_;
    H_.noalias() = J_.transpose() * J_;
    if (options_.secant) {
      // Structured secant update of S ~ sum r_i Hess(r_i) (Dennis, Gay & Welsch 1981, NL2SOL):
      // S s should match y# = (J_new - J_old)^T r_new, with y = g_new - g_old.
      step_ = x_ - x_trial_;
      gy_ = g_ - gy_;  // y#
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

  while (!converged && iterations < options_.max_iterations && trials < max_trials) {
    ++iterations;
    // Bounds: a variable at a bound whose descent direction points outside stays there.
    bool any_free = false;
    for (Eigen::Index k = 0; k < n; ++k) {
      const bool hold = (x_[k] <= lower_[k] && g_[k] > 0.0) || (x_[k] >= upper_[k] && g_[k] < 0.0);
      fixed_[static_cast<std::size_t>(k)] = hold ? 1 : 0;
      if (!hold && g_[k] != 0.0) any_free = true;
    }
    if (!any_free) {
      converged = true;
      break;
    }
    bool tiny = false;
    // 1. The full step of the augmented model (Gauss-Newton plus the secant curvature).
    if (options_.secant && attempt(0.0, true, tiny)) {
      if (tiny) converged = true;
      lambda = std::max(lambda * 0.1, 1e-8);
      continue;
    }
    if (tiny) {
      converged = true;
      break;
    }
    if (options_.secant) S_.setZero();  // the augmented model failed: drop its curvature
    // 2. The Gauss-Newton step.
    if (attempt(0.0, false, tiny)) {
      if (tiny) converged = true;
      lambda = std::max(lambda * 0.1, 1e-8);
      continue;
    }
    if (tiny) {
      converged = true;
      break;
    }
    // 3. Levenberg-Marquardt: raise the damping until the goal goes down.
    bool improved = false;
    while (trials < max_trials) {
      bool small = false;
      if (attempt(lambda, false, small)) {
        improved = true;
        lambda = std::max(lambda * 0.1, 1e-8);
        break;
      }
      lambda *= 10.0;
      if (lambda > 1e12) break;
    }
    if (!improved) {
      // No step lowers the goal, however short: a minimum to within round-off.
      converged = true;
      break;
    }
  }
  frame_index_of_s_ = frame;
  if (!at_x) {
    set_free(x_);
    goal = residual(frame, time);
    r_.swap(r_trial_);
  }
  measure(out);
  out.goal = goal;
  out.iterations = iterations;
  out.converged = converged;
}

IKFrameResult IKSolver::evaluate(std::size_t frame, const Eigen::VectorXd& q) {
  check_frame(frame);
  if (static_cast<std::size_t>(q.size()) != model_->dof()) {
    throw std::invalid_argument(fmt::format("IKSolver::evaluate: q has {} values, the model {} coordinates", q.size(),
                                            model_->dof()));
  }
  current_frame_ = frame;
  q_ = q;
  apply_couplers(*model_, q_);
  ws_.update(q_.data(), CouplerMode::fold);
  IKFrameResult out;
  out.goal = residual(frame, trc_->time[frame]);
  measure(out);
  out.converged = true;
  return out;
}

// ---------------------------------------------------------------------------------------------
// Whole runs and their tables

IKRun solve_range(IKSolver& solver, double time_start, double time_end, Progress* progress) {
  const auto [first, last] = solver.frame_range(time_start, time_end);
  IKRun run;
  const std::size_t count = last - first + 1;
  run.frame_index.reserve(count);
  run.time.reserve(count);
  run.frames.resize(count);
  Eigen::VectorXd q = default_coordinates(solver.model());
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t f = first; f <= last; ++f) {
    IKFrameResult& out = run.frames[f - first];
    solver.solve_frame(f, q, out);
    q = out.q;
    run.frame_index.push_back(f);
    run.time.push_back(solver.marker_table().time[f]);
    if (progress) progress->update(f - first + 1);
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

std::vector<int> opensim_coordinate_order(const Model& model) {
  std::vector<int> order;
  std::vector<char> seen(model.dof(), 0);
  std::error_code ec;
  if (!model.file.empty() && fs::is_regular_file(model.file, ec)) {
    try {
      const auto doc = xml::load(model.file);
      // Document order of the <Coordinate> elements: inside the JointSet's joints (4.x) or the
      // joints inside the BodySet's bodies (3.x), which is how OpenSim fills its CoordinateSet.
      struct Walker : pugi::xml_tree_walker {
        const Model* model;
        std::vector<int>* order;
        std::vector<char>* seen;
        bool for_each(pugi::xml_node& node) override {
          if (node.type() == pugi::node_element && std::string_view(node.name()) == "Coordinate") {
            const int c = model->coordinate_index(node.attribute("name").as_string());
            if (c >= 0 && !(*seen)[static_cast<std::size_t>(c)]) {
              (*seen)[static_cast<std::size_t>(c)] = 1;
              order->push_back(c);
            }
          }
          return true;
        }
      } walker;
      walker.model = &model;
      walker.order = &order;
      walker.seen = &seen;
      doc->doc.traverse(walker);
    } catch (const InputError&) {
      order.clear();
    }
  }
  if (order.size() != model.dof()) {
    order.resize(model.dof());
    for (std::size_t c = 0; c < model.dof(); ++c) order[c] = static_cast<int>(c);
  }
  return order;
}

io::Table ik_motion_table(const Model& model, const IKRun& run, const std::vector<int>& order_in) {
  constexpr double kRadToDeg = 180.0 / std::numbers::pi;
  const std::vector<int> order = order_in.empty() ? opensim_coordinate_order(model) : order_in;
  for (const int c : order) {
    if (c < 0 || static_cast<std::size_t>(c) >= model.dof()) {
      throw std::invalid_argument(fmt::format("ik_motion_table: coordinate index {} out of range", c));
    }
  }
  io::Table t;
  t.name = "Coordinates";
  t.header_in_degrees = true;
  for (const int c : order) t.labels.push_back(model.coordinates[static_cast<std::size_t>(c)].name);
  t.time = run.time;
  t.values.resize(static_cast<Eigen::Index>(run.frames.size()), static_cast<Eigen::Index>(order.size()));
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    for (std::size_t k = 0; k < order.size(); ++k) {
      const auto c = static_cast<std::size_t>(order[k]);
      const double v = run.frames[f].q[static_cast<Eigen::Index>(c)];
      t.values(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(k)) =
          model.coordinates[c].motion_type == MotionType::rotational ? v * kRadToDeg : v;
    }
  }
  return t;
}

io::Table ik_errors_table(const IKRun& run) {
  io::Table t;
  t.name = "Model Marker Errors from IK";
  t.header_in_degrees = false;
  t.labels = {"total_squared_error", "marker_error_RMS", "marker_error_max"};
  t.time = run.time;
  t.values.resize(static_cast<Eigen::Index>(run.frames.size()), 3);
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    const auto r = static_cast<Eigen::Index>(f);
    t.values(r, 0) = run.frames[f].total_squared_error;
    t.values(r, 1) = run.frames[f].rms_error;
    t.values(r, 2) = run.frames[f].max_error;
  }
  return t;
}

}  // namespace osimskin::osim
