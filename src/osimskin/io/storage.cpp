#include "osimskin/io/storage.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/input_file.hpp"
#include "osimskin/core/parse.hpp"

namespace osimskin::io {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool is_blank(char c) { return c == ' ' || c == '\t'; }

// Trimmed, and without one pair of surrounding double quotes (some exporters quote every
// header line and label: "nRows=2", "time").
std::string_view unquote(std::string_view s) {
  s = trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = trim(s.substr(1, s.size() - 2));
  return s;
}

// A token for an error message: cut short, so a binary file does not flood the terminal.
std::string shown(std::string_view token) {
  constexpr std::size_t kMax = 40;
  return token.size() <= kMax ? std::string(token) : std::string(token.substr(0, kMax)) + "...";
}

// Moves to the next run of non-blank characters in `line` from `pos`; empty at the end.
std::string_view next_token(std::string_view line, std::size_t& pos) {
  while (pos < line.size() && is_blank(line[pos])) ++pos;
  const std::size_t start = pos;
  while (pos < line.size() && !is_blank(line[pos])) ++pos;
  return line.substr(start, pos - start);
}

std::size_t count_tokens(std::string_view line) {
  std::size_t pos = 0, count = 0;
  while (!next_token(line, pos).empty()) ++count;
  return count;
}

std::optional<long long> parse_integer(std::string_view s) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  long long value = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size()) return std::nullopt;
  return value;
}

std::optional<std::size_t> parse_count(std::string_view s) {
  const auto value = parse_integer(s);
  if (!value || *value < 0) return std::nullopt;
  return static_cast<std::size_t>(*value);
}

// Number of doubles in one cell of a DataType, 0 when the type is unknown. These are the
// types OpenSim's STOFileAdapter writes; components are comma-separated within the cell.
std::size_t components_of(std::string_view data_type) {
  if (iequals(data_type, "double")) return 1;
  if (iequals(data_type, "UnitVec3")) return 3;
  if (iequals(data_type, "Quaternion")) return 4;
  if (iequals(data_type, "SpatialVec")) return 6;
  if (data_type.size() >= 4 && iequals(data_type.substr(0, 3), "Vec")) {
    const auto n = parse_integer(data_type.substr(3));
    if (n && *n >= 2 && *n <= 12 && data_type[3] != '+') return static_cast<std::size_t>(*n);
  }
  return 0;
}

// A header count (nRows=, datarows ...) and the line that gave it, to check against the data.
struct DeclaredCount {
  std::string key;
  char separator = '=';  // '=' for nRows=, ' ' for SIMM's datarows
  std::size_t value = 0;
  std::size_t line = 0;
};

struct HeaderState {
  std::vector<DeclaredCount> row_counts;     // nRows, datarows
  std::vector<DeclaredCount> column_counts;  // nColumns, datacolumns (they count time)
  std::size_t data_type_line = 0;
};

void read_key_value(Table& table, HeaderState& state, std::string_view key, std::string_view value, std::size_t line) {
  table.header.emplace_back(std::string(key), std::string(value));
  const auto warn = [&](std::string_view what) {
    table.warnings.push_back(fmt::format("line {}: {} '{}' is not {}; ignored", line, key, shown(value), what));
  };
  if (iequals(key, "version")) {
    const auto version = parse_integer(value);
    if (version && *version >= 0 && *version <= std::numeric_limits<int>::max()) {
      table.version = static_cast<int>(*version);
    } else {
      warn("a version number");
    }
  } else if (iequals(key, "nRows") || iequals(key, "nColumns")) {
    if (const auto count = parse_count(value)) {
      auto& counts = iequals(key, "nRows") ? state.row_counts : state.column_counts;
      counts.push_back({std::string(key), '=', *count, line});
    } else {
      warn("a count");
    }
  } else if (iequals(key, "inDegrees")) {
    if (iequals(value, "yes") || iequals(value, "true")) {
      table.header_in_degrees = true;
    } else if (iequals(value, "no") || iequals(value, "false")) {
      table.header_in_degrees = false;
    } else {
      warn("yes or no");
    }
  } else if (iequals(key, "DataType")) {
    table.data_type = std::string(value);
    state.data_type_line = line;
  } else if (iequals(key, "name")) {
    if (table.name.empty()) table.name = std::string(value);
  }
}

// An old SIMM header entry ("datacolumns 12", "range 0.0 1.0", "name walk"): true and
// recorded when `content` is one. The value must have the keyword's shape, so free text
// that happens to start with such a word ("range of motion ...") stays free text.
bool read_simm_entry(Table& table, HeaderState& state, std::string_view content, std::size_t line) {
  std::size_t pos = 0;
  const std::string_view keyword = next_token(content, pos);
  const std::string_view value = trim(content.substr(pos));
  if (value.empty()) return false;
  if (keyword == "name") {
    if (table.name.empty()) table.name = std::string(value);
  } else if (keyword == "datacolumns" || keyword == "datarows") {
    const auto count = parse_count(value);
    if (!count) return false;
    auto& counts = keyword == "datarows" ? state.row_counts : state.column_counts;
    counts.push_back({std::string(keyword), ' ', *count, line});
  } else if (keyword == "otherdata") {
    if (!parse_integer(value)) return false;
  } else if (keyword == "range") {
    const auto bounds = parse_doubles(value);
    if (!bounds || bounds->size() != 2) return false;
  } else {
    return false;
  }
  table.header.emplace_back(std::string(keyword), std::string(value));
  return true;
}

// Reads the header through `endheader`.
HeaderState read_header(LineCursor& lines, Table& table) {
  HeaderState state;
  bool first_line = true;
  std::string_view line;
  while (lines.next(line)) {
    const std::string_view content = unquote(line);
    if (content.empty()) continue;  // blank lines, also before the name line
    if (iequals(content, "endheader")) return state;
    const bool is_first = std::exchange(first_line, false);
    if (const std::size_t eq = content.find('='); eq != std::string_view::npos) {
      const std::string_view key = trim(content.substr(0, eq));
      if (!key.empty()) {
        read_key_value(table, state, key, trim(content.substr(eq + 1)), lines.number());
        continue;
      }
    }
    if (read_simm_entry(table, state, content, lines.number())) continue;
    // The Storage format's first line is the table's name; later text lines are description.
    if (is_first) table.name = std::string(content);
  }
  throw_at_line(table.file, std::max<std::size_t>(lines.number(), 1),
                "reached the end of the file without an 'endheader' line (expected an OpenSim "
                ".sto/.mot header ending with a line reading endheader)");
}

// The label line split as OpenSim splits it. Storage, which reads version 0 and 1 files, splits
// on any run of spaces and tabs (strtok with " \t\r\n"); STOFileAdapter, which reads version 2
// and later, splits on tabs alone, trims each label and drops empty ones, so its labels may
// hold spaces. When the rule for the file's version gives a label count that does not fit the
// first row but the other rule does, the other is used, with a warning. Every column must have
// a label; the first is the time column's.
std::vector<std::string_view> split_on_tabs(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t tab = line.find('\t', start);
    const std::string_view cell =
        trim(line.substr(start, tab == std::string_view::npos ? std::string_view::npos : tab - start));
    if (!cell.empty()) cells.push_back(unquote(cell));
    if (tab == std::string_view::npos) break;
    start = tab + 1;
  }
  return cells;
}

std::vector<std::string_view> split_on_blanks(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t pos = 0;
  for (std::string_view token = next_token(line, pos); !token.empty(); token = next_token(line, pos)) {
    cells.push_back(unquote(token));
  }
  return cells;
}

std::vector<std::string_view> split_labels(std::string_view line, Table& table, std::size_t line_number,
                                           std::optional<std::size_t> first_row_cells) {
  line = trim(line);
  const bool adapter = table.version >= 2;
  std::vector<std::string_view> cells = adapter ? split_on_tabs(line) : split_on_blanks(line);
  if (first_row_cells && cells.size() != *first_row_cells) {
    std::vector<std::string_view> other = adapter ? split_on_blanks(line) : split_on_tabs(line);
    if (other.size() == *first_row_cells) {
      table.warnings.push_back(fmt::format(
          "line {}: split on {} the labels do not fit the rows' {} cells, as OpenSim's {} would split them; split on {}",
          line_number, adapter ? "tabs" : "spaces and tabs", *first_row_cells,
          adapter ? "STOFileAdapter (version 2 and later)" : "Storage (version 1 and earlier)",
          adapter ? "spaces and tabs" : "tabs only"));
      cells = std::move(other);
    }
  }
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (cells[i].empty()) {
      throw_at_line(table.file, line_number,
                    fmt::format("column {} of the label line has no label (expected one label per "
                                "column, the first naming time)",
                                i + 1));
    }
  }
  return cells;
}

void warn_about_duplicates(Table& table, const std::vector<std::string_view>& labels) {
  std::vector<std::string_view> sorted(labels.begin(), labels.end());
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::string_view> repeated;
  for (std::size_t i = 1; i < sorted.size(); ++i) {
    if (sorted[i] == sorted[i - 1] && (repeated.empty() || repeated.back() != sorted[i])) repeated.push_back(sorted[i]);
  }
  if (repeated.empty()) return;
  std::string list;
  for (std::size_t i = 0; i < repeated.size() && i < 5; ++i) {
    if (i > 0) list += ", ";
    list += shown(repeated[i]);
  }
  if (repeated.size() > 5) list += fmt::format(" and {} more", repeated.size() - 5);
  table.warnings.push_back(fmt::format("duplicate column labels: {} (column() finds the first of each)", list));
}

[[noreturn]] void throw_bad_cell(const fs::path& file, std::size_t line, std::size_t cell_number, std::string_view cell,
                                 std::string_view label, const std::string& what) {
  throw_at_line(file, line,
                fmt::format("cell {} ('{}', column '{}') {}", cell_number, shown(cell), shown(label), what));
}

double parse_time(std::string_view token, const fs::path& file, std::size_t line, double previous, bool has_previous) {
  const auto time = parse_double(token);
  if (!time)
    throw_at_line(file, line, fmt::format("time '{}' is not a number (expected the time in seconds)", shown(token)));
  if (!std::isfinite(*time)) {
    throw_at_line(file, line, fmt::format("time is '{}' (expected a finite time in seconds)", shown(token)));
  }
  if (has_previous && *time < previous) {
    throw_at_line(
        file, line,
        fmt::format("time {} is before the previous row's {} (expected times that never decrease)", *time, previous));
  }
  return *time;
}

}  // namespace

int Table::column(std::string_view label) const {
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] == label) return static_cast<int>(i);
  }
  return -1;
}

Table parse_storage(std::string_view text, const fs::path& name_for_errors) {
  Table table;
  table.file = name_for_errors;
  const fs::path& file = table.file;
  LineCursor lines(text);
  const HeaderState header = read_header(lines, table);
  const std::size_t endheader_line = lines.number();

  const std::size_t components = components_of(table.data_type);
  if (components == 0) {
    throw_at_line(file, header.data_type_line,
                  fmt::format("unsupported DataType '{}' (expected double, Vec2 to Vec12, UnitVec3, "
                              "Quaternion or SpatialVec)",
                              shown(table.data_type)));
  }

  std::string_view line;
  do {
    if (!lines.next(line)) {
      throw_at_line(file, lines.number() + 1,
                    fmt::format("expected the column labels (time, then one per column) after "
                                "'endheader' on line {}, found the end of the file",
                                endheader_line));
    }
  } while (trim(line).empty());
  const std::size_t label_line = lines.number();
  std::optional<std::size_t> first_row_cells;
  {
    LineCursor peek = lines;
    std::string_view row;
    if (peek.next_nonblank(row)) first_row_cells = count_tokens(trim(row));
  }
  const std::vector<std::string_view> cells = split_labels(line, table, label_line, first_row_cells);
  // A header without a label line: the first row would silently become the labels.
  if (std::all_of(cells.begin(), cells.end(), [](std::string_view cell) { return parse_double(cell).has_value(); })) {
    throw_at_line(file, label_line,
                  "expected the column labels (time, then one per column) after 'endheader', found numbers");
  }
  const std::vector<std::string_view> column_labels(cells.begin() + 1, cells.end());
  warn_about_duplicates(table, column_labels);
  table.labels.reserve(column_labels.size() * components);
  for (const std::string_view label : column_labels) {
    if (components == 1) {
      table.labels.emplace_back(label);
    } else {
      for (std::size_t c = 1; c <= components; ++c) table.labels.push_back(fmt::format("{}_{}", label, c));
    }
  }

  // Reserve from the number of lines left, bounded by the bytes left (every value takes at
  // least two: a digit and a separator), so a lying header cannot make us allocate much.
  const std::size_t width = table.labels.size();
  const std::string_view rest = lines.rest();
  const std::size_t lines_left = static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '\n')) + 1;
  const std::size_t value_cap = rest.size() / 2 + 1;
  std::vector<double> values;  // row-major while reading
  values.reserve(width == 0 ? 0 : std::min(value_cap, lines_left > value_cap / width ? value_cap : lines_left * width));
  table.time.reserve(std::min(lines_left, value_cap));

  const std::size_t cells_per_row = cells.size();
  std::size_t blank_run_start = 0;    // first line of the blank run before the current line
  std::size_t first_inner_blank = 0;  // first blank line with data after it
  while (lines.next(line)) {
    const std::string_view row = trim(line);
    if (row.empty()) {
      if (blank_run_start == 0) blank_run_start = lines.number();
      continue;
    }
    if (blank_run_start != 0 && first_inner_blank == 0 && !table.time.empty()) first_inner_blank = blank_run_start;
    blank_run_start = 0;

    const std::size_t n = lines.number();
    const std::size_t found = count_tokens(row);
    if (found != cells_per_row) {
      throw_at_line(file, n,
                    fmt::format("row has {} cells, expected {} (time and the {} columns labelled on line {})", found,
                                cells_per_row, cells_per_row - 1, label_line));
    }
    std::size_t pos = 0;
    table.time.push_back(
        parse_time(next_token(row, pos), file, n, table.time.empty() ? 0.0 : table.time.back(), !table.time.empty()));
    for (std::size_t c = 1; c < cells_per_row; ++c) {
      const std::string_view cell = next_token(row, pos);
      if (components == 1) {
        const auto value = parse_double(cell);
        if (!value) throw_bad_cell(file, n, c + 1, cell, column_labels[c - 1], "is not a number");
        values.push_back(*value);
        continue;
      }
      std::size_t start = 0;
      for (std::size_t k = 0; k < components; ++k) {
        const std::size_t comma = cell.find(',', start);
        const bool last = k + 1 == components;
        if (last != (comma == std::string_view::npos)) {
          throw_bad_cell(
              file, n, c + 1, cell, column_labels[c - 1],
              fmt::format("does not have {} comma-separated components (DataType {})", components, table.data_type));
        }
        const std::string_view part = cell.substr(start, last ? std::string_view::npos : comma - start);
        const auto value = parse_double(part);
        if (!value) {
          throw_bad_cell(file, n, c + 1, cell, column_labels[c - 1],
                         fmt::format("has a component '{}' that is not a number", shown(part)));
        }
        values.push_back(*value);
        start = comma + 1;
      }
    }
  }

  const std::size_t rows = table.time.size();
  table.values = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values.data(), static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(width));

  for (const auto& declared : header.row_counts) {
    if (declared.value != rows) {
      table.warnings.push_back(fmt::format("line {}: header says {}{}{} but the file has {} data rows; using {}",
                                           declared.line, declared.key, declared.separator, declared.value, rows,
                                           rows));
    }
  }
  for (const auto& declared : header.column_counts) {
    if (declared.value != cells_per_row) {
      table.warnings.push_back(
          fmt::format("line {}: header says {}{}{} but line {} labels {} columns (with time); using {}", declared.line,
                      declared.key, declared.separator, declared.value, label_line, cells_per_row, cells_per_row));
    }
  }
  if (first_inner_blank != 0) {
    table.warnings.push_back(fmt::format("line {}: blank lines between data rows were skipped", first_inner_blank));
  }
  if (rows == 0) table.warnings.push_back("the table has no data rows");
  return table;
}

Table read_storage(const fs::path& file) {
  const std::string contents = read_input_file(file, "an OpenSim .sto/.mot file");
  return parse_storage(contents, file);
}

namespace {

void append_number(fmt::memory_buffer& buffer, double value) {
  if (std::isnan(value)) {
    buffer.append(std::string_view("NaN"));
  } else if (std::isinf(value)) {
    buffer.append(std::string_view(value > 0 ? "Inf" : "-Inf"));
  } else {
    // Shortest text that reads back to the same double: exact round trips, short files.
    fmt::format_to(std::back_inserter(buffer), "{}", value);
  }
}

void check_writable(const Table& table) {
  const auto fail = [&](const std::string& what) {
    throw std::invalid_argument(fmt::format("write_storage({}): {}", table.file.string(), what));
  };
  if (static_cast<std::size_t>(table.values.rows()) != table.rows() ||
      static_cast<std::size_t>(table.values.cols()) != table.labels.size()) {
    fail(fmt::format("values are {} x {}, expected {} rows x {} labels", table.values.rows(), table.values.cols(),
                     table.rows(), table.labels.size()));
  }
  for (const std::string& label : table.labels) {
    if (label.empty() || unquote(label).size() != label.size() || label.find_first_of("\t\r\n") != std::string::npos) {
      fail(fmt::format("label '{}' is empty, has surrounding whitespace or quotes, or holds a tab or line break",
                       label));
    }
  }
  for (std::size_t r = 0; r < table.rows(); ++r) {
    if (!std::isfinite(table.time[r]) || (r > 0 && table.time[r] < table.time[r - 1])) {
      fail(fmt::format("time {} at row {} is not finite or goes backwards", table.time[r], r));
    }
  }
}

// The name line: one line, not mistaken for a key=value entry or the end of the header.
std::string name_line(const std::string& name) {
  std::string line(trim(name));
  for (char& c : line) {
    if (c == '\r' || c == '\n' || c == '\t') c = ' ';
    if (c == '=') c = '-';
  }
  if (line.empty() || iequals(line, "endheader")) line = "osimskin";
  return line;
}

}  // namespace

void write_storage(const fs::path& file, const Table& table) {
  check_writable(table);
  write_file_atomically(file, [&](std::ostream& out) {
    fmt::memory_buffer buffer;
    const auto flush = [&] {
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      buffer.clear();
    };
    fmt::format_to(std::back_inserter(buffer), "{}\nversion=1\nnRows={}\nnColumns={}\ninDegrees={}\nendheader\ntime",
                   name_line(table.name), table.rows(), table.labels.size() + 1,
                   table.header_in_degrees.value_or(false) ? "yes" : "no");
    for (const std::string& label : table.labels) {
      buffer.push_back('\t');
      buffer.append(label);
    }
    buffer.push_back('\n');
    const Eigen::Index columns = table.values.cols();
    for (std::size_t r = 0; r < table.rows(); ++r) {
      append_number(buffer, table.time[r]);
      for (Eigen::Index c = 0; c < columns; ++c) {
        buffer.push_back('\t');
        append_number(buffer, table.values(static_cast<Eigen::Index>(r), c));
      }
      buffer.push_back('\n');
      if (buffer.size() > (1u << 16)) flush();
    }
    flush();
  });
}

Eigen::MatrixXd resample_linear(const Table& table, const std::vector<double>& times) {
  const std::size_t n = table.rows();
  if (n == 0) throw_in_file(table.file, "has no data rows, so it cannot be resampled by time");
  if (static_cast<std::size_t>(table.values.rows()) != n) {
    throw std::invalid_argument(
        fmt::format("resample_linear({}): {} value rows for {} times", table.file.string(), table.values.rows(), n));
  }
  Eigen::MatrixXd out(static_cast<Eigen::Index>(times.size()), table.values.cols());
  // A table of times only: nothing to interpolate (and no row to take a block of).
  if (out.size() == 0) return out;
  for (std::size_t i = 0; i < times.size(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    const double t = times[i];
    if (std::isnan(t)) {
      out.row(row).setConstant(kNaN);
      continue;
    }
    // First sample strictly after t: the interval [before, after) holds t, and at a repeated
    // time stamp `before` is the last of the repeats.
    const auto after = std::upper_bound(table.time.begin(), table.time.end(), t);
    if (after == table.time.begin()) {
      out.row(row) = table.values.row(0);
      continue;
    }
    if (after == table.time.end()) {
      out.row(row) = table.values.row(static_cast<Eigen::Index>(n - 1));
      continue;
    }
    const auto i1 = static_cast<Eigen::Index>(after - table.time.begin());
    const Eigen::Index i0 = i1 - 1;
    const double t0 = table.time[static_cast<std::size_t>(i0)];
    const double t1 = table.time[static_cast<std::size_t>(i1)];
    const double w = (t - t0) / (t1 - t0);
    // At a sample time take that row as it is, so a NaN in the next row cannot leak in.
    if (w == 0.0) {
      out.row(row) = table.values.row(i0);
    } else {
      out.row(row) = (1.0 - w) * table.values.row(i0) + w * table.values.row(i1);
    }
  }
  return out;
}

}  // namespace osimskin::io
