#include "osimskin/muscle/activations.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::muscle {

namespace {

enum class Kind { none, activation, excitation, other_state };

struct Column {
  int muscle = -1;
  Kind kind = Kind::none;
  const char* style = "";
};

Column classify(const osim::Model& model, const std::string& label, bool bare_are_excitations) {
  Column c;
  if (label.rfind("/forceset/", 0) == 0) {
    const std::string rest = label.substr(10);
    const auto slash = rest.find('/');
    const auto bar = rest.find('|');
    const std::string name = rest.substr(0, std::min(slash, bar));
    c.muscle = model.muscle_index(name);
    if (c.muscle < 0) return {};
    if (slash == std::string::npos && bar == std::string::npos) {
      c.kind = Kind::excitation;  // a Moco control: the muscle's excitation
      c.style = "/forceset/<muscle> controls";
    } else if (slash != std::string::npos && rest.substr(slash + 1) == "activation") {
      c.kind = Kind::activation;
      c.style = "/forceset/<muscle>/activation";
    } else if (slash != std::string::npos && rest.substr(slash + 1) == "excitation") {
      c.kind = Kind::excitation;
      c.style = "/forceset/<muscle>/excitation";
    } else {
      c.kind = Kind::other_state;
    }
    return c;
  }
  if (const auto dot = label.rfind('.'); dot != std::string::npos) {
    const int m = model.muscle_index(label.substr(0, dot));
    if (m >= 0) {
      const std::string state = label.substr(dot + 1);
      c.muscle = m;
      c.kind = state == "activation" ? Kind::activation : state == "excitation" ? Kind::excitation : Kind::other_state;
      c.style = state == "activation" ? "<muscle>.activation" : "<muscle>.excitation";
      return c;
    }
  }
  c.muscle = model.muscle_index(label);
  if (c.muscle >= 0) {
    c.kind = bare_are_excitations ? Kind::excitation : Kind::activation;
    c.style = bare_are_excitations ? "bare muscle names (controls)" : "bare muscle names (Static Optimization)";
  }
  return c;
}

}  // namespace

Activations activations_from_table(const osim::Model& model, const io::Table& table) {
  if (model.muscles.empty()) throw InputError(model.file.string(), "", "the model has no muscles to show activity of");
  const std::string title = ascii_lower(table.file.filename().string() + " " + table.name);
  const bool controls = title.find("control") != std::string::npos || title.find("excitation") != std::string::npos;
  std::vector<Column> columns;
  for (const auto& label : table.labels) columns.push_back(classify(model, label, controls));
  const bool any_activation =
      std::any_of(columns.begin(), columns.end(), [](const Column& c) { return c.kind == Kind::activation; });
  const Kind wanted = any_activation ? Kind::activation : Kind::excitation;

  Activations out;
  out.file = table.file;
  out.excitations = wanted == Kind::excitation;
  out.time = table.time;
  out.column_of.assign(model.muscles.size(), -1);
  for (std::size_t k = 0; k < columns.size(); ++k) {
    const Column& c = columns[k];
    if (c.kind == wanted) {
      if (out.column_of[c.muscle] < 0) {
        out.column_of[c.muscle] = static_cast<int>(k);
        out.source = c.style;
      } else {
        out.warnings.push_back(fmt::format("{} has two columns; the first is used", model.muscles[c.muscle].name));
      }
    } else if (c.kind == Kind::none && osim::coordinate_for_label(model, table.labels[k]) == -1) {
      // Coordinates, speeds and other muscles' states are expected in states files; anything
      // else (reserve actuators, forces) is listed.
      out.unmatched_columns.push_back(table.labels[k]);
    }
  }
  for (std::size_t m = 0; m < model.muscles.size(); ++m) {
    (out.column_of[m] >= 0 ? out.matched_muscles : out.missing_muscles).push_back(model.muscles[m].name);
  }
  if (out.matched_muscles.empty()) {
    throw InputError(table.file.string(), "",
                     fmt::format("no column names an activation of a muscle of model \"{}\" (its muscles: {}, ...); "
                                 "is this file for another model?",
                                 model.name, model.muscles[0].name));
  }
  if (out.excitations) {
    out.warnings.push_back("the file holds excitations (controls), not activations: they are shown as activations");
  }
  const auto rows = static_cast<Eigen::Index>(table.rows());
  out.values.setConstant(rows, static_cast<Eigen::Index>(model.muscles.size()),
                         std::numeric_limits<double>::quiet_NaN());
  for (std::size_t m = 0; m < model.muscles.size(); ++m) {
    if (out.column_of[m] >= 0) out.values.col(static_cast<Eigen::Index>(m)) = table.values.col(out.column_of[m]);
  }
  return out;
}

Activations read_activations(const osim::Model& model, const std::filesystem::path& file) {
  return activations_from_table(model, io::read_storage(file));
}

ResampledActivations resample_activations(const Activations& act, const std::vector<double>& times) {
  ResampledActivations out;
  const auto nm = act.values.cols();
  out.a.setZero(static_cast<Eigen::Index>(times.size()), nm);
  if (act.time.empty()) return out;
  const double t0 = act.time.front(), t1 = act.time.back();
  for (std::size_t f = 0; f < times.size(); ++f) {
    const double t = times[f];
    if (!(t >= t0 - 1e-9 && t <= t1 + 1e-9)) {
      ++out.frames_outside;
      continue;  // zero outside the file's time range
    }
    // The interval holding t (the last sample at or before it).
    const auto it = std::upper_bound(act.time.begin(), act.time.end(), t);
    const std::size_t hi = std::min<std::size_t>(static_cast<std::size_t>(it - act.time.begin()), act.time.size() - 1);
    const std::size_t lo = hi > 0 ? hi - 1 : 0;
    const double span = act.time[hi] - act.time[lo];
    const double w = span > 0 ? std::clamp((t - act.time[lo]) / span, 0.0, 1.0) : 1.0;
    for (Eigen::Index m = 0; m < nm; ++m) {
      const double a = act.values(static_cast<Eigen::Index>(lo), m), b = act.values(static_cast<Eigen::Index>(hi), m);
      // At a sample's own time only that sample counts (a NaN neighbour must not leak in).
      double v = w <= 0.0 ? a : w >= 1.0 ? b : (1 - w) * a + w * b;
      if (std::isnan(v)) {
        if (act.column_of[static_cast<std::size_t>(m)] < 0) continue;  // no column for this muscle: zero, not counted
        ++out.nan_values;
        v = 0.0;
      } else if (v < 0.0 || v > 1.0) {
        ++out.clamped_values;
        v = std::clamp(v, 0.0, 1.0);
      }
      out.a(static_cast<Eigen::Index>(f), m) = v;
    }
  }
  // The motion's time range, for the warnings (its frames need not be sorted).
  const double motion_t0 = times.empty() ? 0.0 : *std::min_element(times.begin(), times.end());
  const double motion_t1 = times.empty() ? 0.0 : *std::max_element(times.begin(), times.end());
  if (!times.empty() && out.frames_outside == times.size()) {
    out.warnings.push_back(fmt::format(
        "the activations ({:.3f} .. {:.3f} s) do not overlap the motion's frames ({:.3f} .. {:.3f} s) at all: no "
        "muscle activity will show",
        t0, t1, motion_t0, motion_t1));
  } else if (out.frames_outside > 0) {
    out.warnings.push_back(fmt::format(
        "{} of {} motion frame(s) ({:.3f} .. {:.3f} s) lie outside the activations' time range ({:.3f} .. {:.3f} s): "
        "activity zero there",
        out.frames_outside, times.size(), motion_t0, motion_t1, t0, t1));
  }
  if (out.nan_values) out.warnings.push_back(fmt::format("{} NaN activation value(s) set to zero", out.nan_values));
  if (out.clamped_values)
    out.warnings.push_back(fmt::format("{} activation value(s) outside [0, 1] clamped", out.clamped_values));
  return out;
}

}  // namespace osimskin::muscle
