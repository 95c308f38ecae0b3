// A motion: generalized coordinates over time for one model, read from a .mot/.sto table.
//
// Columns map to coordinates by name in every style OpenSim writes: `pelvis_tilt`,
// `/jointset/ground_pelvis/pelvis_tilt/value`, 3.x states `pelvis_tilt` (speeds `_u`,
// `/speed` are skipped). Rotational values are converted to radians after deciding whether the
// file is in degrees (decide_angle_units: the header's inDegrees, unless the independent
// rotational coordinates' values prove it wrong, since headers lie; see
// ../shared/data/README.md). As OpenSim converts only coordinates whose MotionType is
// Rotational, a column of a coordinate it calls Coupled is read as written.
//
// As OpenSim's assembly leaves them, the dependent coordinate of every enforced
// CoordinateCouplerConstraint is computed from its function every frame, whatever the file
// holds for it (one warning when the file's column disagrees). Other absent coordinates hold
// their default value.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "osimskin/io/storage.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::osim {

enum class AngleUnits { automatic, degrees, radians };

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Motion {
  std::vector<double> time;
  RowMatrixXd q;               // frames x model.dof(), radians and metres, couplers applied; row i = frame i
  bool in_degrees = true;      // how the file's rotational columns were read
  std::string units_decision;  // why, in words (reported by `info` and `--json`)
  std::vector<int> column_of;  // per coordinate: table column, -1 if absent
  std::vector<std::string> missing_coordinates;  // not in the file and not coupled: default used
  std::vector<std::string> coupled_filled;       // dependent coordinates computed from their couplers
  std::vector<std::string> unmatched_columns;    // columns that name no coordinate
  std::vector<std::string> warnings;

  std::size_t frames() const { return time.size(); }
  const double* frame(std::size_t i) const { return q.data() + i * q.cols(); }
};

// The coordinate a column label names, or -1. Accepts `name`, `/jointset/<joint>/<name>/value`,
// `<name>/value`; returns -2 for speed, acceleration and other non-value columns of a coordinate.
int coordinate_for_label(const Model& model, std::string_view label);

// Builds the motion; InputError if no column names a coordinate of the model.
Motion motion_from_table(const Model& model, const io::Table& table, AngleUnits units = AngleUnits::automatic);

// Reads a .mot/.sto file and maps it (read_storage + motion_from_table).
Motion read_motion(const Model& model, const std::filesystem::path& file, AngleUnits units = AngleUnits::automatic);

// The coordinates at time t into q (model.dof() values): linear between the two frames around t,
// the first or last frame outside the motion's time range. Times must not decrease (a repeated
// time stamp is allowed). No allocation.
void sample_motion(const Motion& motion, double t, std::span<double> q);

// Times from `start` to `end` (inclusive where it falls on the grid) at `fps` frames per second
// of output, advancing the motion `speed` times faster than real time: frame k shows
// start + k * speed / fps. InputError (where "frame rate" or "speed") for non-positive values.
std::vector<double> frame_times(double start, double end, double fps, double speed = 1.0);

struct UnitsDecision {
  bool in_degrees = false;
  std::string reason;  // in words, for `info`, `kinematics` and --json
};

// Whether a table's rotational columns hold degrees: the one decision that `info` and every
// motion reader share. `units` other than automatic is the user's word and stands. Otherwise
// inDegrees=yes stands (a degree file of small angles looks like radians), and so does OpenSim's
// rule that a .mot file with neither a version nor an inDegrees line is in degrees (SIMM's
// motion files); inDegrees=no or no such line stands unless a value of an independent rotational coordinate goes beyond a full
// turn (2 pi + 0.1), which no angle in radians of a joint does; with no inDegrees line and a
// model, also when, read as radians, more of those values leave their coordinate's range than
// read as degrees (and over 1 % do).
// Only columns of coordinate values are evidence. With a model: columns naming an independent
// (not coupled), rotational coordinate that OpenSim converts. Without one (model == nullptr,
// `info` on a table): columns whose label looks like such a coordinate's value (a bare name or
// <path>/<name>/value) and not like a translation (_tx, _ty, _tz), a coupled patella coordinate
// (_beta), a speed (_u, /speed), a muscle state (a `.` or `|` in the label, /forceset/...), a
// force, torque or moment, or a Moco multiplier or slack (lambda_*, gamma_*).
UnitsDecision decide_angle_units(const io::Table& table, const Model* model, AngleUnits units = AngleUnits::automatic);

}  // namespace osimskin::osim
