// Motion-capture marker trajectories in the .trc text format (Motion Analysis; read by
// OpenSim's inverse kinematics and scaling).
//
// Layout, tab-separated:
//   PathFileType  4  (X/Y/Z)  <original file name>
//   DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  OrigNumFrames
//   <the values of those keys, in the same order>
//   Frame#  Time  <marker 1>  <empty>  <empty>  <marker 2> ...
//           X1  Y1  Z1  X2  Y2  Z2 ...
//   <optional empty line>
//   <frame number>  <time in seconds>  x1  y1  z1  x2 ...
// The reader maps header keys to values by name (empty cells on either line are skipped, as
// some exporters pad the values line with them), accepts CR/CRLF endings, trailing tabs, NaN
// in any spelling, e-notation, blank cells and rows that stop early (missing = NaN).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace osimskin::io {

struct MarkerTable {
  std::filesystem::path file;        // where it was read from (names it in errors)
  double data_rate_hz = 0;           // DataRate
  double camera_rate_hz = 0;         // CameraRate; DataRate when the header has none
  std::string units;                 // Units as written ("mm", "m", "MM"...)
  double metres_per_unit = 1;        // 0.001 for mm, 0.01 for cm, 0.1 for dm, 1 for m
  std::vector<std::string> markers;  // names in column order, duplicates kept
  std::vector<double> time;          // seconds, one per frame, non-decreasing
  std::vector<int> frame_numbers;    // the Frame# column, as written
  // frames x 3*markers: marker m's x, y, z in columns 3m, 3m+1, 3m+2, converted to METRES
  // (never in the file's units); NaN where the file has NaN or a blank cell, or where a row
  // stops before that column. Each coordinate is taken on its own: a marker may have x but
  // not y.
  Eigen::MatrixXd xyz;
  std::vector<std::string> warnings;  // e.g. NumFrames or NumMarkers disagree with the data

  std::size_t frames() const { return time.size(); }
  // Marker `marker` at frame `frame`, in metres (NaN components where missing).
  // std::out_of_range for an index past the end.
  Eigen::Vector3d position(std::size_t frame, std::size_t marker) const;
  // Index of the first marker named exactly `name`, -1 if none.
  int marker_index(std::string_view name) const;
};

// Reads a .trc file. InputError (exit 2) naming the file and line and what was expected on a
// header line that is missing or not as above, unknown Units, a DataRate that is not a
// positive number, a frame number that is not a whole number, a time that is not finite or
// goes backwards, a cell that is not a number, or a row with more cells than the markers named.
MarkerTable read_trc(const std::filesystem::path& file);

// The same from text in memory; `name_for_errors` becomes MarkerTable::file.
MarkerTable parse_trc(std::string_view text, const std::filesystem::path& name_for_errors);

}  // namespace osimskin::io
