// OpenSim motion and storage tables (.mot, .sto): read, write, resample by time.
//
// A file is a header ending in a line `endheader`, a line of column labels whose first label
// names the independent column (time, in seconds), then one row per line. The reader accepts
// every header OpenSim and SIMM have written:
//  - version=1 Storage headers (name line, version=1, nRows=, nColumns=, inDegrees=);
//  - version=2/3 STOFileAdapter headers (DataType=, version=, OpenSimVersion=, any key=value);
//  - old SIMM blocks (name, datacolumns, datarows, otherdata, range lines);
//  - key=value lines in any order, no version line, free-text description lines, lines padded
//    with trailing tabs or wrapped in double quotes, leading blank lines, CRLF or CR endings.
// Labels are split as OpenSim splits them: for version 0 and 1 files (OpenSim's Storage) on any
// run of tabs and spaces, so `time<TAB>v1 v2` is three labels; for version 2 and later
// (STOFileAdapter) on tabs alone, empty labels dropped, so labels may hold spaces. When that
// rule does not fit the first row's cell count and the other does, the other is used (with a
// warning). Data cells are split on any run of tabs and spaces.
//
// Values are returned exactly as written: no unit conversion. `header_in_degrees` only reports
// what the header claims, which is often wrong (files that say inDegrees=no yet hold degrees,
// files with no such line), so callers decide the units from what they know of the file.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace osimskin::io {

struct Table {
  std::filesystem::path file;  // where it was read from (names it in errors)
  std::string name;            // the header's first line, else its name= or SIMM `name` entry
  int version = 0;             // version=N; 0 when the header has none
  // Every key=value line in file order, keys and values trimmed but otherwise as written
  // (nRows, DataType, OpenSimVersion, solver results...). SIMM lines (`datacolumns 12`,
  // `range 0 1`) appear as their keyword and the rest of the line. Free text is not kept.
  std::vector<std::pair<std::string, std::string>> header;
  std::optional<bool> header_in_degrees;  // inDegrees=yes/no; nullopt when absent or unreadable
  std::string data_type = "double";       // DataType=, or "double" when absent
  // Column labels after the time column, as written, duplicates kept. For a vector DataType
  // (Vec2..Vec12, UnitVec3, Quaternion, SpatialVec) each cell "x,y,z" becomes one column per
  // component, labelled <label>_1 .. <label>_n in component order (a Quaternion's are w,x,y,z;
  // a SpatialVec's are the angular then the linear vector, as SimTK stores them).
  std::vector<std::string> labels;
  std::vector<double> time;           // seconds, one per row, non-decreasing (equal neighbours allowed)
  Eigen::MatrixXd values;             // rows() x labels.size(), NaN where the file says NaN
  std::vector<std::string> warnings;  // e.g. nRows disagrees with the data, duplicate labels

  std::size_t rows() const { return time.size(); }
  // Index of the first column labelled exactly `label`, -1 if none.
  int column(std::string_view label) const;
};

// Reads a .sto/.mot file. InputError (exit 2) naming the file, the line and what was expected
// when the file cannot be read or is not such a table: no `endheader`, no label line, a row
// with the wrong number of cells, a cell that is not a number, a time that is not finite or
// goes backwards, an unknown DataType.
Table read_storage(const std::filesystem::path& file);

// The same from text in memory; `name_for_errors` becomes Table::file.
Table parse_storage(std::string_view text, const std::filesystem::path& name_for_errors);

// Writes `table` as a version=1 Storage file that OpenSim reads: the name line (the table's
// name, "osimskin" if empty), version=1, nRows, nColumns (counting time), inDegrees=yes|no
// (from header_in_degrees, `no` when unset), endheader, the tab-separated labels after
// `time`, then one tab-separated row per time. Numbers are written in the shortest form that
// reads back to the same double ("NaN", "Inf", "-Inf" for the non-finite). Other header
// entries are not written. The write is atomic (see write_file_atomically).
// std::invalid_argument if the table is inconsistent: values not rows() x labels.size(), a
// label that is empty, has surrounding whitespace or double quotes or holds a tab or line
// break, or times that are not finite and non-decreasing (none of which a table returned by
// read_storage can have).
void write_storage(const std::filesystem::path& file, const Table& table);

// Every column of `table` (whose times must not decrease, as read_storage guarantees)
// linearly interpolated in time at each of `times`, which may be in any order:
// times.size() x labels.size(). Outside [time.front(), time.back()] the first or last row is
// repeated (clamped, not extrapolated); a caller that wants zeros there applies that itself.
// At a time stamp that occurs on several rows the result is the last of them, so the samples
// approach the first of them from the left (a step, continuous from the right). A NaN in
// `times` gives a row of NaN; a NaN in the table spreads only to the intervals it bounds.
// InputError naming the table's file if it has no rows.
Eigen::MatrixXd resample_linear(const Table& table, const std::vector<double>& times);

}  // namespace osimskin::io
