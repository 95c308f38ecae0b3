#include "osimskin/app/common.hpp"
#include "osimskin/app/option_error.hpp"

#include <fmt/format.h>

#include "osimskin/core/content_hash.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/deform/subdivide_body.hpp"
#include "osimskin/fit/fit_file.hpp"
#include "osimskin/osim/scale_set.hpp"

namespace osimskin::app {

namespace {

bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::error_code ec;
  if (std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec)) return std::filesystem::equivalent(a, b, ec);
  const auto ca = std::filesystem::weakly_canonical(a, ec);
  if (ec) return false;
  const auto cb = std::filesystem::weakly_canonical(b, ec);
  return !ec && ca == cb;
}

}  // namespace

void check_output_paths(std::initializer_list<NamedPath> inputs, std::initializer_list<NamedPath> outputs) {
  for (auto out = outputs.begin(); out != outputs.end(); ++out) {
    if (out->path.empty()) continue;
    for (const NamedPath& in : inputs) {
      if (!in.path.empty() && same_file(out->path, in.path)) {
        throw InputError(
            out->path.string(), out->name,
            fmt::format("is also the input {} (expected a new file: writing it would destroy the input)", in.name));
      }
    }
    for (auto other = outputs.begin(); other != out; ++other) {
      if (!other->path.empty() && same_file(out->path, other->path)) {
        throw InputError(out->path.string(), out->name,
                         fmt::format("is also the output {} (expected a separate file for each output)", other->name));
      }
    }
  }
}

osim::Model load_model(const std::filesystem::path& model_file, const std::filesystem::path& scale_set) {
  osim::Model model = osim::read_model(model_file);
  if (!scale_set.empty()) {
    const osim::ScaleSet scales = osim::read_scale_set(scale_set);
    model.warnings.insert(model.warnings.end(), scales.warnings.begin(), scales.warnings.end());
    osim::apply_scale_set(model, scales, scale_set);
  }
  return model;
}

osim::Motion load_motion(const osim::Model& model, const std::filesystem::path& file, bool degrees, bool radians,
                         const GlobalOptions& g) {
  if (degrees && radians) throw InputError("", "", "--degrees and --radians cannot both be given");
  const auto units = degrees   ? osim::AngleUnits::degrees
                     : radians ? osim::AngleUnits::radians
                               : osim::AngleUnits::automatic;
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

#include <chrono>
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

namespace {
fit::FittedBody read_or_fit(const osim::Model& model, const std::filesystem::path& model_file,
                            const std::filesystem::path& scale_set, const std::filesystem::path& fit_file,
                            const std::string& template_name, const GlobalOptions& g) {
  if (!fit_file.empty()) {
    fit::FittedBody body = fit::read_fit(fit_file);
    fit::check_fit_matches_model(body, model, fit_file);
    return body;
  }
  // The cache key: what the fit depends on (the fit's own version is in the file's magic).
  // The fit's code changes what a fit is: the version and the fit code's build stamp are part
  // of the key.
  std::string key =
      file_contents(model_file) + '\0' + template_name + '\0' + OSIMSKIN_VERSION " " + fit::fit_code_stamp() + '\0';
  if (!scale_set.empty()) key += file_contents(scale_set);
  const auto cache =
      body::default_cache_dir() / "fits" / fmt::format("{}-{:016x}.fit", model_file.stem().string(), content_hash(key));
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
  options.data_dir = for_option("--data", [&] { return resolve_data_dir(g.data_dir); });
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
}  // namespace

fit::FittedBody load_or_fit(const osim::Model& model, const std::filesystem::path& model_file,
                            const std::filesystem::path& scale_set, const std::filesystem::path& fit_file,
                            const std::string& template_name, const GlobalOptions& g, bool subdivide) {
  fit::FittedBody body = read_or_fit(model, model_file, scale_set, fit_file, template_name, g);
  if (!subdivide) return body;
  const auto t0 = std::chrono::steady_clock::now();
  fit::FittedBody fine;
  try {
    fine = deform::loop_subdivide(body);
  } catch (const std::invalid_argument& e) {
    throw InputError(fit_file.string(), "--subdivide",
                     std::string("the fitted skin cannot be subdivided: ") + e.what());
  }
  say(g, fmt::format("subdivided the skin once (Loop): {} -> {} vertices, {} -> {} triangles ({:.2f} s)",
                     body.vertex_count(), fine.vertex_count(), body.triangle_count(), fine.triangle_count(),
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()));
  return fine;
}

CLI::Option* add_volume_option(CLI::App& cmd, std::string& volume) {
  return cmd
      .add_option("--volume", volume,
                  "Hold the skin's volume at the joints (deform/volume_correction.hpp): keep, free, or auto (default: "
                  "keep with dqs and scape, free with lbs, the paper's baseline)")
      ->check(CLI::IsMember({"auto", "keep", "free"}))
      ->capture_default_str();
}

CLI::Option* add_contact_option(CLI::App& cmd, std::string& contact) {
  return cmd
      .add_option(
          "--contact", contact,
          "Flatten the parts of the skin that the skinning presses into each other (the crease of a bent knee, the "
          "inner thighs, a hand against the hip) against each other (deform/skin_contact.hpp): on, off, or auto "
          "(default: on with dqs and scape, off with lbs, the paper's baseline)")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
}

CLI::Option* add_subdivide_flag(CLI::App& cmd, bool& subdivide) {
  return cmd.add_flag(
      "--subdivide", subdivide,
      "Smooth the fitted skin by one level of Loop subdivision (4x the triangles, weights carried along) "
      "before deforming");
}

}  // namespace osimskin::app

#include "osimskin/core/atomic_file.hpp"

namespace osimskin::app {

void write_skin_obj(const std::filesystem::path& file, const MatrixX3dR& v, const MatrixX3iR& f,
                    const std::string& comment) {
  write_file_atomically(file, [&](std::ostream& out) {
    out << "# " << comment << "\no skin\n";
    for (Eigen::Index i = 0; i < v.rows(); ++i)
      out << fmt::format("v {:.6f} {:.6f} {:.6f}\n", v(i, 0), v(i, 1), v(i, 2));
    for (Eigen::Index i = 0; i < f.rows(); ++i)
      out << "f " << f(i, 0) + 1 << ' ' << f(i, 1) + 1 << ' ' << f(i, 2) + 1 << '\n';
  });
}

}  // namespace osimskin::app

#include <numbers>

namespace osimskin::app {

io::Table body_kinematics_table(const osim::Model& model, std::size_t frames) {
  io::Table t;
  t.name = "Positions";
  t.header_in_degrees = true;
  for (const auto& b : model.bodies) {
    for (const char* s : {"_X", "_Y", "_Z", "_Ox", "_Oy", "_Oz"}) t.labels.push_back(b.name + s);
  }
  for (const char* s : {"center_of_mass_X", "center_of_mass_Y", "center_of_mass_Z"}) t.labels.push_back(s);
  t.values.resize(static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(t.labels.size()));
  return t;
}

void set_body_kinematics_row(const osim::Model& model, std::span<const RigidTransform> x, bool origins, io::Table& t,
                             Eigen::Index row) {
  constexpr double kRadToDeg = 180.0 / std::numbers::pi;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  const std::size_t nb = model.bodies.size();
  for (std::size_t b = 0; b < nb; ++b) {
    const Eigen::Vector3d mass_center = x[b].apply(model.bodies[b].mass_center);
    com += model.bodies[b].mass * mass_center;
    const auto c = static_cast<Eigen::Index>(6 * b);
    t.values.block<1, 3>(row, c) = (origins ? x[b].translation : mass_center).transpose();
    t.values.block<1, 3>(row, c + 3) = (body_fixed_xyz_angles(x[b].rotation) * kRadToDeg).transpose();
  }
  const double total_mass = model.total_mass();
  if (total_mass > 0) com /= total_mass;
  t.values.block<1, 3>(row, static_cast<Eigen::Index>(6 * nb)) = com.transpose();
}

}  // namespace osimskin::app
