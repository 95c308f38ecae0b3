#include "osimskin/app/common.hpp"

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/osim/scale_set.hpp"

namespace osimskin::app {

osim::Model load_model(const std::filesystem::path& model_file, const std::filesystem::path& scale_set) {
  osim::Model model = osim::read_model(model_file);
  if (!scale_set.empty()) osim::apply_scale_set(model, osim::read_scale_set(scale_set), scale_set);
  return model;
}

osim::Motion load_motion(const osim::Model& model, const std::filesystem::path& file, bool degrees, bool radians,
                         const GlobalOptions& g) {
  if (degrees && radians) throw InputError("", "", "--degrees and --radians cannot both be given");
  const auto units = degrees ? osim::AngleUnits::degrees : radians ? osim::AngleUnits::radians : osim::AngleUnits::automatic;
  osim::Motion motion = osim::read_motion(model, file, units);
  if (motion.frames() == 0) throw InputError(file.string(), "", "the motion has no data rows");
  say(g, fmt::format("{}: {} frames, {:.4g} .. {:.4g} s; angles read as {}", file.string(), motion.frames(),
                     motion.time.front(), motion.time.back(), motion.units_decision));
  if (!motion.missing_coordinates.empty()) {
    std::string list;
    for (const auto& c : motion.missing_coordinates) list += (list.empty() ? "" : ", ") + c;
    warn(g, fmt::format("{}: no column for {} (default values used)", file.string(), list));
  }
  for (const auto& w : motion.warnings) warn(g, file.string() + ": " + w);
  return motion;
}

}  // namespace osimskin::app
