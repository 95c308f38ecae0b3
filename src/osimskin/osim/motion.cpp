#include "osimskin/osim/motion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <numbers>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::osim {

namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;
// Beyond a full turn (plus slack), a value cannot be an angle in radians of a human joint.
constexpr double kRadiansImplausible = 2.0 * std::numbers::pi + 0.1;

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}
}  // namespace

int coordinate_for_label(const Model& model, std::string_view label) {
  if (const int c = model.coordinate_index(label); c >= 0) return c;
  if (!label.empty() && label.find('/') != std::string_view::npos) {
    // /jointset/<joint>/<coordinate>/<value|speed|...> or <coordinate>/value
    std::string_view rest = label;
    std::string_view leaf;
    const auto slash = rest.rfind('/');
    leaf = rest.substr(slash + 1);
    rest = rest.substr(0, slash);
    const auto name = rest.substr(rest.rfind('/') + 1);
    const int c = model.coordinate_index(name);
    if (c >= 0) return leaf == "value" ? c : -2;
    return -1;
  }
  // 3.x states: <coordinate>_u is a speed.
  if (ends_with(label, "_u") && model.coordinate_index(label.substr(0, label.size() - 2)) >= 0) return -2;
  return -1;
}

bool table_looks_in_degrees(const io::Table& table, std::string* reason) {
  if (table.header_in_degrees && *table.header_in_degrees) {
    if (reason) *reason = "degrees: the header says inDegrees=yes";
    return true;
  }
  // Without a model, translations are recognised by OpenSim's naming (pelvis_tx, ..._ty, ..._tz).
  double max_abs = 0.0;
  std::string where;
  for (Eigen::Index c = 0; c < table.values.cols(); ++c) {
    const std::string& label = table.labels[static_cast<std::size_t>(c)];
    if (ends_with(label, "_tx") || ends_with(label, "_ty") || ends_with(label, "_tz") ||
        label.find("/pelvis_t") != std::string::npos) {
      continue;
    }
    for (Eigen::Index r = 0; r < table.values.rows(); ++r) {
      const double v = std::abs(table.values(r, c));
      if (std::isfinite(v) && v > max_abs) {
        max_abs = v;
        where = label;
      }
    }
  }
  if (max_abs > kRadiansImplausible) {
    if (reason) {
      *reason = fmt::format("degrees: the header {}, but {} reaches {:.4g}, which is not an angle in radians",
                            table.header_in_degrees ? "says inDegrees=no" : "does not say", where, max_abs);
    }
    return true;
  }
  if (reason) *reason = table.header_in_degrees ? "radians: the header says inDegrees=no" : "radians: the header does not say and no value exceeds a full turn";
  return false;
}

Motion motion_from_table(const Model& model, const io::Table& table, AngleUnits units) {
  Motion motion;
  const std::size_t dof = model.dof();
  motion.column_of.assign(dof, -1);
  for (std::size_t col = 0; col < table.labels.size(); ++col) {
    const int c = coordinate_for_label(model, table.labels[col]);
    if (c == -2) continue;
    if (c < 0) {
      motion.unmatched_columns.push_back(table.labels[col]);
      continue;
    }
    if (motion.column_of[c] >= 0) {
      motion.warnings.push_back(fmt::format("coordinate {} appears in columns {} and {}; the first is used",
                                            model.coordinates[c].name, motion.column_of[c] + 2, col + 2));
      continue;
    }
    motion.column_of[c] = static_cast<int>(col);
  }
  std::size_t matched = 0;
  for (int c : motion.column_of) matched += c >= 0 ? 1 : 0;
  if (matched == 0) {
    throw_input(table.file, "", "no column names a coordinate of model \"{}\" (columns: {}{}; coordinates: {}{})",
                model.name, table.labels.empty() ? "none" : table.labels[0],
                table.labels.size() > 1 ? ", ..." : "", model.coordinates.empty() ? "none" : model.coordinates[0].name,
                model.coordinates.size() > 1 ? ", ..." : "");
  }

  // Degrees or radians: the header, checked against the rotational values.
  double max_abs = 0.0;
  std::string max_label;
  std::size_t out_of_range_rad = 0, out_of_range_deg = 0, samples = 0;
  for (std::size_t c = 0; c < dof; ++c) {
    const auto& coord = model.coordinates[c];
    if (motion.column_of[c] < 0 || coord.motion_type != MotionType::rotational) continue;
    const auto column = table.values.col(motion.column_of[c]);
    const bool has_range = coord.range_max - coord.range_min < 1e6;
    for (Eigen::Index r = 0; r < column.size(); ++r) {
      const double v = column[r];
      if (!std::isfinite(v)) continue;
      if (std::abs(v) > max_abs) {
        max_abs = std::abs(v);
        max_label = coord.name;
      }
      if (has_range) {
        ++samples;
        constexpr double margin = 0.1;
        if (v < coord.range_min - margin || v > coord.range_max + margin) ++out_of_range_rad;
        const double d = v * kDegToRad;
        if (d < coord.range_min - margin || d > coord.range_max + margin) ++out_of_range_deg;
      }
    }
  }
  switch (units) {
    case AngleUnits::degrees:
      motion.in_degrees = true;
      motion.units_decision = "degrees (--degrees)";
      break;
    case AngleUnits::radians:
      motion.in_degrees = false;
      motion.units_decision = "radians (--radians)";
      break;
    case AngleUnits::automatic:
      if (table.header_in_degrees && *table.header_in_degrees) {
        // Headers in the shared data lie only the other way; a degree file with tiny angles is
        // indistinguishable from radians, so "yes" is trusted.
        motion.in_degrees = true;
        motion.units_decision = "degrees: the header says inDegrees=yes";
      } else if (max_abs > kRadiansImplausible) {
        motion.in_degrees = true;
        motion.units_decision = fmt::format("degrees: the header {}, but {} reaches {:.4g}, which is not an angle in radians",
                                            table.header_in_degrees ? "says inDegrees=no" : "does not say",
                                            max_label, max_abs);
      } else if (!table.header_in_degrees && samples > 0 && out_of_range_rad > out_of_range_deg &&
                 out_of_range_rad > samples / 100) {
        motion.in_degrees = true;
        motion.units_decision = fmt::format(
            "degrees: the header does not say, and read as radians {} of {} values leave their coordinate's range "
            "(as degrees: {})", out_of_range_rad, samples, out_of_range_deg);
      } else {
        motion.in_degrees = false;
        motion.units_decision = table.header_in_degrees ? "radians: the header says inDegrees=no and the values agree"
                                                        : "radians: the header does not say and the values fit radians";
      }
      break;
  }

  const std::size_t frames = table.rows();
  motion.time = table.time;
  motion.q.resize(static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(dof));
  for (std::size_t c = 0; c < dof; ++c) {
    const auto& coord = model.coordinates[c];
    const int col = motion.column_of[c];
    if (col < 0) {
      if (coord.coupler >= 0) {
        motion.coupled_filled.push_back(coord.name);
      } else {
        motion.missing_coordinates.push_back(coord.name);
      }
      motion.q.col(static_cast<Eigen::Index>(c)).setConstant(coord.default_value);
      continue;
    }
    const double factor = (coord.motion_type == MotionType::rotational && motion.in_degrees) ? kDegToRad : 1.0;
    std::size_t bad = 0;
    for (std::size_t r = 0; r < frames; ++r) {
      double v = table.values(static_cast<Eigen::Index>(r), col);
      if (!std::isfinite(v)) {
        ++bad;
        v = r > 0 ? motion.q(static_cast<Eigen::Index>(r - 1), static_cast<Eigen::Index>(c)) / factor : coord.default_value / factor;
      }
      motion.q(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = v * factor;
    }
    if (bad > 0) {
      motion.warnings.push_back(fmt::format("{}: {} value(s) are NaN or infinite; the previous frame's value is held",
                                            table.labels[col], bad));
    }
  }
  // Coupled coordinates follow their independent coordinate: those the file lacks, and, for an
  // enforced coupler, those it has too. OpenSim's tools assemble every frame, and the assembler
  // tracks only independent coordinates, so the file's dependent values do not count (OpenCap's
  // walk.mot writes knee_angle_r_beta in radians under inDegrees=yes).
  for (const auto& cc : model.couplers) {
    const int col = motion.column_of[cc.dependent];
    if (col >= 0 && !cc.enforced) continue;
    double max_change = 0.0;
    for (std::size_t r = 0; r < frames; ++r) {
      auto row = motion.q.row(static_cast<Eigen::Index>(r));
      const double v = cc.scale_factor * cc.function->value(row[cc.independents[0]]);
      max_change = std::max(max_change, std::abs(v - row[cc.dependent]));
      row[cc.dependent] = v;
    }
    if (col >= 0 && max_change > 1e-6) {
      motion.warnings.push_back(fmt::format("{}: the file's values are replaced by its coupler {} (as OpenSim assembles "
                                            "each frame; they differed by up to {:.3g})",
                                            model.coordinates[cc.dependent].name, cc.name, max_change));
    }
  }
  return motion;
}

Motion read_motion(const Model& model, const std::filesystem::path& file, AngleUnits units) {
  return motion_from_table(model, io::read_storage(file), units);
}

}  // namespace osimskin::osim

namespace osimskin::osim {

void sample_motion(const Motion& motion, double t, std::span<double> q) {
  const auto dof = static_cast<std::size_t>(motion.q.cols());
  if (q.size() != dof) throw std::invalid_argument("sample_motion: q must hold one value per coordinate");
  const std::size_t n = motion.frames();
  if (n == 0) throw std::invalid_argument("sample_motion: the motion has no frames");
  const auto& time = motion.time;
  if (n == 1 || t <= time.front()) {
    std::copy_n(motion.frame(0), dof, q.begin());
    return;
  }
  if (t >= time.back()) {
    std::copy_n(motion.frame(n - 1), dof, q.begin());
    return;
  }
  const auto upper = std::upper_bound(time.begin(), time.end(), t);
  const auto i1 = static_cast<std::size_t>(upper - time.begin());
  const std::size_t i0 = i1 - 1;
  const double span = time[i1] - time[i0];
  const double u = span > 0.0 ? (t - time[i0]) / span : 0.0;
  const double* a = motion.frame(i0);
  const double* b = motion.frame(i1);
  for (std::size_t c = 0; c < dof; ++c) q[c] = a[c] + u * (b[c] - a[c]);
}

std::vector<double> frame_times(double start, double end, double fps, double speed) {
  if (!(fps > 0.0) || !std::isfinite(fps)) throw InputError("", "--fps", fmt::format("the frame rate must be positive, not {}", fps));
  if (!(speed > 0.0) || !std::isfinite(speed)) throw InputError("", "--speed", fmt::format("the speed must be positive, not {}", speed));
  if (!(end >= start)) throw std::invalid_argument("frame_times: the end is before the start");
  std::vector<double> out;
  const double step = speed / fps;
  // A small tolerance keeps the end frame when the range is a whole number of steps.
  const auto count = static_cast<std::size_t>(std::floor((end - start) / step + 1e-9)) + 1;
  out.reserve(count);
  for (std::size_t k = 0; k < count; ++k) out.push_back(start + static_cast<double>(k) * step);
  return out;
}

}  // namespace osimskin::osim
