// A motion: generalized coordinates over time for one model, read from a .mot/.sto table.
//
// Columns map to coordinates by name in every style OpenSim writes: `pelvis_tilt`,
// `/jointset/ground_pelvis/pelvis_tilt/value`, 3.x states `pelvis_tilt` (speeds `_u`,
// `/speed` are skipped). Rotational values are converted to radians after deciding whether the
// file is in degrees: from the header (inDegrees), checked against the values, since headers lie
// (see ../shared/data/README.md). Coupled coordinates absent from the file are computed from
// their CoordinateCouplerConstraint; other absent coordinates hold their default value.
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
  RowMatrixXd q;  // frames x model.dof(), radians and metres, couplers applied; row i = frame i
  bool in_degrees = true;          // how the file's rotational columns were read
  std::string units_decision;      // why, in words (reported by `info` and `--json`)
  std::vector<int> column_of;      // per coordinate: table column, -1 if absent
  std::vector<std::string> missing_coordinates;  // not in the file and not coupled: default used
  std::vector<std::string> coupled_filled;       // computed from couplers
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
// start + k * speed / fps. InputError (where "--fps"/"--speed") for non-positive values.
std::vector<double> frame_times(double start, double end, double fps, double speed = 1.0);

// Degrees-or-radians decision alone, for `info` on a table without a model: true if the header
// says inDegrees=yes, or says nothing and the values look like degrees.
bool table_looks_in_degrees(const io::Table& table, std::string* reason);

}  // namespace osimskin::osim
