// The .osim reader's joints and coordinates: the nine joint types of both layouts, CustomJoint's
// SpatialTransform with OpenSim's derivation of each coordinate's motion type, and the tree
// order of joints and coordinates.
#include "osimskin/osim/model_reader.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/osim/function_xml.hpp"

namespace osimskin::osim::model_reader {

bool Reader::known_joint(std::string_view type) {
  static const std::set<std::string_view> known = {"CustomJoint", "PinJoint",       "WeldJoint",
                                                   "SliderJoint", "UniversalJoint", "BallJoint",
                                                   "FreeJoint",   "PlanarJoint",    "GimbalJoint"};
  return known.count(type) > 0;
}

void Reader::check_joint_type(pugi::xml_node j) {
  const std::string_view type = j.name();
  if (type == "EllipsoidJoint" || type == "ScapulothoracicJoint" || type == "ConstantCurvatureJoint") {
    fail(j, std::string(type) +
                " is not supported (supported joints: CustomJoint, PinJoint, WeldJoint, SliderJoint, "
                "UniversalJoint, BallJoint, FreeJoint, PlanarJoint, GimbalJoint)");
  }
  if (!known_joint(type)) {
    fail(j, "unknown joint type <" + std::string(type) +
                "> (supported joints: CustomJoint, PinJoint, WeldJoint, "
                "SliderJoint, UniversalJoint, BallJoint, FreeJoint, PlanarJoint, GimbalJoint)");
  }
  if (xml::child_bool(doc_, j, "reverse", false)) {
    fail(j.child("reverse"), "reversed joints (<reverse>true</reverse>) are not supported");
  }
}

Coordinate Reader::read_coordinate(pugi::xml_node c, int joint_index) {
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
void Reader::read_joint(pugi::xml_node j, const ResolvedFrame& parent, const ResolvedFrame& child,
                        pugi::xml_node coord_parent) {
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
      const std::optional<MotionType> kind = it == custom_motion_.end() ? std::nullopt : it->second;
      m_.coordinates[ci].angular = rotation_driving_.count(ci) > 0 || (!kind && m_.coordinates[ci].angular);
      m_.coordinates[ci].motion_type = kind.value_or(MotionType::coupled);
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

void Reader::read_spatial_transform(pugi::xml_node j, Joint& joint) {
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
        std::optional<MotionType>& kind = custom_motion_[ci];
        if (linear && std::abs(linear->slope()) == 1.0) {
          kind = i < 3 ? MotionType::rotational : MotionType::translational;
        } else if (!kind) {
          kind = MotionType::coupled;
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

void Reader::fix_independent_axes(std::array<TransformAxis, 3>& t) {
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

int Reader::find_joint_coordinate(const Joint& joint, const std::string& name, pugi::xml_node context) {
  for (int ci : joint.coordinates) {
    if (m_.coordinates[ci].name == name) return ci;
  }
  fail(context, "TransformAxis names coordinate \"" + name + "\", which joint \"" + joint.name + "\" does not have");
}

void Reader::read_joints_4x() {
  for (const auto& p : pending_joints_) {
    const ResolvedFrame parent = socket_frame(p.node, "socket_parent_frame", p.path);
    const ResolvedFrame child = socket_frame(p.node, "socket_child_frame", p.path);
    read_joint(p.node, parent, child, p.node.child("coordinates"));
  }
}

void Reader::read_bodies_and_joints_3x() {
  // Ground is the body named "ground" (any case); bodies first, joints second.
  std::vector<pugi::xml_node> body_nodes;
  for (auto b : objects(model_node_.child("BodySet")).children()) {
    if (std::string_view(b.name()) != "Body")
      fail(b, std::string("unsupported body type <") + b.name() + "> (expected <Body>)");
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
  for (std::size_t i = 0; i < m_.bodies.size(); ++i)
    declare_body_frame("/bodyset/" + m_.bodies[i].name, {}, static_cast<int>(i));
}

// Parents before children; every body but ground must be reached exactly once.
void Reader::order_joints() {
  const std::size_t nb = m_.bodies.size();
  std::vector<int> parent_joint(nb, -1);
  for (std::size_t ji = 0; ji < m_.joints.size(); ++ji) {
    const int child = m_.joints[ji].child_body;
    if (parent_joint[child] >= 0) {
      throw_input(doc_.file, "",
                  "body \"{}\" is the child of two joints (\"{}\" and \"{}\"): closed loops are not supported",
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
      if (depth[b] < 0)
        throw_input(doc_.file, "", "body \"{}\" is not connected to ground (its joints form a loop)",
                    m_.bodies[b].name);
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

}  // namespace osimskin::osim::model_reader
