// The .osim reader's wrap objects and muscles: every ForceSet entry with a GeometryPath, its
// path points (fixed, conditional, moving) and its path wraps.
#include "osimskin/osim/model_reader.hpp"

#include <fmt/format.h>

#include "osimskin/osim/function_xml.hpp"

namespace osimskin::osim::model_reader {

namespace {

// What is wrong with a wrap object's sizes, or nullptr: those OpenSim refuses (a cylinder's or
// sphere's negative radius or length) and those no wrap can use (an ellipsoid radius or a torus
// radius that is not positive).
const char* wrap_size_problem(const WrapObject& w) {
  switch (w.type) {
    case WrapType::cylinder:
      return w.radius >= 0.0 && w.length >= 0.0 ? nullptr : "a cylinder's radius and length cannot be negative";
    case WrapType::sphere: return w.radius >= 0.0 ? nullptr : "a sphere's radius cannot be negative";
    case WrapType::ellipsoid:
      return w.dimensions.minCoeff() > 0.0 ? nullptr : "an ellipsoid needs three positive <dimensions>";
    case WrapType::torus:
      return w.inner_radius > 0.0 && w.outer_radius > 0.0 ? nullptr
                                                          : "a torus needs positive inner_radius and outer_radius";
  }
  return nullptr;
}

}  // namespace

void Reader::read_wrap_set(pugi::xml_node owner, int body, const std::string& owner_path) {
  for (auto w : objects(owner.child("WrapObjectSet")).children()) {
    const std::string_view type = w.name();
    WrapObject obj;
    obj.name = xml::name_of(w);
    if (type == "WrapCylinder") {
      obj.type = WrapType::cylinder;
    } else if (type == "WrapSphere") {
      obj.type = WrapType::sphere;
    } else if (type == "WrapEllipsoid") {
      obj.type = WrapType::ellipsoid;
    } else if (type == "WrapTorus") {
      obj.type = WrapType::torus;
    } else {
      m_.warnings.push_back("wrap object <" + std::string(type) + "> \"" + obj.name + "\" ignored (unsupported type)");
      unsupported_wraps_[obj.name] = type;
      continue;
    }
    ResolvedFrame f;
    f.body = body;
    if (!owner_path.empty()) {
      if (const auto parent = xml::child_text(w, "socket_frame"); parent && !parent->empty()) {
        f = resolve_frame(resolve_path(owner_path + "/" + obj.name, *parent), *parent, w);
      }
    }
    obj.body = f.body;
    obj.frame = f.in_body * transform_from_xyz(xml::child_vec3(doc_, w, "translation", Eigen::Vector3d::Zero()),
                                               xml::child_vec3(doc_, w, "xyz_body_rotation", Eigen::Vector3d::Zero()));
    obj.active = xml::child_bool(doc_, w, "active", true);
    obj.quadrant = xml::child_text(w, "quadrant").value_or("all");
    if (const auto side = parse_quadrant(obj.quadrant)) {
      obj.side = *side;
    } else {
      fail(w.child("quadrant"), "wrap object \"" + obj.name + "\": quadrant \"" + obj.quadrant +
                                    "\" is not one of all, x, +x, -x, y, +y, -y, z, +z, -z");
    }
    obj.radius = xml::child_double(doc_, w, "radius", 0.0);
    obj.length = xml::child_double(doc_, w, "length", 0.0);
    obj.dimensions = xml::child_vec3(doc_, w, "dimensions", Eigen::Vector3d::Zero());
    obj.inner_radius = xml::child_double(doc_, w, "inner_radius", 0.0);
    obj.outer_radius = xml::child_double(doc_, w, "outer_radius", 0.0);
    if (const char* problem = wrap_size_problem(obj)) fail(w, "wrap object \"" + obj.name + "\": " + problem);
    m_.wrap_objects.push_back(std::move(obj));
  }
}

// The body a BodySet entry's wrap objects are on; InputError if it has some and is not a body
// of the model (defensive: the body and joint readers refuse such bodies first today).
int Reader::wrap_body(pugi::xml_node b) const {
  const int bi = m_.body_index(xml::name_of(b));
  if (bi < 0 && objects(b.child("WrapObjectSet")).first_child()) {
    fail(b.child("WrapObjectSet"),
         "wrap objects on body \"" + xml::name_of(b) + "\", which is not a body of the model");
  }
  return bi;
}

void Reader::read_wrap_objects() {
  if (m_.layout_4x) {
    if (const auto g = model_node_.child("Ground")) read_wrap_set(g, 0, "/ground");
    for (auto b : objects(model_node_.child("BodySet")).children("Body")) {
      const std::string name = xml::name_of(b);
      read_wrap_set(b, wrap_body(b), "/bodyset/" + name);
    }
  } else {
    for (auto b : objects(model_node_.child("BodySet")).children("Body")) read_wrap_set(b, wrap_body(b), "");
  }
}

PathPoint Reader::read_path_point(pugi::xml_node p, const std::string& owner_path) {
  PathPoint pt;
  pt.name = xml::name_of(p);
  const std::string type = p.name();
  const std::string path = owner_path + "/" + pt.name;
  const ResolvedFrame f = attachment(p, path);
  pt.body = f.body;
  pt.frame = f.in_body;
  pt.location = xml::child_vec3(doc_, p, "location", Eigen::Vector3d::Zero());
  if (type == "PathPoint") {
    pt.kind = PathPointKind::fixed;
  } else if (type == "ConditionalPathPoint") {
    pt.kind = PathPointKind::conditional;
    std::string coord = xml::child_text(p, "socket_coordinate").value_or("");
    if (coord.empty()) coord = xml::child_text(p, "coordinate").value_or("");
    if (coord.empty()) fail(p, "ConditionalPathPoint without <socket_coordinate> (4.x) or <coordinate> (3.x)");
    pt.coordinate = coordinate_from_socket(p, coord);
    const auto range = xml::child_doubles(doc_, p, "range");
    if (range.size() != 2) fail(p, "ConditionalPathPoint needs <range> with two numbers");
    pt.range_min = range[0];
    pt.range_max = range[1];
  } else if (type == "MovingPathPoint") {
    pt.kind = PathPointKind::moving;
    static const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      const std::string loc = std::string(axes[i]) + "_location";
      auto fn = read_function_property(doc_, p, loc.c_str());
      if (!fn) continue;  // OpenSim keeps the fixed <location> component then
      std::string coord = xml::child_text(p, ("socket_" + std::string(axes[i]) + "_coordinate").c_str()).value_or("");
      if (coord.empty()) coord = xml::child_text(p, (std::string(axes[i]) + "_coordinate").c_str()).value_or("");
      if (coord.empty()) fail(p, "MovingPathPoint has " + loc + " but no coordinate for it");
      pt.moving[i] = std::move(fn);
      pt.moving_coordinates[i] = coordinate_from_socket(p, coord);
      // MovingPathPoint::getLocation clamps the coordinate to its range before evaluating.
      pt.moving_min[i] = m_.coordinates[pt.moving_coordinates[i]].range_min;
      pt.moving_max[i] = m_.coordinates[pt.moving_coordinates[i]].range_max;
    }
  } else {
    fail(p, "unsupported path point type <" + type + "> (expected PathPoint, ConditionalPathPoint or MovingPathPoint)");
  }
  return pt;
}

// A PathWrap of muscle m (its points already read): the wrap object it names (the first of
// that name, as OpenSim's lookup finds it), its method and its 1-based point range.
PathWrap Reader::read_path_wrap(pugi::xml_node w, const Muscle& m) const {
  PathWrap pw;
  const std::string label = "muscle \"" + m.name + "\", PathWrap \"" + xml::name_of(w) + "\": ";
  pw.wrap_object = xml::child_text(w, "wrap_object").value_or("");
  for (std::size_t k = 0; k < m_.wrap_objects.size() && pw.wrap_index < 0; ++k) {
    if (m_.wrap_objects[k].name == pw.wrap_object) pw.wrap_index = static_cast<int>(k);
  }
  if (pw.wrap_index < 0) {
    const auto skipped = unsupported_wraps_.find(pw.wrap_object);
    fail(w.child("wrap_object") ? w.child("wrap_object") : w,
         label + "wrap object \"" + pw.wrap_object + "\" " +
             (skipped == unsupported_wraps_.end()
                  ? std::string("is not a wrap object of the model")
                  : "is a " + skipped->second +
                        ", which osimskin does not compute (OpenSim 4.6 computes WrapCylinder, "
                        "WrapSphere, WrapEllipsoid and WrapTorus; it removed the *Obst types)"));
  }
  pw.method = xml::child_text(w, "method").value_or("hybrid");
  if (const auto method = parse_wrap_method(pw.method)) {
    pw.method_kind = *method;
  } else {
    fail(w.child("method"), label + "method \"" + pw.method + "\" is not hybrid, midpoint or axial");
  }
  const auto range = xml::child_doubles(doc_, w, "range");
  if (range.size() == 2) {
    pw.range_begin = static_cast<int>(range[0]);
    pw.range_end = static_cast<int>(range[1]);
  }
  const int points = static_cast<int>(m.points.size());
  if (pw.range_begin > points || pw.range_end > points) {
    fail(w.child("range"),
         label + fmt::format("range {} {} goes past the path's {} points", pw.range_begin, pw.range_end, points));
  }
  return pw;
}

void Reader::read_forces() {
  std::map<std::string, int> ignored;
  for (auto f : objects(model_node_.child("ForceSet")).children()) {
    const auto gp = f.child("GeometryPath");
    if (!gp) {
      ++ignored[f.name()];
      continue;
    }
    Muscle m;
    m.name = xml::name_of(f);
    m.class_name = f.name();
    if (m_.muscle_index(m.name) >= 0) fail(f, "duplicate force name \"" + m.name + "\"");
    m.max_isometric_force =
        xml::child_double(doc_, f, "max_isometric_force", xml::child_double(doc_, f, "optimal_force", 0.0));
    m.optimal_fiber_length = xml::child_double(doc_, f, "optimal_fiber_length", 0.0);
    m.tendon_slack_length = xml::child_double(doc_, f, "tendon_slack_length", 0.0);
    m.pennation_angle =
        xml::child_double(doc_, f, "pennation_angle_at_optimal", xml::child_double(doc_, f, "pennation_angle", 0.0));
    m.applies_force = xml::child_bool(doc_, f, "appliesForce", !xml::child_bool(doc_, f, "isDisabled", false));
    const std::string path =
        "/forceset/" + m.name + "/" + (xml::name_of(gp).empty() ? "geometrypath" : xml::name_of(gp));
    for (auto p : objects(gp.child("PathPointSet")).children()) m.points.push_back(read_path_point(p, path));
    if (m.points.size() < 2)
      fail(gp, "a muscle path needs at least two path points, found " + std::to_string(m.points.size()));
    for (auto w : objects(gp.child("PathWrapSet")).children("PathWrap")) m.wraps.push_back(read_path_wrap(w, m));
    m_.muscles.push_back(std::move(m));
  }
  for (const auto& [type, n] : ignored) {
    m_.warnings.push_back(fmt::format("ForceSet: {} {} read but not used (no geometry path)", n, type));
  }
}

}  // namespace osimskin::osim::model_reader
