// `osimskin info FILE`: what a model, motion, marker or mesh file holds.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/core/data_dir.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/io/geometry_lookup.hpp"
#include "osimskin/io/mesh.hpp"
#include "osimskin/io/storage.hpp"
#include "osimskin/io/trc.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::app {

namespace {

using nlohmann::json;

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

std::string lower_extension(const std::filesystem::path& p) { return ascii_lower(p.extension().string()); }

const char* point_kind(osim::PathPointKind k) {
  switch (k) {
    case osim::PathPointKind::fixed: return "PathPoint";
    case osim::PathPointKind::conditional: return "ConditionalPathPoint";
    case osim::PathPointKind::moving: return "MovingPathPoint";
  }
  return "?";
}

double range_or_null_guard(double v) { return std::isfinite(v) && std::abs(v) < 1e299 ? v : 0.0; }

void info_model(const std::filesystem::path& file, const GlobalOptions& g) {
  const osim::Model m = osim::read_model(file);
  std::filesystem::path data_dir;
  try {
    data_dir = resolve_data_dir(g.data_dir);
  } catch (const InputError&) {
    // Geometry lookup then only uses the model's own folders and --geometry.
  }
  json j;
  j["file"] = file.string();
  j["name"] = m.name;
  j["version"] = m.version;
  j["layout"] = m.layout_4x ? "4.x" : "3.x";
  j["total_mass_kg"] = m.total_mass();
  j["gravity"] = vec(m.gravity);
  json bodies = json::array();
  json missing = json::array();
  json hidden = json::array();  // geometry the model marks invisible: not drawn, fitted or measured
  for (const auto& b : m.bodies) {
    json geometry = json::array();
    for (const auto& geo : b.geometry) {
      const auto found = io::find_geometry_file(geo.mesh_file, file.parent_path(), g.geometry_dirs, data_dir);
      geometry.push_back({{"mesh_file", geo.mesh_file},
                          {"scale_factors", vec(geo.scale_factors)},
                          {"visible", geo.visible},
                          {"path", found ? json(found->string()) : json(nullptr)}});
      if (!geo.visible) hidden.push_back({{"body", b.name}, {"mesh_file", geo.mesh_file}});
      if (!found && geo.visible) missing.push_back({{"body", b.name}, {"mesh_file", geo.mesh_file}});
    }
    bodies.push_back({{"name", b.name},
                      {"mass", b.mass},
                      {"mass_center", vec(b.mass_center)},
                      {"joint", b.joint >= 0 ? json(m.joints[b.joint].name) : json(nullptr)},
                      {"geometry", geometry}});
  }
  j["bodies"] = bodies;
  json joints = json::array();
  for (const auto& jt : m.joints) {
    json coords = json::array();
    for (int c : jt.coordinates) coords.push_back(m.coordinates[c].name);
    joints.push_back({{"name", jt.name},
                      {"type", osim::joint_type_name(jt.type)},
                      {"parent", m.bodies[jt.parent_body].name},
                      {"child", m.bodies[jt.child_body].name},
                      {"coordinates", coords},
                      {"location_in_parent", vec(jt.parent_offset.translation)}});
  }
  j["joints"] = joints;
  json coords = json::array();
  for (const auto& c : m.coordinates) {
    json cj{{"name", c.name},
            {"joint", m.joints[c.joint].name},
            {"motion_type", osim::motion_type_name(c.motion_type)},
            {"default_value", c.default_value},
            {"range", json::array({range_or_null_guard(c.range_min), range_or_null_guard(c.range_max)})},
            {"clamped", c.clamped},
            {"locked", c.locked}};
    if (c.coupler >= 0) {
      cj["coupled_to"] = m.coordinates[m.couplers[c.coupler].independents[0]].name;
    }
    coords.push_back(cj);
  }
  j["coordinates"] = coords;
  json markers = json::array();
  for (const auto& mk : m.markers) {
    markers.push_back(
        {{"name", mk.name}, {"body", m.bodies[mk.body].name}, {"location", vec(mk.location)}, {"fixed", mk.fixed}});
  }
  j["markers"] = markers;
  json muscles = json::array();
  for (const auto& mu : m.muscles) {
    json points = json::array();
    for (const auto& p : mu.points) {
      json pj{{"name", p.name},
              {"type", point_kind(p.kind)},
              {"body", m.bodies[p.body].name},
              {"location", vec(p.frame.apply(p.location))}};
      if (p.kind == osim::PathPointKind::conditional) {
        pj["coordinate"] = m.coordinates[p.coordinate].name;
        pj["range"] = json::array({p.range_min, p.range_max});
      }
      points.push_back(pj);
    }
    json wraps = json::array();
    for (const auto& w : mu.wraps) wraps.push_back({{"wrap_object", w.wrap_object}, {"method", w.method}});
    muscles.push_back({{"name", mu.name},
                       {"class", mu.class_name},
                       {"max_isometric_force", mu.max_isometric_force},
                       {"optimal_fiber_length", mu.optimal_fiber_length},
                       {"tendon_slack_length", mu.tendon_slack_length},
                       {"path_points", points},
                       {"wraps", wraps}});
  }
  j["muscles"] = muscles;
  json wraps = json::array();
  for (const auto& w : m.wrap_objects) {
    wraps.push_back({{"name", w.name},
                     {"type", osim::wrap_type_name(w.type)},
                     {"body", m.bodies[w.body].name},
                     {"active", w.active},
                     {"quadrant", w.quadrant}});
  }
  j["wrap_objects"] = wraps;
  json couplers = json::array();
  for (const auto& c : m.couplers) {
    couplers.push_back({{"name", c.name},
                        {"dependent", m.coordinates[c.dependent].name},
                        {"independent", m.coordinates[c.independents[0]].name},
                        {"function", std::string(c.function->type_name())}});
  }
  j["couplers"] = couplers;
  j["missing_geometry"] = missing;
  j["hidden_geometry"] = hidden;
  j["warnings"] = m.warnings;

  if (g.json) {
    print_json(j);
    return;
  }
  say(g, fmt::format("{}: OpenSim model \"{}\", version {} ({} layout)", file.string(), m.name, m.version,
                     m.layout_4x ? "4.x" : "3.x"));
  say(g, fmt::format(
             "  {} bodies (total mass {:.3f} kg), {} joints, {} coordinates, {} markers, {} muscles, {} wrap objects",
             m.bodies.size(), m.total_mass(), m.joints.size(), m.coordinates.size(), m.markers.size(), m.muscles.size(),
             m.wrap_objects.size()));
  say(g, "  joints:");
  for (const auto& jt : m.joints) {
    std::string cs;
    for (int c : jt.coordinates) cs += (cs.empty() ? "" : ", ") + m.coordinates[c].name;
    say(g,
        fmt::format("    {:<24} {:<15} {} -> {}{}", jt.name, osim::joint_type_name(jt.type),
                    m.bodies[jt.parent_body].name, m.bodies[jt.child_body].name, cs.empty() ? "" : "  (" + cs + ")"));
  }
  say(g, "  coordinates:");
  for (const auto& c : m.coordinates) {
    const bool rot = c.motion_type == osim::MotionType::rotational;
    const double k = rot ? 180.0 / 3.14159265358979323846 : 1.0;
    const char* unit = rot ? " deg" : c.motion_type == osim::MotionType::translational ? " m  " : "    ";
    say(g, fmt::format(
               "    {:<24} {:<13} default {:8.3f}{} range [{:.3f}, {:.3f}]{}{}{}", c.name,
               osim::motion_type_name(c.motion_type), c.default_value * k, unit, range_or_null_guard(c.range_min) * k,
               range_or_null_guard(c.range_max) * k, c.clamped ? " clamped" : "", c.locked ? " locked" : "",
               c.coupler >= 0 ? " coupled to " + m.coordinates[m.couplers[c.coupler].independents[0]].name : ""));
  }
  if (!m.markers.empty()) {
    std::string names;
    for (const auto& mk : m.markers) names += (names.empty() ? "" : " ") + mk.name;
    say(g, "  markers: " + names);
  }
  if (!m.muscles.empty()) {
    say(g, "  muscles:");
    for (const auto& mu : m.muscles) {
      say(g, fmt::format("    {:<24} {:<30} Fmax {:7.1f} N, {} path points{}", mu.name, mu.class_name,
                         mu.max_isometric_force, mu.points.size(),
                         mu.wraps.empty() ? "" : fmt::format(", {} wraps", mu.wraps.size())));
    }
  }
  for (const auto& w : m.wrap_objects) {
    say(g, fmt::format("  wrap object {} ({}) on {}", w.name, osim::wrap_type_name(w.type), m.bodies[w.body].name));
  }
  for (const auto& hg : hidden) {
    say(g, fmt::format("  geometry {} of body {} is hidden (visible=false): not drawn, fitted or measured",
                       hg["mesh_file"].get<std::string>(), hg["body"].get<std::string>()));
  }
  for (const auto& mg : missing) {
    warn(g, fmt::format("geometry {} of body {} not found", mg["mesh_file"].get<std::string>(),
                        mg["body"].get<std::string>()));
  }
  for (const auto& w : m.warnings) warn(g, w);
}

void info_table(const std::filesystem::path& file, const GlobalOptions& g) {
  const io::Table t = io::read_storage(file);
  // Without a model, the same decision `kinematics` makes, from the columns that look like
  // coordinate values.
  const osim::UnitsDecision units = osim::decide_angle_units(t, nullptr);
  const bool degrees = units.in_degrees;
  const std::string& reason = units.reason;
  const double start = t.rows() ? t.time.front() : 0.0, end = t.rows() ? t.time.back() : 0.0;
  const double rate = t.rows() > 1 && end > start ? static_cast<double>(t.rows() - 1) / (end - start) : 0.0;
  json header = json::object();
  for (const auto& [k, v] : t.header) header[k] = v;
  json j{{"file", file.string()}, {"name", t.name},   {"version", t.version},  {"data_type", t.data_type},
         {"header", header},      {"rows", t.rows()}, {"columns", t.labels},   {"time_start", start},
         {"time_end", end},       {"rate_hz", rate},  {"in_degrees", degrees}, {"units_decision", reason},
         {"warnings", t.warnings}};
  if (g.json) {
    print_json(j);
    return;
  }
  say(g, fmt::format("{}: table \"{}\" (version {}, {}), {} rows x {} columns", file.string(), t.name, t.version,
                     t.data_type, t.rows(), t.labels.size()));
  for (const auto& [k, v] : t.header) say(g, fmt::format("  {} = {}", k, v));
  say(g, fmt::format("  time {:.6g} .. {:.6g} s, {:.6g} Hz", start, end, rate));
  say(g, "  angles: " + reason);
  std::string labels;
  for (const auto& l : t.labels) labels += (labels.empty() ? "" : " ") + l;
  say(g, "  columns: " + labels);
  for (const auto& w : t.warnings) warn(g, w);
}

void info_trc(const std::filesystem::path& file, const GlobalOptions& g) {
  const io::MarkerTable t = io::read_trc(file);
  json j{{"file", file.string()},
         {"frames", t.time.size()},
         {"markers", t.markers},
         {"units", t.units},
         {"rate_hz", t.data_rate_hz},
         {"camera_rate_hz", t.camera_rate_hz},
         {"time_start", t.time.empty() ? 0.0 : t.time.front()},
         {"time_end", t.time.empty() ? 0.0 : t.time.back()},
         {"warnings", t.warnings}};
  if (g.json) {
    print_json(j);
    return;
  }
  say(g, fmt::format("{}: marker trajectories, {} frames at {:.6g} Hz, units {}, {} markers", file.string(),
                     t.time.size(), t.data_rate_hz, t.units, t.markers.size()));
  std::string names;
  for (const auto& n : t.markers) names += (names.empty() ? "" : " ") + n;
  say(g, "  markers: " + names);
  for (const auto& w : t.warnings) warn(g, w);
}

void info_mesh(const std::filesystem::path& file, const GlobalOptions& g) {
  const io::TriangleMesh mesh = io::read_mesh(file);
  const auto box = io::bounding_box(mesh);
  const Eigen::Vector3d lo = mesh.vertices.rows() ? Eigen::Vector3d(box.min()) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d hi = mesh.vertices.rows() ? Eigen::Vector3d(box.max()) : Eigen::Vector3d::Zero();
  json j{{"file", file.string()},
         {"vertices", mesh.vertices.rows()},
         {"triangles", mesh.triangles.rows()},
         {"has_normals", mesh.normals.rows() > 0},
         {"bounds_min", vec(lo)},
         {"bounds_max", vec(hi)}};
  if (g.json) {
    print_json(j);
    return;
  }
  say(g, fmt::format("{}: mesh, {} vertices, {} triangles{}, bounds [{:.4f} {:.4f} {:.4f}] .. [{:.4f} {:.4f} {:.4f}]",
                     file.string(), mesh.vertices.rows(), mesh.triangles.rows(), mesh.normals.rows() ? ", normals" : "",
                     lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z()));
}

}  // namespace

void add_info(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand(
      "info", "Describe a model (.osim), motion (.mot/.sto), marker (.trc) or mesh (.vtp/.stl/.obj) file");
  auto file = std::make_shared<std::filesystem::path>();
  cmd->add_option("FILE", *file, "The file to describe")->required();
  cmd->callback([file, &g] {
    const std::string ext = lower_extension(*file);
    if (!std::filesystem::exists(*file)) throw InputError(file->string(), "", "no such file");
    if (ext == ".osim") {
      info_model(*file, g);
    } else if (ext == ".mot" || ext == ".sto") {
      info_table(*file, g);
    } else if (ext == ".trc") {
      info_trc(*file, g);
    } else if (ext == ".vtp" || ext == ".stl" || ext == ".obj") {
      info_mesh(*file, g);
    } else {
      throw InputError(file->string(), "",
                       "unknown file type \"" + ext + "\" (expected .osim, .mot, .sto, .trc, .vtp, .stl or .obj)");
    }
  });
}

}  // namespace osimskin::app
