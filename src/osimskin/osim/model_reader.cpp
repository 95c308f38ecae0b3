// Reads OpenSim .osim files into osim::Model.
//
// Two layouts exist (see ../shared/data/README.md):
//  - 4.x: <Ground>, <BodySet>, <JointSet> whose joints name their frames by socket paths, with
//    <frames> of PhysicalOffsetFrames; coordinates inside the joints; no motion_type.
//  - 3.x and 2.x (20302/20303): ground is a <Body>; each <Joint> sits inside its child body with
//    parent_body, location_in_parent, orientation_in_parent, location, orientation; coordinates
//    in a CoordinateSet with motion_type.
// The Version attribute does not pin the layout, so the layout is decided by structure.
#include <algorithm>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/io/xml.hpp"
#include "osimskin/osim/function_xml.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::osim {

namespace {

using xml::Document;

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

// What is wrong with a wrap object's sizes, or nullptr: those OpenSim refuses (a cylinder's or
// sphere's negative radius or length) and those no wrap can use (an ellipsoid radius or a torus
// radius that is not positive).
const char* wrap_size_problem(const WrapObject& w) {
  switch (w.type) {
    case WrapType::cylinder: return w.radius >= 0.0 && w.length >= 0.0 ? nullptr : "a cylinder's radius and length cannot be negative";
    case WrapType::sphere: return w.radius >= 0.0 ? nullptr : "a sphere's radius cannot be negative";
    case WrapType::ellipsoid: return w.dimensions.minCoeff() > 0.0 ? nullptr : "an ellipsoid needs three positive <dimensions>";
    case WrapType::torus:
      return w.inner_radius > 0.0 && w.outer_radius > 0.0 ? nullptr : "a torus needs positive inner_radius and outer_radius";
  }
  return nullptr;
}

std::string last_segment(std::string_view path) {
  const auto parts = split_path(path);
  return parts.empty() ? std::string() : parts.back();
}

// A frame declared in the file, before it is resolved to (body, offset).
struct FrameDecl {
  pugi::xml_node node;
  int body = -1;                 // set for bodies and ground
  std::string parent_path;       // offset frames: absolute path of the parent frame
  RigidTransform offset;         // offset frames: X_parent_frame
};

struct ResolvedFrame {
  int body = 0;
  RigidTransform in_body;
};

class Reader {
 public:
  Reader(const Document& doc, Model& model) : doc_(doc), m_(model) {}

  void read() {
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
    if (const auto units = xml::child_text(model_node, "length_units"); units && !units->empty() &&
                                                                      *units != "meters" && *units != "m" &&
                                                                      *units != "Unassigned") {
      xml::fail(doc_, model_node.child("length_units"), "length_units \"" + *units + "\" is not supported (expected meters)");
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

 private:
  const Document& doc_;
  Model& m_;
  pugi::xml_node model_node_;

  std::map<std::string, FrameDecl> frames_;          // absolute path -> declaration
  std::map<std::string, std::string> unsupported_wraps_;  // wrap objects skipped: name -> type
  std::map<std::string, ResolvedFrame> resolved_;    // cache
  struct PendingGeometry {
    pugi::xml_node node;
    std::string owner_path;  // the frame that lists it in attached_geometry (3.x: body path)
    bool legacy = false;     // 3.x VisibleObject: offset and scale already known
    MeshGeometry geometry;
    int body = -1;
  };
  std::vector<PendingGeometry> pending_geometry_;
  struct PendingJoint {
    pugi::xml_node node;
    std::string path;
    std::string parent_frame, child_frame;  // absolute paths (4.x)
  };
  std::vector<PendingJoint> pending_joints_;
  // Per CustomJoint coordinate, its motion type as OpenSim derives it from the axes (read_spatial_transform).
  enum class MotionKind { undefined, rotational, translational, coupled };
  std::map<int, MotionKind> custom_motion_;
  std::set<int> rotation_driving_;  // CustomJoint coordinates that turn a rotation axis

  [[noreturn]] void fail(pugi::xml_node node, const std::string& message) const { xml::fail(doc_, node, message); }

  static pugi::xml_node objects(pugi::xml_node set) {
    if (!set) return {};
    if (const auto o = set.child("objects")) return o;
    return {};
  }

  // --------------------------------------------------------------------------------------------
  // Frames

  void declare_body_frame(const std::string& path, pugi::xml_node node, int body) {
    FrameDecl d;
    d.node = node;
    d.body = body;
    frames_[path] = d;
  }

  void declare_offset_frame(const std::string& owner_path, pugi::xml_node frame) {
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
  const std::string* find_frame(const std::string& path, std::string_view as_written, pugi::xml_node context) {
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

  ResolvedFrame resolve_frame(const std::string& path, std::string_view as_written, pugi::xml_node context,
                              int depth = 0) {
    if (auto it = resolved_.find(path); it != resolved_.end()) return it->second;
    const std::string* key = find_frame(path, as_written, context);
    if (!key) fail(context, "socket path \"" + std::string(as_written) + "\" names no frame in the model (resolved to \"" + path + "\")");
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
  ResolvedFrame socket_frame(pugi::xml_node node, const char* socket, const std::string& owner_path) {
    const auto text = xml::child_text(node, socket);
    if (!text || text->empty()) fail(node, std::string("missing <") + socket + ">");
    return resolve_frame(resolve_path(owner_path, *text), *text, node.child(socket));
  }

  // --------------------------------------------------------------------------------------------
  // Bodies

  Body read_body_common(pugi::xml_node b) {
    Body body;
    body.name = xml::name_of(b);
    if (body.name.empty()) fail(b, "a body needs a name attribute");
    body.mass = xml::child_double(doc_, b, "mass", 0.0);
    body.mass_center = xml::child_vec3(doc_, b, "mass_center", Eigen::Vector3d::Zero());
    if (const auto in = b.child("inertia")) {
      const auto v = xml::doubles_of(doc_, in);
      if (v.size() == 6) {
        body.inertia << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
      } else if (!v.empty()) {
        fail(in, "expected six numbers (Ixx Iyy Izz Ixy Ixz Iyz)");
      }
    } else {
      const double xx = xml::child_double(doc_, b, "inertia_xx", 0), yy = xml::child_double(doc_, b, "inertia_yy", 0),
                   zz = xml::child_double(doc_, b, "inertia_zz", 0), xy = xml::child_double(doc_, b, "inertia_xy", 0),
                   xz = xml::child_double(doc_, b, "inertia_xz", 0), yz = xml::child_double(doc_, b, "inertia_yz", 0);
      body.inertia << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    }
    return body;
  }

  void collect_attached_geometry(pugi::xml_node frame, const std::string& frame_path) {
    for (auto g : frame.child("attached_geometry").children()) {
      if (std::string_view(g.name()) != "Mesh") continue;  // Brick, Sphere, FrameGeometry...: not meshes
      PendingGeometry p;
      p.node = g;
      p.owner_path = frame_path;
      pending_geometry_.push_back(p);
    }
  }

  // 3.x/2.x: VisibleObject with geometry_files (2.x) or GeometrySet of DisplayGeometry (3.x).
  void collect_visible_object(pugi::xml_node body_node, int body) {
    const auto vo = body_node.child("VisibleObject");
    if (!vo) return;
    const Eigen::Vector3d vo_scale = xml::child_vec3(doc_, vo, "scale_factors", Eigen::Vector3d::Ones());
    const auto vo_transform = xml::child_doubles(doc_, vo, "transform");
    RigidTransform vo_x;
    if (vo_transform.size() == 6) {
      vo_x = transform_from_xyz({vo_transform[3], vo_transform[4], vo_transform[5]},
                                {vo_transform[0], vo_transform[1], vo_transform[2]});
    }
    auto add = [&](pugi::xml_node node, const std::string& file, const Eigen::Vector3d& scale, const RigidTransform& x) {
      PendingGeometry p;
      p.node = node;
      p.legacy = true;
      p.body = body;
      p.geometry.mesh_file = file;
      p.geometry.scale_factors = scale;
      p.geometry.offset = x;
      // OpenSim 4 turns a DisplayGeometry's display_preference into Appearance's representation,
      // and representation 0 into visible = false.
      p.geometry.visible = std::string_view(node.name()) != "DisplayGeometry" || !node.child("display_preference") ||
                           xml::child_double(doc_, node, "display_preference", 4.0) != 0.0;
      pending_geometry_.push_back(p);
    };
    bool any = false;
    for (auto dg : objects(vo.child("GeometrySet")).children("DisplayGeometry")) {
      const auto file = xml::child_text(dg, "geometry_file").value_or("");
      if (file.empty()) continue;
      const Eigen::Vector3d s = xml::child_vec3(doc_, dg, "scale_factors", Eigen::Vector3d::Ones());
      const auto t = xml::child_doubles(doc_, dg, "transform");
      RigidTransform x;
      if (t.size() == 6) x = transform_from_xyz({t[3], t[4], t[5]}, {t[0], t[1], t[2]});
      add(dg, file, vo_scale.cwiseProduct(s), vo_x * x);
      any = true;
    }
    if (!any) {
      for (const auto& file : xml::child_words(vo, "geometry_files")) add(vo, file, vo_scale, vo_x);
    }
  }

  void read_bodies_4x() {
    const auto ground = model_node_.child("Ground");
    Body g;
    g.name = ground ? xml::name_of(ground) : "ground";
    if (g.name.empty()) g.name = "ground";
    m_.bodies.push_back(g);
    declare_body_frame("/ground", ground, 0);
    if (ground) collect_attached_geometry(ground, "/ground");
    for (auto b : objects(model_node_.child("BodySet")).children()) {
      if (std::string_view(b.name()) != "Body") {
        fail(b, std::string("unsupported body type <") + b.name() + "> (expected <Body>)");
      }
      Body body = read_body_common(b);
      if (m_.body_index(body.name) >= 0) fail(b, "duplicate body name \"" + body.name + "\"");
      const int index = static_cast<int>(m_.bodies.size());
      m_.bodies.push_back(std::move(body));
      const std::string path = "/bodyset/" + m_.bodies.back().name;
      declare_body_frame(path, b, index);
      collect_attached_geometry(b, path);
      for (auto c : b.child("components").children("PhysicalOffsetFrame")) declare_offset_frame(path, c);
    }
    // Frames declared on the model itself (<components>) live at /<name>.
    for (auto c : model_node_.child("components").children("PhysicalOffsetFrame")) declare_offset_frame("", c);
    // Joint frames must be declared before any socket is resolved.
    for (auto j : objects(model_node_.child("JointSet")).children()) {
      const std::string name = xml::name_of(j);
      if (name.empty()) fail(j, "a joint needs a name attribute");
      const std::string path = "/jointset/" + name;
      for (auto f : j.child("frames").children("PhysicalOffsetFrame")) declare_offset_frame(path, f);
      PendingJoint p;
      p.node = j;
      p.path = path;
      pending_joints_.push_back(p);
    }
  }

  // --------------------------------------------------------------------------------------------
  // Joints

  static bool known_joint(std::string_view type) {
    static const std::set<std::string_view> known = {"CustomJoint", "PinJoint", "WeldJoint", "SliderJoint",
                                                     "UniversalJoint", "BallJoint", "FreeJoint", "PlanarJoint",
                                                     "GimbalJoint"};
    return known.count(type) > 0;
  }

  void check_joint_type(pugi::xml_node j) {
    const std::string_view type = j.name();
    if (type == "EllipsoidJoint" || type == "ScapulothoracicJoint" || type == "ConstantCurvatureJoint") {
      fail(j, std::string(type) + " is not supported (supported joints: CustomJoint, PinJoint, WeldJoint, SliderJoint, "
                                  "UniversalJoint, BallJoint, FreeJoint, PlanarJoint, GimbalJoint)");
    }
    if (!known_joint(type)) {
      fail(j, "unknown joint type <" + std::string(type) + "> (supported joints: CustomJoint, PinJoint, WeldJoint, "
                                                           "SliderJoint, UniversalJoint, BallJoint, FreeJoint, PlanarJoint, GimbalJoint)");
    }
    if (xml::child_bool(doc_, j, "reverse", false)) {
      fail(j.child("reverse"), "reversed joints (<reverse>true</reverse>) are not supported");
    }
  }

  Coordinate read_coordinate(pugi::xml_node c, int joint_index) {
    Coordinate coord;
    coord.name = xml::name_of(c);
    if (coord.name.empty()) fail(c, "a coordinate needs a name attribute");
    if (m_.coordinate_index(coord.name) >= 0) fail(c, "duplicate coordinate name \"" + coord.name + "\"");
    coord.joint = joint_index;
    coord.default_value = xml::child_double(doc_, c, "default_value", 0.0);
    const auto range = xml::child_doubles(doc_, c, "range");
    if (range.size() == 2) {
      coord.range_min = std::min(range[0], range[1]);
      coord.range_max = std::max(range[0], range[1]);
    } else if (!range.empty()) {
      fail(c.child("range"), "expected two numbers (min max)");
    }
    coord.clamped = xml::child_bool(doc_, c, "clamped", false);
    coord.locked = xml::child_bool(doc_, c, "locked", false);
    // A 3.x <motion_type> is ignored, as in OpenSim 4.x: the joint decides (below).
    return coord;
  }

  // Reads the joint at `j` once its parent and child frames are known.
  void read_joint(pugi::xml_node j, const ResolvedFrame& parent, const ResolvedFrame& child, pugi::xml_node coord_parent) {
    check_joint_type(j);
    Joint joint;
    joint.name = xml::name_of(j);
    if (joint.name.empty()) {
      // Old files leave joints unnamed; OpenSim names them after nothing, we after the child.
      joint.name = m_.bodies[child.body].name + "_joint";
      m_.warnings.push_back("unnamed joint at " + xml::where(doc_, j) + " named \"" + joint.name + "\"");
    }
    if (m_.joint_index(joint.name) >= 0) fail(j, "duplicate joint name \"" + joint.name + "\"");
    const std::string type = j.name();
    joint.parent_body = parent.body;
    joint.child_body = child.body;
    joint.parent_offset = parent.in_body;
    joint.child_offset = child.in_body;
    if (child.body == 0) fail(j, "a joint's child frame cannot be ground");
    if (child.body == parent.body) fail(j, "a joint's parent and child frames are on the same body");
    const int joint_index = static_cast<int>(m_.joints.size());

    std::vector<int> coords;
    std::vector<bool> translational_flag;
    for (auto c : coord_parent.children("Coordinate")) {
      coords.push_back(static_cast<int>(m_.coordinates.size()));
      m_.coordinates.push_back(read_coordinate(c, joint_index));
    }
    joint.coordinates = coords;
    auto axis = [](double x, double y, double z) { return Eigen::Vector3d(x, y, z); };
    auto need = [&](std::size_t n) {
      if (coords.size() != n) {
        fail(j, type + " needs " + std::to_string(n) + " coordinate" + (n == 1 ? "" : "s") + ", found " +
                    std::to_string(coords.size()));
      }
    };
    auto set_rot = [&](int slot, const Eigen::Vector3d& a, int coord) {
      joint.rotations[slot].axis = a;
      joint.rotations[slot].coordinate = coords[coord];
      m_.coordinates[coords[coord]].motion_type = MotionType::rotational;
    };
    auto set_trans = [&](int slot, const Eigen::Vector3d& a, int coord) {
      joint.translations[slot].axis = a;
      joint.translations[slot].coordinate = coords[coord];
      m_.coordinates[coords[coord]].motion_type = MotionType::translational;
      m_.coordinates[coords[coord]].angular = false;
    };
    if (type == "CustomJoint") {
      joint.type = JointType::custom;
      read_spatial_transform(j, joint);
      for (const int ci : coords) {
        // A coordinate no axis follows (Undefined in OpenSim) is, like a coupled one, never
        // converted from degrees.
        const auto it = custom_motion_.find(ci);
        const MotionKind kind = it == custom_motion_.end() ? MotionKind::undefined : it->second;
        m_.coordinates[ci].angular = rotation_driving_.count(ci) > 0 ||
                                     (kind == MotionKind::undefined && m_.coordinates[ci].angular);
        m_.coordinates[ci].motion_type = kind == MotionKind::rotational      ? MotionType::rotational
                                         : kind == MotionKind::translational ? MotionType::translational
                                                                             : MotionType::coupled;
      }
    } else if (type == "PinJoint") {
      joint.type = JointType::pin;
      need(1);
      set_rot(0, axis(0, 0, 1), 0);
    } else if (type == "SliderJoint") {
      joint.type = JointType::slider;
      need(1);
      set_trans(0, axis(1, 0, 0), 0);
    } else if (type == "WeldJoint") {
      joint.type = JointType::weld;
      need(0);
    } else if (type == "UniversalJoint") {
      joint.type = JointType::universal;
      need(2);
      set_rot(0, axis(1, 0, 0), 0);
      set_rot(1, axis(0, 1, 0), 1);
    } else if (type == "BallJoint" || type == "GimbalJoint") {
      joint.type = type == "BallJoint" ? JointType::ball : JointType::gimbal;
      need(3);
      set_rot(0, axis(1, 0, 0), 0);
      set_rot(1, axis(0, 1, 0), 1);
      set_rot(2, axis(0, 0, 1), 2);
    } else if (type == "FreeJoint") {
      joint.type = JointType::free;
      need(6);
      set_rot(0, axis(1, 0, 0), 0);
      set_rot(1, axis(0, 1, 0), 1);
      set_rot(2, axis(0, 0, 1), 2);
      set_trans(0, axis(1, 0, 0), 3);
      set_trans(1, axis(0, 1, 0), 4);
      set_trans(2, axis(0, 0, 1), 5);
    } else if (type == "PlanarJoint") {
      joint.type = JointType::planar;
      need(3);
      set_rot(0, axis(0, 0, 1), 0);
      set_trans(0, axis(1, 0, 0), 1);
      set_trans(1, axis(0, 1, 0), 2);
    }
    m_.bodies[child.body].joint = joint_index;
    m_.joints.push_back(std::move(joint));
  }

  void read_spatial_transform(pugi::xml_node j, Joint& joint) {
    const auto st = j.child("SpatialTransform");
    if (!st) fail(j, "CustomJoint without <SpatialTransform>");
    static const char* names[6] = {"rotation1", "rotation2", "rotation3", "translation1", "translation2", "translation3"};
    std::array<pugi::xml_node, 6> axes{};
    int unnamed = 0;
    for (auto ta : st.children("TransformAxis")) {
      const std::string name = xml::name_of(ta);
      int slot = -1;
      for (int i = 0; i < 6; ++i) {
        if (name == names[i]) slot = i;
      }
      if (slot < 0) slot = unnamed;  // unnamed axes are positional
      ++unnamed;
      if (slot >= 6) fail(ta, "a SpatialTransform has six TransformAxis elements at most");
      axes[slot] = ta;
    }
    for (int i = 0; i < 6; ++i) {
      TransformAxis& out = i < 3 ? joint.rotations[i] : joint.translations[i - 3];
      const auto ta = axes[i];
      if (!ta) {
        out.axis = Eigen::Vector3d::Unit(i % 3);
        continue;
      }
      Eigen::Vector3d a = xml::child_vec3(doc_, ta, "axis", Eigen::Vector3d::Unit(i % 3));
      if (a.norm() < 1e-12) fail(ta.child("axis"), "a TransformAxis axis must not be zero");
      out.axis = a.normalized();
      const auto coord_names = xml::child_words(ta, "coordinates");
      auto function = read_function_property(doc_, ta, "function");
      if (coord_names.size() > 1) {
        fail(ta, "TransformAxis with " + std::to_string(coord_names.size()) +
                     " coordinates: multi-coordinate functions are not supported");
      }
      if (coord_names.size() == 1) {
        const int ci = find_joint_coordinate(joint, coord_names[0], ta);
        out.coordinate = ci;
        if (i < 3) rotation_driving_.insert(ci);
        if (function) {
          // OpenSim's CustomJoint::constructCoordinates: an axis that follows the coordinate
          // one to one (a LinearFunction of slope +-1) makes it rotational or translational (the
          // last such axis decides); any other function makes it coupled unless a pure axis
          // already decided. Only rotational coordinates are in degrees in a file.
          const auto* linear = dynamic_cast<const LinearFunction*>(function.get());
          MotionKind& kind = custom_motion_[ci];
          if (linear && std::abs(linear->slope()) == 1.0) {
            kind = i < 3 ? MotionKind::rotational : MotionKind::translational;
          } else if (kind == MotionKind::undefined) {
            kind = MotionKind::coupled;
          }
          out.function = std::move(function);
        } else {
          // The property's default is Constant(0) (TransformAxis::constructProperties): the axis
          // does not move, whatever its coordinate does.
          out.coordinate = -1;
          out.constant = 0.0;
          m_.warnings.push_back("TransformAxis at " + xml::where(doc_, ta) + " names coordinate " + coord_names[0] +
                                " but has no function; as in OpenSim it stays at 0");
        }
      } else if (function) {
        // A constant axis: evaluate once.
        out.constant = function->value(0.0);
      }
    }
    // OpenSim replaces the unused axes so that each triple is independent; the unused axes carry
    // zero motion unless a constant is given. Mirror constructIndependentAxes for nonzero constants.
    fix_independent_axes(joint.rotations);
    fix_independent_axes(joint.translations);
  }

  static void fix_independent_axes(std::array<TransformAxis, 3>& t) {
    int used = 0;
    for (const auto& a : t) used += a.coordinate >= 0 ? 1 : 0;
    // constructIndependentAxes assumes the first `used` axes are the ones with coordinates.
    if (used == 0 || used == 3) return;
    for (int i = 0; i < used; ++i) {
      if (t[i].coordinate < 0) return;  // not the layout OpenSim's repair assumes; leave as written
    }
    if (used == 2) {
      t[2].axis = t[0].axis.cross(t[1].axis).normalized();
    } else {
      if (std::abs(std::abs(t[0].axis.dot(t[1].axis)) - 1.0) < 1e-4) t[1].axis = t[2].axis;
      t[2].axis = t[1].axis.cross(t[0].axis).normalized();
    }
  }

  int find_joint_coordinate(const Joint& joint, const std::string& name, pugi::xml_node context) {
    for (int ci : joint.coordinates) {
      if (m_.coordinates[ci].name == name) return ci;
    }
    fail(context, "TransformAxis names coordinate \"" + name + "\", which joint \"" + joint.name + "\" does not have");
  }

  void read_joints_4x() {
    for (const auto& p : pending_joints_) {
      const ResolvedFrame parent = socket_frame(p.node, "socket_parent_frame", p.path);
      const ResolvedFrame child = socket_frame(p.node, "socket_child_frame", p.path);
      read_joint(p.node, parent, child, p.node.child("coordinates"));
    }
  }

  void read_bodies_and_joints_3x() {
    // Ground is the body named "ground" (any case); bodies first, joints second.
    std::vector<pugi::xml_node> body_nodes;
    for (auto b : objects(model_node_.child("BodySet")).children()) {
      if (std::string_view(b.name()) != "Body") fail(b, std::string("unsupported body type <") + b.name() + "> (expected <Body>)");
      body_nodes.push_back(b);
    }
    auto is_ground = [](std::string_view n) { return ascii_lower(n) == "ground"; };
    pugi::xml_node ground_node;
    for (auto b : body_nodes) {
      if (is_ground(xml::name_of(b))) ground_node = b;
    }
    Body g;
    g.name = ground_node ? xml::name_of(ground_node) : "ground";
    m_.bodies.push_back(g);
    declare_body_frame("/ground", ground_node, 0);
    if (ground_node) collect_visible_object(ground_node, 0);
    std::vector<std::pair<pugi::xml_node, int>> with_index;
    for (auto b : body_nodes) {
      if (b == ground_node) continue;
      Body body = read_body_common(b);
      if (m_.body_index(body.name) >= 0) fail(b, "duplicate body name \"" + body.name + "\"");
      const int index = static_cast<int>(m_.bodies.size());
      m_.bodies.push_back(std::move(body));
      collect_visible_object(b, index);
      with_index.emplace_back(b, index);
    }
    for (auto [b, index] : with_index) {
      const auto joint_wrapper = b.child("Joint");
      pugi::xml_node j;
      for (auto c : joint_wrapper.children()) {
        if (c.type() == pugi::node_element) j = c;
      }
      if (!j) fail(b, "body \"" + m_.bodies[index].name + "\" has no joint (3.x layout: <Joint> inside the body)");
      check_joint_type(j);
      const auto parent_name = xml::child_text(j, "parent_body");
      if (!parent_name || parent_name->empty()) fail(j, "missing <parent_body>");
      int parent = m_.body_index(*parent_name);
      if (parent < 0 && is_ground(*parent_name)) parent = 0;
      if (parent < 0) fail(j.child("parent_body"), "parent_body \"" + *parent_name + "\" is not a body of the model");
      ResolvedFrame pf, cf;
      pf.body = parent;
      pf.in_body = transform_from_xyz(xml::child_vec3(doc_, j, "location_in_parent", Eigen::Vector3d::Zero()),
                                      xml::child_vec3(doc_, j, "orientation_in_parent", Eigen::Vector3d::Zero()));
      cf.body = index;
      cf.in_body = transform_from_xyz(xml::child_vec3(doc_, j, "location", Eigen::Vector3d::Zero()),
                                      xml::child_vec3(doc_, j, "orientation", Eigen::Vector3d::Zero()));
      read_joint(j, pf, cf, objects(j.child("CoordinateSet")));
    }
    for (std::size_t i = 0; i < m_.bodies.size(); ++i) declare_body_frame("/bodyset/" + m_.bodies[i].name, {}, static_cast<int>(i));
  }

  // Parents before children; every body but ground must be reached exactly once.
  void order_joints() {
    const std::size_t nb = m_.bodies.size();
    std::vector<int> parent_joint(nb, -1);
    for (std::size_t ji = 0; ji < m_.joints.size(); ++ji) {
      const int child = m_.joints[ji].child_body;
      if (parent_joint[child] >= 0) {
        throw_input(doc_.file, "", "body \"{}\" is the child of two joints (\"{}\" and \"{}\"): closed loops are not supported",
                    m_.bodies[child].name, m_.joints[parent_joint[child]].name, m_.joints[ji].name);
      }
      parent_joint[child] = static_cast<int>(ji);
    }
    for (std::size_t b = 1; b < nb; ++b) {
      if (parent_joint[b] < 0) {
        throw_input(doc_.file, "", "body \"{}\" is not connected to the model by any joint", m_.bodies[b].name);
      }
    }
    std::vector<int> order;
    std::vector<int> depth(nb, -1);
    depth[0] = 0;
    std::vector<int> frontier{0};
    while (!frontier.empty()) {
      std::vector<int> next;
      for (int body : frontier) {
        for (std::size_t ji = 0; ji < m_.joints.size(); ++ji) {
          if (m_.joints[ji].parent_body == body && depth[m_.joints[ji].child_body] < 0) {
            depth[m_.joints[ji].child_body] = depth[body] + 1;
            order.push_back(static_cast<int>(ji));
            next.push_back(m_.joints[ji].child_body);
          }
        }
      }
      frontier = std::move(next);
    }
    if (order.size() != m_.joints.size()) {
      for (std::size_t b = 1; b < nb; ++b) {
        if (depth[b] < 0) throw_input(doc_.file, "", "body \"{}\" is not connected to ground (its joints form a loop)", m_.bodies[b].name);
      }
    }
    std::vector<Joint> sorted;
    std::vector<int> new_index(m_.joints.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
      new_index[order[k]] = static_cast<int>(k);
      sorted.push_back(std::move(m_.joints[order[k]]));
    }
    m_.joints = std::move(sorted);
    for (auto& c : m_.coordinates) c.joint = new_index[c.joint];
    for (std::size_t k = 0; k < m_.joints.size(); ++k) m_.bodies[m_.joints[k].child_body].joint = static_cast<int>(k);
    // Coordinates in joint order, so that q follows the tree (motion files list them so too).
    std::vector<int> coord_order;
    for (const auto& j : m_.joints) {
      for (int c : j.coordinates) coord_order.push_back(c);
    }
    std::vector<int> coord_new(m_.coordinates.size());
    std::vector<Coordinate> coords;
    for (std::size_t k = 0; k < coord_order.size(); ++k) {
      coord_new[coord_order[k]] = static_cast<int>(k);
      coords.push_back(std::move(m_.coordinates[coord_order[k]]));
    }
    m_.coordinates = std::move(coords);
    for (auto& j : m_.joints) {
      for (int& c : j.coordinates) c = coord_new[c];
      for (auto& a : j.rotations) {
        if (a.coordinate >= 0) a.coordinate = coord_new[a.coordinate];
      }
      for (auto& a : j.translations) {
        if (a.coordinate >= 0) a.coordinate = coord_new[a.coordinate];
      }
    }
  }

  // Geometry::generateDecorations draws nothing when Appearance's visible is false; files older
  // than 30505 said so with representation 0 (Appearance::updateFromXMLNode). A <visible> on
  // the geometry itself is read too.
  bool geometry_visible(pugi::xml_node g) const {
    const auto appearance = g.child("Appearance");
    if (appearance.child("visible")) return xml::child_bool(doc_, appearance, "visible", true);
    if (appearance && m_.version < 30505 && appearance.child("representation") &&
        xml::child_double(doc_, appearance, "representation", 3.0) == 0.0) {
      return false;
    }
    return xml::child_bool(doc_, g, "visible", true);
  }

  void resolve_geometry() {
    for (auto& p : pending_geometry_) {
      if (p.legacy) {
        m_.bodies[p.body].geometry.push_back(p.geometry);
        continue;
      }
      MeshGeometry g;
      g.mesh_file = xml::child_text(p.node, "mesh_file").value_or("");
      if (g.mesh_file.empty()) continue;
      g.scale_factors = xml::child_vec3(doc_, p.node, "scale_factors", Eigen::Vector3d::Ones());
      g.visible = geometry_visible(p.node);
      const std::string mesh_path = p.owner_path + "/" + xml::name_of(p.node);
      ResolvedFrame f;
      if (const auto s = xml::child_text(p.node, "socket_frame"); s && !s->empty()) {
        f = resolve_frame(resolve_path(mesh_path, *s), *s, p.node);
      } else {
        f = resolve_frame(p.owner_path, p.owner_path, p.node);
      }
      g.offset = f.in_body;
      m_.bodies[f.body].geometry.push_back(std::move(g));
    }
  }

  // --------------------------------------------------------------------------------------------
  // Constraints, markers, wrap objects, forces

  int coordinate_from_socket(pugi::xml_node node, const std::string& path_or_name) {
    const std::string name = last_segment(path_or_name);
    const int ci = m_.coordinate_index(name);
    if (ci < 0) fail(node, "\"" + path_or_name + "\" names no coordinate of the model");
    return ci;
  }

  void read_constraints() {
    std::vector<std::string> not_enforced;  // constraints OpenSim enforces and osimskin does not
    for (auto c : objects(model_node_.child("ConstraintSet")).children()) {
      if (c.type() != pugi::node_element) continue;
      if (std::string_view(c.name()) != "CoordinateCouplerConstraint") {
        if (xml::child_bool(doc_, c, "isEnforced", !xml::child_bool(doc_, c, "isDisabled", false))) {
          not_enforced.push_back(fmt::format("{} \"{}\" ({})", c.name(), xml::name_of(c), xml::where(doc_, c)));
        }
        continue;
      }
      CouplerConstraint cc;
      cc.name = xml::name_of(c);
      cc.enforced = xml::child_bool(doc_, c, "isEnforced", !xml::child_bool(doc_, c, "isDisabled", false));
      const auto dep = xml::child_text(c, "dependent_coordinate_name").value_or("");
      if (dep.empty()) fail(c, "missing <dependent_coordinate_name>");
      cc.dependent = coordinate_from_socket(c.child("dependent_coordinate_name"), dep);
      for (const auto& n : xml::child_words(c, "independent_coordinate_names")) {
        cc.independents.push_back(coordinate_from_socket(c.child("independent_coordinate_names"), n));
      }
      if (cc.independents.size() != 1) {
        fail(c, "CoordinateCouplerConstraint with " + std::to_string(cc.independents.size()) +
                    " independent coordinates: only one is supported");
      }
      auto f = read_function_property(doc_, c, "coupled_coordinates_function");
      if (!f) fail(c, "missing <coupled_coordinates_function>");
      cc.function = std::move(f);
      cc.scale_factor = xml::child_double(doc_, c, "scale_factor", 1.0);
      if (!cc.enforced) {
        m_.warnings.push_back("CoordinateCouplerConstraint \"" + cc.name + "\" is disabled: its dependent coordinate is taken from the motion");
        continue;
      }
      if (m_.coordinates[cc.dependent].coupler >= 0) fail(c, "coordinate \"" + dep + "\" is the dependent of two couplers");
      m_.coordinates[cc.dependent].coupler = static_cast<int>(m_.couplers.size());
      m_.couplers.push_back(std::move(cc));
    }
    for (const auto& c : not_enforced) {
      m_.warnings.push_back(fmt::format("ConstraintSet: {} is not enforced: osimskin places the bodies from the coordinates "
                                        "alone, where OpenSim's assembly would move them to satisfy it",
                                        c));
    }
    // Dependency order: a coupler whose independent is itself dependent goes after that one.
    std::vector<CouplerConstraint> ordered;
    std::vector<bool> done(m_.couplers.size(), false);
    for (std::size_t pass = 0; pass <= m_.couplers.size() && ordered.size() < m_.couplers.size(); ++pass) {
      for (std::size_t k = 0; k < m_.couplers.size(); ++k) {
        if (done[k]) continue;
        bool ready = true;
        for (int ind : m_.couplers[k].independents) {
          const int dep_of = m_.coordinates[ind].coupler;
          if (dep_of >= 0 && !done[dep_of]) ready = false;
        }
        if (ready) {
          done[k] = true;
          ordered.push_back(m_.couplers[k]);
        }
      }
    }
    if (ordered.size() != m_.couplers.size()) throw_input(doc_.file, "", "CoordinateCouplerConstraints depend on each other in a cycle");
    m_.couplers = std::move(ordered);
    for (auto& c : m_.coordinates) c.coupler = -1;
    for (std::size_t k = 0; k < m_.couplers.size(); ++k) m_.coordinates[m_.couplers[k].dependent].coupler = static_cast<int>(k);
  }

  // 4.x: socket_parent_frame path; 3.x: <body> name.
  ResolvedFrame attachment(pugi::xml_node node, const std::string& owner_path) {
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

  void read_markers() {
    for (auto mk : objects(model_node_.child("MarkerSet")).children()) {
      if (std::string_view(mk.name()) != "Marker") {
        m_.warnings.push_back(std::string("MarkerSet: <") + mk.name() + "> ignored");
        continue;
      }
      Marker marker;
      marker.name = xml::name_of(mk);
      const ResolvedFrame f = attachment(mk, "/markerset/" + marker.name);
      marker.body = f.body;
      marker.location = f.in_body.apply(xml::child_vec3(doc_, mk, "location", Eigen::Vector3d::Zero()));
      marker.fixed = xml::child_bool(doc_, mk, "fixed", false);
      m_.markers.push_back(std::move(marker));
    }
  }

  void read_wrap_set(pugi::xml_node owner, int body, const std::string& owner_path) {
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
  int wrap_body(pugi::xml_node b) const {
    const int bi = m_.body_index(xml::name_of(b));
    if (bi < 0 && objects(b.child("WrapObjectSet")).first_child()) {
      fail(b.child("WrapObjectSet"), "wrap objects on body \"" + xml::name_of(b) + "\", which is not a body of the model");
    }
    return bi;
  }

  void read_wrap_objects() {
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

  PathPoint read_path_point(pugi::xml_node p, const std::string& owner_path) {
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
  PathWrap read_path_wrap(pugi::xml_node w, const Muscle& m) const {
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
                    : "is a " + skipped->second + ", which osimskin does not compute (OpenSim 4.6 computes WrapCylinder, "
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
      fail(w.child("range"), label + fmt::format("range {} {} goes past the path's {} points", pw.range_begin, pw.range_end, points));
    }
    return pw;
  }

  void read_forces() {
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
      m.max_isometric_force = xml::child_double(doc_, f, "max_isometric_force", xml::child_double(doc_, f, "optimal_force", 0.0));
      m.optimal_fiber_length = xml::child_double(doc_, f, "optimal_fiber_length", 0.0);
      m.tendon_slack_length = xml::child_double(doc_, f, "tendon_slack_length", 0.0);
      m.pennation_angle = xml::child_double(doc_, f, "pennation_angle_at_optimal", xml::child_double(doc_, f, "pennation_angle", 0.0));
      m.applies_force = xml::child_bool(doc_, f, "appliesForce", !xml::child_bool(doc_, f, "isDisabled", false));
      const std::string path = "/forceset/" + m.name + "/" + (xml::name_of(gp).empty() ? "geometrypath" : xml::name_of(gp));
      for (auto p : objects(gp.child("PathPointSet")).children()) m.points.push_back(read_path_point(p, path));
      if (m.points.size() < 2) fail(gp, "a muscle path needs at least two path points, found " + std::to_string(m.points.size()));
      for (auto w : objects(gp.child("PathWrapSet")).children("PathWrap")) m.wraps.push_back(read_path_wrap(w, m));
      m_.muscles.push_back(std::move(m));
    }
    for (const auto& [type, n] : ignored) {
      m_.warnings.push_back(fmt::format("ForceSet: {} {} read but not used (no geometry path)", n, type));
    }
  }

  void note_unused() {
    static const std::set<std::string_view> used = {"Ground", "BodySet", "JointSet", "ConstraintSet", "MarkerSet",
                                                    "ForceSet", "credits", "publications", "length_units",
                                                    "force_units", "gravity", "defaults", "components",
                                                    "assembly_accuracy", "ContactGeometrySet", "ControllerSet",
                                                    "ProbeSet", "validationLog", "ComponentSet"};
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
};

}  // namespace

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
    if (marker.body < 0) xml::fail(*doc, mk, "marker \"" + marker.name + "\" is on \"" + body + "\", which is not a body of model \"" + model.name + "\"");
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
  Reader(*doc, model).read();
  return model;
}

Model read_model(const std::filesystem::path& file) {
  const auto doc = xml::load(file);
  Model model;
  model.file = file;
  Reader(*doc, model).read();
  return model;
}

}  // namespace osimskin::osim
