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
        setup.warnings.push_back(
            fmt::format("{}: marker {} has more than one IKMarkerTask; the first is used", doc.file.string(), name));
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

PoseSolverOptions pose_solver_options(const IKOptions& options) {
  PoseSolverOptions o;
  o.max_iterations = options.max_iterations;
  o.max_trials = 10 * options.max_iterations;
  o.step_tolerance = options.step_tolerance;
  o.relative_goal_tolerance = options.relative_goal_tolerance;
  o.secant = options.secant;
  o.bound_restart = options.bound_restart;
  return o;
}

IKSolver::IKSolver(const Model& model, const io::MarkerTable& trc, const IKSetup& setup, IKOptions options)
    : model_(&model), trc_(&trc), pose_(model, pose_solver_options(options)) {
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
      warnings_.push_back(
          fmt::format("{}: marker {} appears more than once; the first column is used", trc.file.string(), name));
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
      warnings_.push_back(
          fmt::format("marker task {}: neither the model nor {} has this marker (ignored)", name, trc.file.string()));
    }
  }
  if (markers_.empty()) {
    throw InputError(
        trc.file.string(), "",
        fmt::format("no marker of this file is a marker of the model {}{}; IK needs at least one shared marker",
                    model.file.string(), filter ? " with an applied IKMarkerTask" : ""));
  }
  if (markers_.size() < 4) {
    warnings_.push_back(fmt::format("only {} marker(s) to track", markers_.size()));
  }

  // Coupled coordinates are no free variables (the pose solver's free set).
  for (std::size_t c = 0; c < dof; ++c) {
    const Coordinate& coord = model.coordinates[c];
    if (coord.coupler < 0) continue;
    if (coord.locked) {
      warnings_.push_back(fmt::format("coordinate {} is both locked and coupled; it follows its coupler", coord.name));
    }
    if (coord.clamped) {
      warnings_.push_back(
          fmt::format("coordinate {} is coupled; its range is not enforced (only free coordinates' are)", coord.name));
    }
  }

  // Coordinate goals (AssemblySolver::setupGoals): locked coordinates' references are dropped,
  // weight-0 goals do nothing.
  std::unique_ptr<Motion> reference;
  for (const auto& task : setup.coordinate_tasks) {
    if (!task.apply) continue;
    const int c = model.coordinate_index(task.name);
    if (c < 0) {
      throw InputError(
          setup.file.string(), "",
          fmt::format("IKCoordinateTask {}: the model {} has no such coordinate", task.name, model.file.string()));
    }
    const Coordinate& coord = model.coordinates[static_cast<std::size_t>(c)];
    if (coord.locked && coord.coupler < 0) {
      warnings_.push_back(
          fmt::format("coordinate task {}: the coordinate is locked, so the task is ignored", task.name));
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
        throw InputError(
            setup.file.string(), "",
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

  // The pose solver's targets: one point per marker in use (its observation set per frame), one
  // goal per coordinate task (its value set per frame).
  auto& points = pose_.points();
  points.resize(markers_.size());
  for (std::size_t i = 0; i < markers_.size(); ++i) {
    const Marker& mk = model.markers[static_cast<std::size_t>(markers_[i].model_marker)];
    points[i] = {mk.body, mk.location, Eigen::Vector3d::Zero(), markers_[i].weight};
  }
  auto& pose_goals = pose_.goals();
  for (const auto& g : goals_) pose_goals.push_back({g.coordinate, g.weight, g.value});
  solution_.q = default_coordinates(model);
}

std::pair<std::size_t, std::size_t> IKSolver::frame_range(double time_start, double time_end) const {
  const io::MarkerTable& trc = *trc_;
  if (trc.frames() == 0) throw InputError(trc.file.string(), "", "the marker file has no frames");
  if (!(time_start <= time_end)) {
    throw InputError(trc.file.string(), "",
                     fmt::format("the time range {}..{} s ends before it starts", time_start, time_end));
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

void IKSolver::set_frame(std::size_t frame) {
  const io::MarkerTable& trc = *trc_;
  const auto row = static_cast<Eigen::Index>(frame);
  double total_weight = 0.0;
  auto& points = pose_.points();
  for (std::size_t i = 0; i < markers_.size(); ++i) {
    const auto c = static_cast<Eigen::Index>(3 * markers_[i].trc_marker);
    points[i].target = Eigen::Vector3d(trc.xyz(row, c), trc.xyz(row, c + 1), trc.xyz(row, c + 2));
    if (markers_[i].weight > 0.0 && points[i].target.allFinite()) total_weight += markers_[i].weight;
  }
  if (!(total_weight > 0.0)) {
    const int frame_number = frame < trc.frame_numbers.size() ? trc.frame_numbers[frame] : static_cast<int>(frame + 1);
    throw InputError(trc.file.string(), "",
                     fmt::format("frame {} (time {} s): none of the {} markers IK tracks has data there (all NaN, or "
                                 "weight 0); IK needs at least one",
                                 frame_number, trc.time[frame], markers_.size()));
  }
  const double time = trc.time[frame];
  auto& pose_goals = pose_.goals();
  for (std::size_t j = 0; j < goals_.size(); ++j) {
    const IKCoordinateGoal& g = goals_[j];
    pose_goals[j].value = g.reference ? g.reference->value(time) : g.value;
  }
  current_frame_ = frame;
}

void IKSolver::measure(IKFrameResult& out) const {
  const io::MarkerTable& trc = *trc_;
  const auto positions = pose_.positions();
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
    const double e2 = (positions[i] - o).squaredNorm();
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
  set_frame(frame);
  // The curvature estimate is carried over only from the neighbouring frame.
  const bool warm = frame_of_curvature_ != static_cast<std::size_t>(-1) &&
                    (frame == frame_of_curvature_ + 1 || frame == frame_of_curvature_);
  pose_.solve(initial, solution_, warm);
  frame_of_curvature_ = frame;
  out.q = solution_.q;
  measure(out);
  out.goal = solution_.goal;
  out.iterations = solution_.iterations;
  out.converged = solution_.converged;
  out.restarted = solution_.restarted;
}

IKFrameResult IKSolver::evaluate(std::size_t frame, const Eigen::VectorXd& q) {
  check_frame(frame);
  if (static_cast<std::size_t>(q.size()) != model_->dof()) {
    throw std::invalid_argument(
        fmt::format("IKSolver::evaluate: q has {} values, the model {} coordinates", q.size(), model_->dof()));
  }
  set_frame(frame);
  IKFrameResult out;
  out.goal = pose_.evaluate(q);
  out.q = q;
  apply_couplers(*model_, out.q);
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
