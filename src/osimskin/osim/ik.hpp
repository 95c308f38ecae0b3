// Inverse kinematics as OpenSim's InverseKinematicsTool defines it: per frame, the generalized
// coordinates that minimise OpenSim's assembly goal
//
//   goal(q) = sum_i w_i |p_i(q) - o_i|^2 / (2 W)  +  sum_j w_j (q_j - v_j)^2 / 2
//
// (SimTK::Assembler with a Markers condition of weight 1 and one QValue condition per
// coordinate task, weighted by the task's weight; W = sum of w_i over the markers counted that
// frame). Markers counted: those named by both the model and the .trc, restricted to the
// applied IKMarkerTasks when the setup has any (all with weight 1 when it has none), with a
// weight > 0 and all three components of the observation finite that frame. Locked coordinates
// are held at their default value, clamped coordinates kept inside their range (box
// constraints), coupled coordinates follow their CoordinateCouplerConstraint (OpenSim's IK
// enforces constraints strictly whatever constraint_weight says) and are no free variables.
//
// The goal is minimised by the pose solver (pose_solver.hpp), one frame at a time: the markers
// become point targets at the frame's observations, the coordinate tasks coordinate goals.
// Frames are warm-started from the previous solution (the first from the model's default pose,
// as OpenSim's assemble() does) and iterated to a far tighter tolerance than OpenSim's accuracy
// (1e-5), so the solver reaches OpenSim's optimum or a lower goal; a frame whose solution holds
// a free coordinate at a bound is solved again from mid-range (IKOptions::bound_restart).
//
// This is OpenSim 4.x's marker selection. OpenSim 3.x also tracked, at weight 1, the .trc
// markers that had no applied task.
//
// Reported errors follow InverseKinematicsTool::run: over the markers in use (model and trc,
// in trc column order, weight-0 markers included), total_squared_error = sum of unweighted
// squared distances of the markers with data, marker_error_RMS = sqrt(total / markers in use)
// (a marker missing that frame adds 0 to the sum but still counts), marker_error_max = the
// largest distance. Metres.
#pragma once

#include <cstddef>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "osimskin/io/storage.hpp"
#include "osimskin/io/trc.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/pose_solver.hpp"

namespace osimskin {
class Progress;
}

namespace osimskin::osim {

struct IKMarkerTask {
  std::string name;
  bool apply = true;
  double weight = 0.0;  // OpenSim's IKTask default
};

enum class IKValueType { default_value, manual_value, from_file };

struct IKCoordinateTask {
  std::string name;
  bool apply = true;
  double weight = 0.0;
  IKValueType value_type = IKValueType::default_value;
  double value = 0.0;  // manual_value, internal units (rad or m) as OpenSim reads it
};

// An OpenSim IK setup (<InverseKinematicsTool>). File names are resolved against the setup
// file's folder, as OpenSim does; empty when absent or "Unassigned".
struct IKSetup {
  std::filesystem::path file;  // the setup file (names it in errors; empty if built in code)
  std::string name;            // the tool's name attribute (OpenSim's trial name)
  std::filesystem::path model_file, marker_file, coordinate_file, output_motion_file, results_directory;
  std::vector<IKMarkerTask> marker_tasks;          // in file order
  std::vector<IKCoordinateTask> coordinate_tasks;  // in file order
  double time_start = -std::numeric_limits<double>::infinity();
  double time_end = std::numeric_limits<double>::infinity();
  // OpenSim's optimizer convergence tolerance. Read and reported, but the solver always
  // converges far tighter (IKOptions), so it does not loosen anything.
  double accuracy = 1e-5;
  double constraint_weight = std::numeric_limits<double>::infinity();
  bool report_errors = true;
  std::vector<std::string> warnings;

  // Weights of the applied marker tasks by name (first task of a name wins, as in OpenSim).
  std::map<std::string, double> marker_weights() const;
};

// Reads an OpenSim Setup_IK.xml (3.x or 4.x; an <IKTaskSet file="..."> is read from that
// file). InputError naming the file and element for malformed numbers or flags, an unknown
// value_type, an unknown task element, a time_range that is not two numbers in order.
IKSetup read_ik_setup(const std::filesystem::path& file);

// The file OpenSim's IK tool writes its marker errors to: results_directory/<name>_ik_marker_errors.sto.
std::filesystem::path ik_marker_errors_file(const IKSetup& setup);

struct IKOptions {
  int max_iterations = 100;
  // Converged when a step would move no free coordinate by more than this (rad or m), when an
  // accepted step moved none by more than 10 times this (convergence is superlinear, so the
  // remaining error is far smaller), or when it lowered the goal by less than
  // relative_goal_tolerance of it.
  double step_tolerance = 1e-9;
  double relative_goal_tolerance = 1e-12;
  // Add a structured secant estimate of the residuals' curvature to the Gauss-Newton model
  // (NL2SOL's augmented model), which turns Gauss-Newton's linear convergence on problems with
  // large residuals into nearly superlinear convergence; carried from frame to frame.
  bool secant = true;
  // Re-solve a frame whose solution holds a free coordinate at a bound from the middle of that
  // coordinate's range, keeping the lower goal (pose_solver.hpp).
  bool bound_restart = true;
};

// The pose solver's options for IK (its defaults, with these).
PoseSolverOptions pose_solver_options(const IKOptions& options);

// One marker in use: a model marker that the .trc also names.
struct IKMarker {
  std::string name;
  int model_marker = -1;  // into Model::markers
  int trc_marker = -1;    // into MarkerTable::markers
  double weight = 1.0;
};

struct IKCoordinateGoal {
  int coordinate = -1;
  double weight = 0.0;
  IKValueType value_type = IKValueType::default_value;
  double value = 0.0;                         // default_value and manual_value
  std::shared_ptr<const Function> reference;  // from_file: q_ref(time)
};

struct IKFrameResult {
  Eigen::VectorXd q;                    // every coordinate, radians and metres, couplers applied
  double goal = 0.0;                    // OpenSim's assembly goal (see the top of this file)
  double weighted_squared_error = 0.0;  // sum w_i |e_i|^2 over the markers counted (m^2)
  double total_squared_error = 0.0;     // OpenSim's total_squared_error (m^2)
  double rms_error = 0.0;               // OpenSim's marker_error_RMS (m)
  double max_error = 0.0;               // OpenSim's marker_error_max (m)
  int max_marker = -1;                  // into IKSolver::markers(); -1 when no marker has data
  int markers_counted = 0;              // markers with data and weight > 0 this frame
  int iterations = 0;                   // both solves' when the frame was restarted
  bool converged = false;
  bool restarted = false;  // the bound restart found the lower goal and was kept
};

class IKSolver {
 public:
  // Matches markers and tasks, reads the setup's coordinate_file when a task needs it, and
  // sizes every buffer. InputError when no marker is shared by the model and the .trc (after
  // the task filter), when a coordinate task names a coordinate the model lacks, or when a
  // from_file task has no coordinate_file or no column in it.
  IKSolver(const Model& model, const io::MarkerTable& markers, const IKSetup& setup, IKOptions options = {});

  const Model& model() const { return *model_; }
  const io::MarkerTable& marker_table() const { return *trc_; }
  const std::vector<IKMarker>& markers() const { return markers_; }
  const std::vector<IKCoordinateGoal>& coordinate_goals() const { return goals_; }
  // Coordinate indices of the free variables (not locked, not coupled).
  const std::vector<int>& free_coordinates() const { return pose_.free_coordinates(); }
  const std::vector<std::string>& warnings() const { return warnings_; }

  // The .trc frames OpenSim's IK tool solves for a time range: the range is cut to the data,
  // then each end goes to the nearest frame. InputError when nothing of the range is inside.
  std::pair<std::size_t, std::size_t> frame_range(double time_start, double time_end) const;

  // Solves one .trc frame from `initial` (every coordinate; locked ones are reset to their
  // default, couplers are re-applied). InputError when no marker counts in that frame (every
  // one missing). The second form reuses out.q's storage. With IKOptions::secant the solver
  // keeps its curvature estimate when the next call is for the same or the following frame
  // (a warm start); the solution is the same to within the step tolerance either way. With
  // IKOptions::bound_restart a solution at a bound is tried again from mid-range (at most one
  // more solve).
  IKFrameResult solve_frame(std::size_t frame, const Eigen::VectorXd& initial);
  void solve_frame(std::size_t frame, const Eigen::VectorXd& initial, IKFrameResult& out);

  // The goal and the reported errors of a given q at a frame, without solving (q as is:
  // couplers are applied, nothing else changes). For comparing other solutions.
  IKFrameResult evaluate(std::size_t frame, const Eigen::VectorXd& q);

 private:
  // The frame's observations and goal values into the pose solver's targets. InputError when
  // no marker counts in the frame.
  void set_frame(std::size_t frame);
  // The reported errors at the pose solver's last solution or evaluation.
  void measure(IKFrameResult& out) const;
  void check_frame(std::size_t frame) const;

  const Model* model_;
  const io::MarkerTable* trc_;
  std::vector<IKMarker> markers_;
  std::vector<IKCoordinateGoal> goals_;
  std::vector<std::string> warnings_;
  PoseSolver pose_;
  PoseSolution solution_;
  std::size_t current_frame_ = 0;
  std::size_t frame_of_curvature_ = static_cast<std::size_t>(-1);  // the frame the last solve was for
};

// A whole time range, warm-started frame to frame.
struct IKRun {
  std::vector<std::size_t> frame_index;  // .trc rows solved
  std::vector<double> time;              // their times (the .trc's, as OpenSim 4.x writes them)
  std::vector<IKFrameResult> frames;
  double seconds = 0.0;  // solving time
};

// Solves frames frame_range(time_start, time_end), the first from the default pose, each next
// one from the previous solution. `progress` may be null.
IKRun solve_range(IKSolver& solver, double time_start, double time_end, Progress* progress = nullptr);

// The order of OpenSim's CoordinateSet for a model read from a file: joints as the file lists
// them (4.x JointSet order; 3.x BodySet order), each joint's coordinates in order. Model stores
// coordinates parents-first instead, so this re-reads model.file for the order of its
// <Coordinate> elements. Model order (0, 1, ...) when the model has no readable file or the file
// does not name every coordinate.
std::vector<int> opensim_coordinate_order(const Model& model);

// OpenSim's IK output: table "Coordinates", one column per model coordinate (labelled with its
// name) in `order` (coordinate indices; empty: opensim_coordinate_order(model)), rotational ones
// in degrees (inDegrees=yes), one row per solved frame. Write it with io::write_storage.
io::Table ik_motion_table(const Model& model, const IKRun& run, const std::vector<int>& order = {});

// OpenSim's _ik_marker_errors.sto: "Model Marker Errors from IK", columns total_squared_error,
// marker_error_RMS, marker_error_max (m^2, m, m).
io::Table ik_errors_table(const IKRun& run);

}  // namespace osimskin::osim
