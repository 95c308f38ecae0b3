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

#include <fstream>
#include <sstream>

#include "osimskin/body/makehuman.hpp"
#include "osimskin/core/data_dir.hpp"
#include "osimskin/fit/fit.hpp"

namespace osimskin::app {

namespace {
std::string file_contents(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

fit::FittedBody load_or_fit(const osim::Model& model, const std::filesystem::path& model_file,
                            const std::filesystem::path& scale_set, const std::filesystem::path& fit_file,
                            const std::string& template_name, const GlobalOptions& g) {
  if (!fit_file.empty()) {
    fit::FittedBody body = fit::read_fit(fit_file);
    fit::check_fit_matches_model(body, model, fit_file);
    return body;
  }
  // The cache key: what the fit depends on (the fit's own version is in the file's magic).
  // The fit's code changes what a fit is: the build's version and date are part of the key.
  std::string key = file_contents(model_file) + '\0' + template_name + '\0' + OSIMSKIN_VERSION " " __DATE__ " " __TIME__ + '\0';
  if (!scale_set.empty()) key += file_contents(scale_set);
  const auto cache = body::default_cache_dir() / "fits" /
                     fmt::format("{}-{:016x}.fit", model_file.stem().string(), std::hash<std::string>{}(key));
  if (std::filesystem::exists(cache)) {
    try {
      fit::FittedBody body = fit::read_fit(cache);
      fit::check_fit_matches_model(body, model, cache);
      say(g, "using the cached fit " + cache.string());
      return body;
    } catch (const InputError&) {
      // A damaged or stale cache entry is fitted again below.
    }
  }
  fit::FitOptions options;
  options.template_name = template_name;
  options.data_dir = resolve_data_dir(g.data_dir);
  const fit::FitResult result = fit::fit_body(model, options);
  std::error_code ec;
  std::filesystem::create_directories(cache.parent_path(), ec);
  try {
    fit::write_fit(cache, result.body, result.report);
  } catch (const InputError& e) {
    warn(g, std::string("could not cache the fit: ") + e.what());
  }
  say(g, fmt::format("fitted the {} template ({:.2f} s; marker RMSE {:.1f} mm)", template_name,
                     result.report["seconds"].get<double>(), 1e3 * result.report["markers"]["rmse_m"].get<double>()));
  return result.body;
}

}  // namespace osimskin::app
