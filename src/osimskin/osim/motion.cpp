#include "osimskin/osim/motion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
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

namespace {

// A column that may tell the units, with the coordinate it holds (null without a model).
struct Evidence {
  Eigen::Index column = 0;
  const Coordinate* coordinate = nullptr;
};

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

// Without a model: whether a label looks like the value of an independent rotational coordinate.
bool label_looks_like_rotational_value(std::string_view label) {
  if (label.find('|') != std::string_view::npos || label.find('.') != std::string_view::npos) return false;
  std::string_view name = label;
  if (label.find('/') != std::string_view::npos) {
    if (starts_with(label, "/forceset/") || !ends_with(label, "/value")) return false;
    name = label.substr(0, label.size() - std::string_view("/value").size());
    name = name.substr(name.rfind('/') + 1);
  }
  if (name.empty() || ends_with(name, "_u") || ends_with(name, "_tx") || ends_with(name, "_ty") ||
      ends_with(name, "_tz") || ends_with(name, "_beta") || starts_with(name, "lambda_") ||
      starts_with(name, "gamma_")) {
    return false;
  }
  const std::string lower = ascii_lower(name);
  for (const char* word : {"force", "torque", "moment"}) {
    if (lower.find(word) != std::string::npos) return false;
  }
  return true;
}

std::vector<Evidence> evidence_columns(const io::Table& table, const Model* model) {
  std::vector<Evidence> out;
  for (std::size_t col = 0; col < table.labels.size(); ++col) {
    const std::string& label = table.labels[col];
    if (!model) {
      if (label_looks_like_rotational_value(label)) out.push_back({static_cast<Eigen::Index>(col), nullptr});
      continue;
    }
    const int c = coordinate_for_label(*model, label);
    if (c < 0) continue;
    const Coordinate& coord = model->coordinates[static_cast<std::size_t>(c)];
    if (coord.motion_type != MotionType::rotational || coord.coupler >= 0) continue;
    out.push_back({static_cast<Eigen::Index>(col), &coord});
  }
  return out;
}

}  // namespace

UnitsDecision decide_angle_units(const io::Table& table, const Model* model, AngleUnits units) {
  if (units == AngleUnits::degrees) return {true, "degrees (--degrees)"};
  if (units == AngleUnits::radians) return {false, "radians (--radians)"};
  const std::vector<Evidence> evidence = evidence_columns(table, model);
  const char* what = model ? "independent rotational coordinate" : "column that looks like a rotational coordinate";
  // Headers in the shared data lie only the other way; a degree file with small angles is
  // indistinguishable from radians, so "yes" is trusted.
  if (table.header_in_degrees && *table.header_in_degrees) return {true, "degrees: the header says inDegrees=yes"};
  // Storage's constructor: "Motion files from SIMM are in degrees".
  if (!table.header_in_degrees && table.version < 1 && ascii_lower(table.file.extension().string()) == ".mot") {
    return {true,
            "degrees: a .mot file with neither a version nor an inDegrees line, which OpenSim's Storage reads as "
            "degrees (SIMM motion files)"};
  }

  double max_abs = 0.0;
  std::string max_label;
  std::size_t samples = 0, out_of_range_rad = 0, out_of_range_deg = 0;
  for (const Evidence& e : evidence) {
    const auto column = table.values.col(e.column);
    const bool has_range = e.coordinate && e.coordinate->range_max - e.coordinate->range_min < 1e6;
    for (Eigen::Index r = 0; r < column.size(); ++r) {
      const double v = column[r];
      if (!std::isfinite(v)) continue;
      if (std::abs(v) > max_abs) {
        max_abs = std::abs(v);
        max_label = table.labels[static_cast<std::size_t>(e.column)];
      }
      if (!has_range) continue;
      ++samples;
      constexpr double margin = 0.1;
      if (v < e.coordinate->range_min - margin || v > e.coordinate->range_max + margin) ++out_of_range_rad;
      const double d = v * kDegToRad;
      if (d < e.coordinate->range_min - margin || d > e.coordinate->range_max + margin) ++out_of_range_deg;
    }
  }
  const char* header = table.header_in_degrees ? "says inDegrees=no" : "does not say";
  if (max_abs > kRadiansImplausible) {
    const std::string who = model ? fmt::format("independent rotational coordinate {}", max_label)
                                  : fmt::format("{} (which looks like a rotational coordinate)", max_label);
    return {true, fmt::format("degrees: the header {}, but {} reaches {:.4g}, which is not an angle in radians", header,
                              who, max_abs)};
  }
  if (!table.header_in_degrees && samples > 0 && out_of_range_rad > out_of_range_deg &&
      out_of_range_rad > samples / 100) {
    return {true, fmt::format("degrees: the header does not say, and read as radians {} of {} values of independent "
                              "rotational coordinates leave their range (as degrees: {})",
                              out_of_range_rad, samples, out_of_range_deg)};
  }
  if (evidence.empty()) {
    return {false, fmt::format("radians: the header {} and no {} tells otherwise (there is none)", header, what)};
  }
  return {false, fmt::format("radians: the header {} and no {} goes beyond a full turn (largest: {} {:.4g})", header,
                             what, max_label, max_abs)};
}

namespace {

// As OpenSim's assembly leaves them: every dependent coordinate from its coupler, every frame,
// whatever the file holds; one warning per coupler whose file column disagrees.
void apply_couplers_to_frames(const Model& model, const io::Table& table, Motion& motion) {
  // The file's values are written with finite precision; beyond this they disagree.
  constexpr double kAgree = 1e-5;
  for (const auto& cc : model.couplers) {
    // A coupler that is not enforced leaves a column the file has as it is.
    if (motion.column_of[cc.dependent] >= 0 && !cc.enforced) continue;
    const auto dep = static_cast<Eigen::Index>(cc.dependent);
    double worst = 0.0;
    std::size_t worst_frame = 0, disagreeing = 0;
    for (Eigen::Index r = 0; r < motion.q.rows(); ++r) {
      auto row = motion.q.row(r);
      const double computed = cc.scale_factor * cc.function->value(row[cc.independents[0]]);
      if (motion.column_of[cc.dependent] >= 0) {
        const double diff = std::abs(row[dep] - computed);
        if (diff > kAgree || !std::isfinite(diff)) ++disagreeing;
        if (diff > worst || (!std::isfinite(diff) && std::isfinite(worst))) {
          worst = diff;
          worst_frame = static_cast<std::size_t>(r);
        }
      }
      row[dep] = computed;
    }
    if (disagreeing == 0) continue;
    const Coordinate& coord = model.coordinates[cc.dependent];
    const bool rotational = coord.angular;  // the patella's coupled angle too
    motion.warnings.push_back(fmt::format(
        "{} (column {}) disagrees with coupler {} ({} = f({})) in {} of {} frames, by up to {:.6g} {}{} at t = {:.6g} s; "
        "as OpenSim's assembly does, the coupler's values are used",
        coord.name, table.labels[static_cast<std::size_t>(motion.column_of[cc.dependent])], cc.name, coord.name,
        model.coordinates[cc.independents[0]].name, disagreeing, motion.q.rows(), worst, rotational ? "rad" : "m",
        rotational ? fmt::format(" ({:.6g} deg)", worst * 180.0 / std::numbers::pi) : std::string(),
        motion.time[worst_frame]));
  }
}

}  // namespace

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
                model.name, table.labels.empty() ? "none" : table.labels[0], table.labels.size() > 1 ? ", ..." : "",
                model.coordinates.empty() ? "none" : model.coordinates[0].name,
                model.coordinates.size() > 1 ? ", ..." : "");
  }

  const UnitsDecision decision = decide_angle_units(table, &model, units);
  motion.in_degrees = decision.in_degrees;
  motion.units_decision = decision.reason;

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
    if (coord.coupler >= 0) motion.coupled_filled.push_back(coord.name);
    const bool converted = coord.motion_type == MotionType::rotational;
    const double factor = converted && motion.in_degrees ? kDegToRad : 1.0;
    std::size_t bad = 0;
    for (std::size_t r = 0; r < frames; ++r) {
      double v = table.values(static_cast<Eigen::Index>(r), col);
      if (!std::isfinite(v)) {
        ++bad;
        v = r > 0 ? motion.q(static_cast<Eigen::Index>(r - 1), static_cast<Eigen::Index>(c)) / factor
                  : coord.default_value / factor;
      }
      motion.q(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = v * factor;
    }
    if (bad > 0) {
      motion.warnings.push_back(fmt::format("{}: {} value(s) are NaN or infinite; the previous frame's value is held",
                                            table.labels[col], bad));
    }
  }
  apply_couplers_to_frames(model, table, motion);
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
  if (!(fps > 0.0) || !std::isfinite(fps))
    throw InputError("", "frame rate", fmt::format("the frame rate must be positive, not {}", fps));
  if (!(speed > 0.0) || !std::isfinite(speed))
    throw InputError("", "speed", fmt::format("the speed must be positive, not {}", speed));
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
