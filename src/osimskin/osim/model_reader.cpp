// Reads OpenSim .osim files into osim::Model: the order of the steps, component paths and frames,
// and the public entry points. The steps themselves are in model_reader_*.cpp (see
// model_reader.hpp).
//
// Two layouts exist (see ../shared/data/README.md):
//  - 4.x: <Ground>, <BodySet>, <JointSet> whose joints name their frames by socket paths, with
//    <frames> of PhysicalOffsetFrames; coordinates inside the joints; no motion_type.
//  - 3.x and 2.x (20302/20303): ground is a <Body>; each <Joint> sits inside its child body with
//    parent_body, location_in_parent, orientation_in_parent, location, orientation; coordinates
//    in a CoordinateSet with motion_type.
// The Version attribute does not pin the layout, so the layout is decided by structure.
#include "osimskin/osim/model_reader.hpp"

#include <fmt/format.h>

#include "osimskin/core/error.hpp"

namespace osimskin::osim {

namespace model_reader {

// ----------------------------------------------------------------------------------------------
// Component paths (4.x sockets)

std::vector<std::string> split_path(std::string_view path) {
  std::vector<std::string> parts;
  std::size_t i = 0;
  while (i <= path.size()) {
    const std::size_t j = path.find('/', i);
    const std::size_t end = j == std::string_view::npos ? path.size() : j;
    if (end > i) parts.emplace_back(path.substr(i, end - i));
    if (j == std::string_view::npos) break;
    i = j + 1;
  }
  return parts;
}

// Resolves `path` (absolute, or relative to the component at `owner`) to a normalized absolute
// path; "" if it climbs above the root.
std::string resolve_path(const std::string& owner, std::string_view path) {
  std::vector<std::string> parts;
  if (path.empty() || path.front() != '/') parts = split_path(owner);
  for (auto& p : split_path(path)) {
    if (p == ".") continue;
    if (p == "..") {
      if (parts.empty()) return {};
      parts.pop_back();
      continue;
    }
    parts.push_back(std::move(p));
  }
  std::string out;
  for (const auto& p : parts) out += "/" + p;
  return out.empty() ? "/" : out;
}

std::string last_segment(std::string_view path) {
  const auto parts = split_path(path);
  return parts.empty() ? std::string() : parts.back();
}

// ----------------------------------------------------------------------------------------------
// The steps

void Reader::read() {
  const auto root = doc_.doc.child("OpenSimDocument");
  pugi::xml_node model_node = root ? root.child("Model") : doc_.doc.child("Model");
  if (!model_node) {
    const auto first = doc_.doc.first_child();
    if (first) xml::fail(doc_, first, "expected an OpenSim model: <OpenSimDocument><Model>...</Model>");
    throw_in_file(doc_.file, "expected an OpenSim model: <OpenSimDocument><Model>...</Model>, found no element");
  }
  model_node_ = model_node;
  m_.version = root ? root.attribute("Version").as_int(0) : 0;
  m_.name = xml::name_of(model_node);
  m_.credits = xml::child_text(model_node, "credits").value_or("");
  m_.gravity = xml::child_vec3(doc_, model_node, "gravity", m_.gravity);
  if (const auto units = xml::child_text(model_node, "length_units");
      units && !units->empty() && *units != "meters" && *units != "m" && *units != "Unassigned") {
    xml::fail(doc_, model_node.child("length_units"),
              "length_units \"" + *units + "\" is not supported (expected meters)");
  }
  m_.layout_4x = static_cast<bool>(model_node.child("Ground")) || static_cast<bool>(model_node.child("JointSet"));

  if (m_.layout_4x) {
    read_bodies_4x();
    read_joints_4x();
  } else {
    read_bodies_and_joints_3x();
  }
  order_joints();
  resolve_geometry();
  read_constraints();
  read_markers();
  read_wrap_objects();
  read_forces();
  note_unused();
}

// ----------------------------------------------------------------------------------------------
// Frames

void Reader::declare_body_frame(const std::string& path, pugi::xml_node node, int body) {
  FrameDecl d;
  d.node = node;
  d.body = body;
  frames_[path] = d;
}

void Reader::declare_offset_frame(const std::string& owner_path, pugi::xml_node frame) {
  const std::string name = xml::name_of(frame);
  if (name.empty()) fail(frame, "a frame needs a name attribute");
  const std::string path = owner_path + "/" + name;
  FrameDecl d;
  d.node = frame;
  const auto parent = xml::child_text(frame, "socket_parent");
  if (!parent || parent->empty()) fail(frame, "missing <socket_parent> (the frame this offset frame is attached to)");
  d.parent_path = resolve_path(path, *parent);
  d.offset = transform_from_xyz(xml::child_vec3(doc_, frame, "translation", Eigen::Vector3d::Zero()),
                                xml::child_vec3(doc_, frame, "orientation", Eigen::Vector3d::Zero()));
  frames_[path] = d;
  collect_attached_geometry(frame, path);
}

// Finds a frame by path as OpenSim would; falls back to a unique frame with the same last name
// (old 4.0 files use bare names), with a warning.
const std::string* Reader::find_frame(const std::string& path, std::string_view as_written, pugi::xml_node context) {
  if (auto it = frames_.find(path); it != frames_.end()) return &it->first;
  const std::string name = last_segment(as_written);
  const std::string* match = nullptr;
  int count = 0;
  for (const auto& [p, d] : frames_) {
    if (last_segment(p) == name) {
      match = &p;
      ++count;
    }
  }
  if (count == 1) {
    m_.warnings.push_back("frame path \"" + std::string(as_written) + "\" at " + xml::where(doc_, context) +
                          " resolved by name to " + *match);
    return match;
  }
  return nullptr;
}

ResolvedFrame Reader::resolve_frame(const std::string& path, std::string_view as_written, pugi::xml_node context,
                                    int depth) {
  if (auto it = resolved_.find(path); it != resolved_.end()) return it->second;
  const std::string* key = find_frame(path, as_written, context);
  if (!key)
    fail(context,
         "socket path \"" + std::string(as_written) + "\" names no frame in the model (resolved to \"" + path + "\")");
  if (auto it = resolved_.find(*key); it != resolved_.end()) return it->second;
  if (depth > 64) fail(context, "frames form a cycle through \"" + *key + "\"");
  const FrameDecl& d = frames_.at(*key);
  ResolvedFrame r;
  if (d.body >= 0) {
    r.body = d.body;
  } else {
    const ResolvedFrame parent = resolve_frame(d.parent_path, d.parent_path, d.node, depth + 1);
    r.body = parent.body;
    r.in_body = parent.in_body * d.offset;
  }
  resolved_[*key] = r;
  return r;
}

// A socket given as a path relative to `owner_path`.
ResolvedFrame Reader::socket_frame(pugi::xml_node node, const char* socket, const std::string& owner_path) {
  const auto text = xml::child_text(node, socket);
  if (!text || text->empty()) fail(node, std::string("missing <") + socket + ">");
  return resolve_frame(resolve_path(owner_path, *text), *text, node.child(socket));
}

// What a marker or a path point is attached to. 4.x: socket_parent_frame path; 3.x: <body> name.
ResolvedFrame Reader::attachment(pugi::xml_node node, const std::string& owner_path) {
  if (node.child("socket_parent_frame")) return socket_frame(node, "socket_parent_frame", owner_path);
  if (node.child("socket_parent")) return socket_frame(node, "socket_parent", owner_path);
  const auto body = xml::child_text(node, "body");
  if (!body || body->empty()) fail(node, "missing <socket_parent_frame> (4.x) or <body> (3.x)");
  int bi = m_.body_index(*body);
  if (bi < 0 && (*body == "ground" || *body == "Ground")) bi = 0;
  if (bi < 0) fail(node.child("body"), "body \"" + *body + "\" is not a body of the model");
  ResolvedFrame f;
  f.body = bi;
  return f;
}

// A coordinate named by a socket path (4.x) or by its name (3.x).
int Reader::coordinate_from_socket(pugi::xml_node node, const std::string& path_or_name) {
  const std::string name = last_segment(path_or_name);
  const int ci = m_.coordinate_index(name);
  if (ci < 0) fail(node, "\"" + path_or_name + "\" names no coordinate of the model");
  return ci;
}

// Warnings for the model-level sets that hold elements osimskin reads but does not use.
void Reader::note_unused() {
  static const std::set<std::string_view> used = {
      "Ground",        "BodySet",  "JointSet",      "ConstraintSet",     "MarkerSet",
      "ForceSet",      "credits",  "publications",  "length_units",      "force_units",
      "gravity",       "defaults", "components",    "assembly_accuracy", "ContactGeometrySet",
      "ControllerSet", "ProbeSet", "validationLog", "ComponentSet"};
  for (auto c : model_node_.children()) {
    if (c.type() != pugi::node_element) continue;
    const std::string_view name = c.name();
    if (name == "ContactGeometrySet" || name == "ControllerSet" || name == "ProbeSet" || name == "ComponentSet") {
      std::size_t n = 0;
      for (auto o : objects(c).children()) n += o.type() == pugi::node_element ? 1 : 0;
      if (n > 0) m_.warnings.push_back(fmt::format("{}: {} element(s) read but not used", name, n));
    }
  }
}

}  // namespace model_reader

void add_marker_set(Model& model, const std::filesystem::path& file) {
  const auto doc = xml::load(file);
  const pugi::xml_node set = xml::root_data_element(*doc, "MarkerSet", model.warnings);
  for (auto mk : set.child("objects").children("Marker")) {
    Marker marker;
    marker.name = xml::name_of(mk);
    std::string body = xml::child_text(mk, "socket_parent_frame").value_or("");
    if (body.empty()) body = xml::child_text(mk, "body").value_or("");
    const auto slash = body.rfind('/');
    const std::string body_name = slash == std::string::npos ? body : body.substr(slash + 1);
    marker.body = model.body_index(body_name);
    if (marker.body < 0 && (body_name == "ground" || body_name == "Ground")) marker.body = 0;
    if (marker.body < 0)
      xml::fail(
          *doc, mk,
          "marker \"" + marker.name + "\" is on \"" + body + "\", which is not a body of model \"" + model.name + "\"");
    marker.location = xml::child_vec3(*doc, mk, "location", Eigen::Vector3d::Zero());
    marker.fixed = xml::child_bool(*doc, mk, "fixed", false);
    // As Model::updateMarkerSet: a marker of the same name is replaced, others are added.
    if (const int existing = model.marker_index(marker.name); existing >= 0) {
      model.markers[existing] = std::move(marker);
    } else {
      model.markers.push_back(std::move(marker));
    }
  }
}

Model parse_model(std::string xml_text, const std::filesystem::path& name_for_errors) {
  const auto doc = xml::parse(std::move(xml_text), name_for_errors);
  Model model;
  model.file = name_for_errors;
  model_reader::Reader(*doc, model).read();
  return model;
}

Model read_model(const std::filesystem::path& file) {
  const auto doc = xml::load(file);
  Model model;
  model.file = file;
  model_reader::Reader(*doc, model).read();
  return model;
}

}  // namespace osimskin::osim
