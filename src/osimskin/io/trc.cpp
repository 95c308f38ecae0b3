#include "osimskin/io/trc.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/core/input_file.hpp"
#include "osimskin/core/parse.hpp"

namespace osimskin::io {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

bool istarts_with(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

std::string shown(std::string_view token) {
  constexpr std::size_t kMax = 40;
  return token.size() <= kMax ? std::string(token) : std::string(token.substr(0, kMax)) + "...";
}

// Cells of a line: split at every tab when the line has tabs (so an empty cell between two
// tabs is a blank value), else at runs of spaces. Cells are trimmed.
class CellSplitter {
 public:
  explicit CellSplitter(std::string_view line) : line_(line), by_tab_(line.find('\t') != std::string_view::npos) {}

  bool next(std::string_view& cell) {
    if (by_tab_) {
      if (done_) return false;
      const std::size_t tab = line_.find('\t', pos_);
      if (tab == std::string_view::npos) {
        cell = trim(line_.substr(pos_));
        done_ = true;
      } else {
        cell = trim(line_.substr(pos_, tab - pos_));
        pos_ = tab + 1;
      }
      return true;
    }
    while (pos_ < line_.size() && line_[pos_] == ' ') ++pos_;
    if (pos_ >= line_.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < line_.size() && line_[pos_] != ' ') ++pos_;
    cell = trim(line_.substr(start, pos_ - start));
    return true;
  }

 private:
  std::string_view line_;
  bool by_tab_;
  bool done_ = false;
  std::size_t pos_ = 0;
};

// The cells of a header line that are not empty (exporters pad these lines with empty cells).
std::vector<std::string_view> nonempty_cells(std::string_view line) {
  std::vector<std::string_view> cells;
  CellSplitter splitter(trim(line));
  for (std::string_view cell; splitter.next(cell);) {
    if (!cell.empty()) cells.push_back(cell);
  }
  return cells;
}

struct Unit {
  const char* name;
  double metres;
};
constexpr Unit kUnits[] = {
    {"mm", 0.001},
    {"millimeter", 0.001},
    {"millimeters", 0.001},
    {"millimetre", 0.001},
    {"millimetres", 0.001},
    {"cm", 0.01},
    {"centimeter", 0.01},
    {"centimeters", 0.01},
    {"centimetre", 0.01},
    {"centimetres", 0.01},
    {"dm", 0.1},
    {"m", 1.0},
    {"meter", 1.0},
    {"meters", 1.0},
    {"metre", 1.0},
    {"metres", 1.0},
};

std::optional<double> metres_per(std::string_view unit) {
  for (const Unit& u : kUnits) {
    if (iequals(unit, u.name)) return u.metres;
  }
  return std::nullopt;
}

// A count from the header ("  151", "151", "151.0"); nullopt if it is not a whole number >= 0.
std::optional<std::size_t> parse_count(std::string_view text) {
  const auto value = parse_double(text);
  if (!value || !(*value >= 0) || *value > 1e15 || std::floor(*value) != *value) return std::nullopt;
  return static_cast<std::size_t>(*value);
}

double positive_rate(std::string_view key, std::string_view text, const fs::path& file, std::size_t line) {
  const auto rate = parse_double(text);
  if (!rate || !std::isfinite(*rate) || *rate <= 0) {
    throw_at_line(file, line,
                  fmt::format("{} '{}' is not a positive number (expected frames per second)", key, shown(text)));
  }
  return *rate;
}

void warn_about_duplicates(MarkerTable& table) {
  std::vector<std::string_view> sorted(table.markers.begin(), table.markers.end());
  std::sort(sorted.begin(), sorted.end());
  std::string list;
  std::size_t repeated = 0;
  for (std::size_t i = 1; i < sorted.size(); ++i) {
    if (sorted[i] != sorted[i - 1] || (i >= 2 && sorted[i] == sorted[i - 2])) continue;
    if (++repeated > 5) continue;
    if (!list.empty()) list += ", ";
    list += shown(sorted[i]);
  }
  if (repeated == 0) return;
  if (repeated > 5) list += fmt::format(" and {} more", repeated - 5);
  table.warnings.push_back(fmt::format("duplicate marker names: {} (marker_index() finds the first of each)", list));
}

struct Header {
  std::optional<std::size_t> num_frames, num_markers;
  std::size_t values_line = 0;
  std::size_t names_line = 0;
};

// The PathFileType line and the key and value lines.
Header read_rates_and_units(LineCursor& lines, MarkerTable& table) {
  const fs::path& file = table.file;
  Header header;
  std::string_view line;
  const auto next_header_line = [&](const char* expected) {
    if (!lines.next_nonblank(line)) {
      throw_at_line(file, lines.number() + 1,
                    fmt::format("the header ends early: expected {}, found the end of the file", expected));
    }
  };

  next_header_line("the first line 'PathFileType 4 (X/Y/Z) <file>'");
  if (const auto first = nonempty_cells(line); first.empty() || !istarts_with(first.front(), "PathFileType")) {
    throw_at_line(file, lines.number(),
                  fmt::format("expected the first line to start with PathFileType (a .trc marker file), found '{}'",
                              shown(trim(line))));
  }

  next_header_line("the header keys (DataRate CameraRate NumFrames NumMarkers Units ...)");
  const std::size_t keys_line = lines.number();
  const std::vector<std::string_view> keys = nonempty_cells(line);
  if (std::none_of(keys.begin(), keys.end(), [](std::string_view k) { return iequals(k, "DataRate"); })) {
    throw_at_line(file, keys_line,
                  fmt::format("expected the header keys (DataRate CameraRate NumFrames NumMarkers Units ...), "
                              "found '{}'",
                              shown(trim(line))));
  }

  next_header_line("the values of the header keys on the line before");
  header.values_line = lines.number();
  const std::vector<std::string_view> values = nonempty_cells(line);
  if (values.size() != keys.size()) {
    table.warnings.push_back(fmt::format("line {}: {} values for the {} header keys on line {}", header.values_line,
                                         values.size(), keys.size(), keys_line));
  }
  const auto value_of = [&](std::string_view key) -> std::optional<std::string_view> {
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (iequals(keys[i], key)) {
        if (i < values.size()) return values[i];
        throw_at_line(file, header.values_line,
                      fmt::format("no value for the header key {} (expected one value under each key of line {})",
                                  keys[i], keys_line));
      }
    }
    return std::nullopt;
  };

  table.data_rate_hz = positive_rate("DataRate", *value_of("DataRate"), file, header.values_line);
  const auto camera_rate = value_of("CameraRate");
  table.camera_rate_hz =
      camera_rate ? positive_rate("CameraRate", *camera_rate, file, header.values_line) : table.data_rate_hz;

  const auto units = value_of("Units");
  if (!units) throw_at_line(file, keys_line, "no Units key (expected Units among the header keys, e.g. mm or m)");
  table.units = std::string(*units);
  const auto metres = metres_per(*units);
  if (!metres) {
    throw_at_line(file, header.values_line,
                  fmt::format("unknown Units '{}' (expected mm, cm, dm or m)", shown(*units)));
  }
  table.metres_per_unit = *metres;

  const auto read_count = [&](std::string_view key, std::optional<std::size_t>& count) {
    const auto text = value_of(key);
    if (!text) return;
    count = parse_count(*text);
    if (!count) {
      table.warnings.push_back(
          fmt::format("line {}: {} '{}' is not a whole number; ignored", header.values_line, key, shown(*text)));
    }
  };
  read_count("NumFrames", header.num_frames);
  read_count("NumMarkers", header.num_markers);
  return header;
}

// The Frame#/Time/marker-names line and the X1 Y1 Z1 line under it.
void read_marker_names(LineCursor& lines, MarkerTable& table, Header& header) {
  const fs::path& file = table.file;
  std::string_view line;
  if (!lines.next_nonblank(line)) {
    throw_at_line(file, lines.number() + 1,
                  "the header ends early: expected the marker names (Frame#, Time, then one name per marker), "
                  "found the end of the file");
  }
  header.names_line = lines.number();
  CellSplitter splitter(trim(line));
  std::string_view cell;
  if (!splitter.next(cell) || !istarts_with(cell, "Frame")) {
    throw_at_line(file, header.names_line,
                  fmt::format("expected the marker-name line (Frame#, Time, then one name per marker), found '{}'",
                              shown(trim(line))));
  }
  splitter.next(cell);  // Time
  while (splitter.next(cell)) {
    if (!cell.empty()) table.markers.emplace_back(cell);
  }

  // The coordinate line; with no markers there may be none, so look ahead before taking it.
  LineCursor ahead = lines;
  const bool have_line = ahead.next_nonblank(line);
  const std::vector<std::string_view> coordinates = have_line ? nonempty_cells(line) : std::vector<std::string_view>{};
  const bool is_coordinate_line = !coordinates.empty() && lower(coordinates.front().front()) == 'x';
  if (is_coordinate_line) {
    lines = ahead;
    if (coordinates.size() != 3 * table.markers.size()) {
      table.warnings.push_back(fmt::format("line {}: {} coordinate labels for the {} markers named on line {}",
                                           lines.number(), coordinates.size(), table.markers.size(),
                                           header.names_line));
    }
  } else if (!table.markers.empty()) {
    throw_at_line(file, have_line ? ahead.number() : ahead.number() + 1,
                  fmt::format("expected the coordinate line (X1 Y1 Z1 X2 ...) under the marker names of line {}, "
                              "found {}",
                              header.names_line,
                              have_line ? fmt::format("'{}'", shown(trim(line))) : std::string("the end of the file")));
  }
}

// Leading spaces and trailing whitespace off; leading tabs stay, they mark blank cells.
std::string_view strip_row(std::string_view line) {
  while (!line.empty() && (line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
  while (!line.empty() && line.front() == ' ') line.remove_prefix(1);
  return line;
}

}  // namespace

Eigen::Vector3d MarkerTable::position(std::size_t frame, std::size_t marker) const {
  if (frame >= static_cast<std::size_t>(xyz.rows()) || marker >= static_cast<std::size_t>(xyz.cols()) / 3) {
    throw std::out_of_range(fmt::format("MarkerTable::position({}, {}): the table has {} frames and {} markers", frame,
                                        marker, xyz.rows(), xyz.cols() / 3));
  }
  const auto row = static_cast<Eigen::Index>(frame);
  const auto column = static_cast<Eigen::Index>(3 * marker);
  return {xyz(row, column), xyz(row, column + 1), xyz(row, column + 2)};
}

int MarkerTable::marker_index(std::string_view name) const {
  for (std::size_t i = 0; i < markers.size(); ++i) {
    if (markers[i] == name) return static_cast<int>(i);
  }
  return -1;
}

MarkerTable parse_trc(std::string_view text, const fs::path& name_for_errors) {
  MarkerTable table;
  table.file = name_for_errors;
  const fs::path& file = table.file;
  LineCursor lines(text);
  Header header = read_rates_and_units(lines, table);
  read_marker_names(lines, table, header);
  warn_about_duplicates(table);

  const std::size_t markers = table.markers.size();
  const std::size_t width = 3 * markers;
  const std::size_t max_cells = 2 + width;
  const char* const axes = "XYZ";

  // Reserve from the lines left, bounded by the bytes left (a row takes at least four: frame,
  // separator, time, line end; a written value at least two), so odd input cannot make us
  // reserve much more than the text's size. Rows that stop early grow the buffer as needed.
  const std::string_view rest = lines.rest();
  const std::size_t rows_estimate =
      std::min(static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '\n')) + 1, rest.size() / 4 + 1);
  const std::size_t value_cap = rest.size() / 2 + width;
  std::vector<double> xyz;  // row-major while reading
  xyz.reserve(width == 0 ? 0 : (rows_estimate > value_cap / width ? value_cap : rows_estimate * width));
  table.time.reserve(rows_estimate);
  table.frame_numbers.reserve(rows_estimate);

  std::size_t blank_run_start = 0, first_inner_blank = 0;
  std::string_view line;
  while (lines.next(line)) {
    const std::string_view row = strip_row(line);
    if (trim(row).empty()) {
      if (blank_run_start == 0) blank_run_start = lines.number();
      continue;
    }
    if (blank_run_start != 0 && first_inner_blank == 0 && !table.time.empty()) first_inner_blank = blank_run_start;
    blank_run_start = 0;
    const std::size_t n = lines.number();

    CellSplitter cells(row);
    std::string_view cell;
    cells.next(cell);
    const auto frame = parse_double(cell);
    if (!frame || !(std::fabs(*frame) <= std::numeric_limits<int>::max()) || std::floor(*frame) != *frame) {
      throw_at_line(file, n,
                    fmt::format("frame number '{}' is not a whole number (expected Frame#, Time, then "
                                "x y z per marker)",
                                shown(cell)));
    }
    if (!cells.next(cell)) {
      throw_at_line(file, n, "row ends after the frame number (expected Frame#, Time, then x y z per marker)");
    }
    const auto time = parse_double(cell);
    if (!time || !std::isfinite(*time)) {
      throw_at_line(file, n,
                    fmt::format("time '{}' is not a finite number (expected the time in seconds)", shown(cell)));
    }
    if (!table.time.empty() && *time < table.time.back()) {
      throw_at_line(file, n,
                    fmt::format("time {} is before the previous frame's {} (expected times that never decrease)", *time,
                                table.time.back()));
    }
    table.frame_numbers.push_back(static_cast<int>(*frame));
    table.time.push_back(*time);

    const std::size_t row_start = xyz.size();
    for (std::size_t c = 2; cells.next(cell); ++c) {
      if (c >= max_cells) {
        if (cell.empty()) continue;  // padding tabs past the last marker
        throw_at_line(file, n,
                      fmt::format("cell {} ('{}') is past the {} markers named on line {} (expected at most {} cells)",
                                  c + 1, shown(cell), markers, header.names_line, max_cells));
      }
      if (cell.empty()) {
        xyz.push_back(kNaN);
        continue;
      }
      const auto value = parse_double(cell);
      if (!value) {
        const std::size_t k = c - 2;
        throw_at_line(file, n,
                      fmt::format("cell {} ('{}', {} of marker '{}') is not a number", c + 1, shown(cell), axes[k % 3],
                                  shown(table.markers[k / 3])));
      }
      xyz.push_back(*value * table.metres_per_unit);
    }
    // A row that stops early: the markers it leaves out are missing.
    xyz.resize(row_start + width, kNaN);
  }

  const std::size_t frames = table.time.size();
  table.xyz = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      xyz.data(), static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(width));

  if (header.num_frames && *header.num_frames != frames) {
    table.warnings.push_back(fmt::format("line {}: NumFrames says {} but the file has {} frames; using {}",
                                         header.values_line, *header.num_frames, frames, frames));
  }
  if (header.num_markers && *header.num_markers != markers) {
    table.warnings.push_back(fmt::format("line {}: NumMarkers says {} but line {} names {} markers; using {}",
                                         header.values_line, *header.num_markers, header.names_line, markers, markers));
  }
  if (first_inner_blank != 0) {
    table.warnings.push_back(fmt::format("line {}: blank lines between frames were skipped", first_inner_blank));
  }
  return table;
}

MarkerTable read_trc(const fs::path& file) {
  const std::string contents = read_input_file(file, "a .trc marker file");
  return parse_trc(contents, file);
}

}  // namespace osimskin::io
