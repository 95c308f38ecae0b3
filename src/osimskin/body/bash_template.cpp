// BASH's baseline model. COLLADA reference: Khronos, "COLLADA 1.4.1 Specification" (skin
// controllers: <joints> with JOINT and INV_BIND_MATRIX inputs, <bind_shape_matrix>; nodes with
// <matrix> (row-major), <translate>, <rotate>, <scale>; <asset><unit meter>). Blender's
// exporter adds <extra><technique profile="blender"> with connect and tip_x/y/z (the bone's
// tail minus its head in the armature's frame).
#include "osimskin/body/bash_template.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/io/obj.hpp"
#include "osimskin/io/xml.hpp"

namespace osimskin::body {

namespace fs = std::filesystem;

namespace {

void require_file(const fs::path& file, const char* what) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw_in_file(file, fmt::format("missing: expected BASH's {} here (a baselineModel folder holds fix_mesh.obj, "
                                    "fix_weights_numVertex.txt, fix_weights_jointIDs.txt, fix_weights_values.txt, "
                                    "markers.obj and baselineModel.dae)",
                                    what));
  }
}

// "count, then count entries" (BASH's ReadVectorDataFromFile), every entry a number.
std::vector<double> read_counted(const fs::path& file, const char* what, bool integers) {
  require_file(file, what);
  const std::string text = io::read_file_bytes(file);
  std::vector<double> out;
  std::size_t pos = 0, line = 1, count = 0;
  bool have_count = false;
  const auto is_space = [](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
  };
  while (true) {
    while (pos < text.size() && is_space(text[pos])) {
      if (text[pos] == '\n') ++line;
      ++pos;
    }
    if (pos >= text.size()) break;
    const std::size_t start = pos;
    while (pos < text.size() && !is_space(text[pos])) ++pos;
    const std::string_view token(text.data() + start, pos - start);
    if (!have_count) {
      unsigned long long n = 0;
      const auto r = std::from_chars(token.data(), token.data() + token.size(), n);
      if (r.ec != std::errc() || r.ptr != token.data() + token.size() || n > (1ULL << 31)) {
        throw_at_line(file, line,
                      fmt::format("expected the number of entries first (a non-negative integer), got \"{}\"",
                                  token.substr(0, 40)));
      }
      count = static_cast<std::size_t>(n);
      have_count = true;
      out.reserve(count);
      continue;
    }
    const auto v = parse_double(token);
    if (!v || !std::isfinite(*v) || (integers && (*v < 0 || *v != std::floor(*v)))) {
      throw_at_line(
          file, line,
          fmt::format("expected {} (entry {}), got \"{}\"", integers ? "a non-negative integer" : "a finite number",
                      out.size() + 1, token.substr(0, 40)));
    }
    if (out.size() == count) {
      throw_at_line(file, line, fmt::format("more entries than the {} the file's first number announces", count));
    }
    out.push_back(*v);
  }
  if (!have_count) throw_in_file(file, fmt::format("empty: expected the number of entries, then the {}", what));
  if (out.size() != count) {
    throw_in_file(file, fmt::format("the first number announces {} entries, the file has {}", count, out.size()));
  }
  return out;
}

// ---- COLLADA ----------------------------------------------------------------------------------

using Matrix4 = Eigen::Matrix4d;

struct Dae {
  std::unique_ptr<xml::Document> doc;
  double meter = 1.0;
  std::unordered_map<std::string, pugi::xml_node> by_id;
};

std::vector<double> numbers(const Dae& d, pugi::xml_node node) { return xml::doubles_of(*d.doc, node); }

Matrix4 matrix_of(const Dae& d, pugi::xml_node node) {
  const auto v = numbers(d, node);
  if (v.size() != 16) xml::fail(*d.doc, node, fmt::format("expected 16 numbers (a 4x4 matrix), got {}", v.size()));
  Matrix4 m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<std::size_t>(4 * r + c)];
  }
  return m;
}

// A node's own transform: its transform elements composed in document order.
Matrix4 local_transform(const Dae& d, pugi::xml_node node) {
  Matrix4 m = Matrix4::Identity();
  for (pugi::xml_node c : node.children()) {
    const std::string_view tag = c.name();
    if (tag == "matrix") {
      Matrix4 x = matrix_of(d, c);
      x.block<3, 1>(0, 3) *= d.meter;
      m = m * x;
    } else if (tag == "translate") {
      const auto v = numbers(d, c);
      if (v.size() != 3) xml::fail(*d.doc, c, "expected 3 numbers (a translation)");
      Matrix4 x = Matrix4::Identity();
      x.block<3, 1>(0, 3) = d.meter * Eigen::Vector3d(v[0], v[1], v[2]);
      m = m * x;
    } else if (tag == "rotate") {
      const auto v = numbers(d, c);
      if (v.size() != 4) xml::fail(*d.doc, c, "expected 4 numbers (an axis and an angle in degrees)");
      const Eigen::Vector3d axis(v[0], v[1], v[2]);
      if (!(axis.norm() > 0)) xml::fail(*d.doc, c, "the rotation axis is zero");
      Matrix4 x = Matrix4::Identity();
      x.block<3, 3>(0, 0) = Eigen::AngleAxisd(v[3] * std::numbers::pi / 180.0, axis.normalized()).toRotationMatrix();
      m = m * x;
    } else if (tag == "scale") {
      const auto v = numbers(d, c);
      if (v.size() != 3) xml::fail(*d.doc, c, "expected 3 numbers (a scale)");
      m = m * Eigen::Vector4d(v[0], v[1], v[2], 1.0).asDiagonal().toDenseMatrix();
    } else if (tag == "lookat" || tag == "skew") {
      xml::fail(*d.doc, c, "unsupported transform element (expected matrix, translate, rotate or scale)");
    }
  }
  return m;
}

pugi::xml_node source_of(const Dae& d, pugi::xml_node input) {
  std::string url = input.attribute("source").as_string();
  if (url.empty() || url[0] != '#') xml::fail(*d.doc, input, "expected a source=\"#id\" attribute");
  const auto it = d.by_id.find(url.substr(1));
  if (it == d.by_id.end()) xml::fail(*d.doc, input, fmt::format("no element with id \"{}\"", url.substr(1)));
  return it->second;
}

struct Joint {
  std::string name;
  pugi::xml_node node;
  Matrix4 bind;  // bind pose of the joint in the mesh's frame
  int parent = -1;
};

struct Rig {
  std::unique_ptr<xml::Document> doc;  // keeps the nodes below alive
  double meter = 1.0;                  // the document's length unit
  long long skinned_vertices = -1;     // <vertex_weights count>, -1 if absent
  std::vector<Joint> joints;
  std::unordered_map<pugi::xml_node_struct*, Matrix4> world;  // world transform of every scene node
};

Rig read_rig(const fs::path& file) {
  require_file(file, "rig (baselineModel.dae, COLLADA)");
  Dae d;
  d.doc = xml::load(file);
  const pugi::xml_node root = d.doc->doc.child("COLLADA");
  if (!root) throw_in_file(file, "expected a COLLADA document (root element <COLLADA>)");
  if (const auto unit = root.child("asset").child("unit")) d.meter = unit.attribute("meter").as_double(1.0);
  if (!(d.meter > 0) || !std::isfinite(d.meter))
    xml::fail(*d.doc, root.child("asset").child("unit"), "expected meter > 0");
  for (const pugi::xpath_node& n : root.select_nodes("//*[@id]")) {
    d.by_id.emplace(n.node().attribute("id").as_string(), n.node());
  }

  pugi::xml_node skin;
  for (pugi::xml_node c : root.child("library_controllers").children("controller")) {
    if ((skin = c.child("skin"))) break;
  }
  if (!skin) throw_in_file(file, "no skin controller (expected <library_controllers><controller><skin>)");
  const pugi::xml_node joints_el = skin.child("joints");
  pugi::xml_node names_source, bind_source;
  for (pugi::xml_node in : joints_el.children("input")) {
    const std::string_view semantic = in.attribute("semantic").as_string();
    if (semantic == "JOINT") names_source = source_of(d, in);
    if (semantic == "INV_BIND_MATRIX") bind_source = source_of(d, in);
  }
  if (!names_source || !bind_source) {
    xml::fail(*d.doc, joints_el ? joints_el : skin, "expected <joints> with JOINT and INV_BIND_MATRIX inputs");
  }
  bool by_sid = true;
  pugi::xml_node names_el = names_source.child("Name_array");
  if (!names_el) {
    names_el = names_source.child("IDREF_array");
    by_sid = false;
  }
  if (!names_el) xml::fail(*d.doc, names_source, "expected a <Name_array> or <IDREF_array> of joint names");
  std::vector<std::string> names;
  {
    std::string word;
    for (const char* p = names_el.child_value();; ++p) {
      if (*p == 0 || *p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') {
        if (!word.empty()) names.push_back(std::move(word));
        word.clear();
        if (*p == 0) break;
      } else {
        word += *p;
      }
    }
  }
  if (names.empty()) xml::fail(*d.doc, names_el, "no joint names");
  if (const auto declared = names_el.attribute("count"); declared && declared.as_ullong() != names.size()) {
    xml::fail(*d.doc, names_el, fmt::format("count=\"{}\" but {} names", declared.as_string(), names.size()));
  }
  if (std::set<std::string>(names.begin(), names.end()).size() != names.size()) {
    xml::fail(*d.doc, names_el, "a joint name is repeated");
  }
  const pugi::xml_node binds_el = bind_source.child("float_array");
  if (!binds_el) xml::fail(*d.doc, bind_source, "expected a <float_array> of inverse bind matrices");
  const auto binds = numbers(d, binds_el);
  if (binds.size() != 16 * names.size()) {
    xml::fail(*d.doc, binds_el,
              fmt::format("expected {} numbers (a 4x4 matrix per joint), got {}", 16 * names.size(), binds.size()));
  }
  Matrix4 bind_shape = Matrix4::Identity();
  if (const auto bsm = skin.child("bind_shape_matrix")) {
    bind_shape = matrix_of(d, bsm);
    bind_shape.block<3, 1>(0, 3) *= d.meter;
  }

  // The scene the document instantiates (else the first), its nodes' world transforms.
  pugi::xml_node scene;
  const std::string scene_url = root.child("scene").child("instance_visual_scene").attribute("url").as_string();
  if (scene_url.size() > 1 && d.by_id.count(scene_url.substr(1))) scene = d.by_id.at(scene_url.substr(1));
  if (!scene) scene = root.child("library_visual_scenes").child("visual_scene");
  if (!scene) throw_in_file(file, "no visual scene (expected <library_visual_scenes><visual_scene> with the joints)");
  Rig rig;
  std::unordered_map<std::string, pugi::xml_node> node_of;
  std::vector<std::pair<pugi::xml_node, Matrix4>> stack{{scene, Matrix4::Identity()}};
  while (!stack.empty()) {
    const auto [n, parent] = stack.back();
    stack.pop_back();
    for (pugi::xml_node c : n.children("node")) {
      const Matrix4 w = parent * local_transform(d, c);
      rig.world[c.internal_object()] = w;
      const std::string key = by_sid ? c.attribute("sid").as_string() : c.attribute("id").as_string();
      if (!key.empty()) node_of.emplace(key, c);
      if (by_sid && c.attribute("name")) node_of.emplace(c.attribute("name").as_string(), c);  // fallback
      stack.emplace_back(c, w);
    }
  }
  std::unordered_map<pugi::xml_node_struct*, int> index_of;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto it = node_of.find(names[i]);
    if (it == node_of.end()) {
      xml::fail(*d.doc, names_el, fmt::format("joint \"{}\" has no node in the visual scene", names[i]));
    }
    Joint j;
    j.name = names[i];
    j.node = it->second;
    Matrix4 inv_bind;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) inv_bind(r, c) = binds[16 * i + static_cast<std::size_t>(4 * r + c)];
    }
    inv_bind.block<3, 1>(0, 3) *= d.meter;
    if (!inv_bind.allFinite() || std::abs(inv_bind.block<3, 3>(0, 0).determinant()) < 1e-12) {
      xml::fail(*d.doc, binds_el, fmt::format("the inverse bind matrix of joint \"{}\" is singular", names[i]));
    }
    // Skinning maps a mesh point v to joint space by INV_BIND * BIND_SHAPE * v; the joint's
    // frame in the mesh's coordinates is therefore inverse(INV_BIND * BIND_SHAPE).
    j.bind = (inv_bind * bind_shape).inverse();
    index_of[it->second.internal_object()] = static_cast<int>(i);
    rig.joints.push_back(std::move(j));
  }
  for (std::size_t i = 0; i < rig.joints.size(); ++i) {
    for (pugi::xml_node p = rig.joints[i].node.parent(); p; p = p.parent()) {
      const auto it = index_of.find(p.internal_object());
      if (it != index_of.end()) {
        rig.joints[i].parent = it->second;
        break;
      }
    }
    if (rig.joints[i].parent >= static_cast<int>(i)) {
      xml::fail(*d.doc, names_el,
                fmt::format("joint \"{}\" comes before its parent \"{}\" (expected parents first)", rig.joints[i].name,
                            rig.joints[static_cast<std::size_t>(rig.joints[i].parent)].name));
    }
  }
  if (const auto vw = skin.child("vertex_weights"); vw && vw.attribute("count")) {
    rig.skinned_vertices = vw.attribute("count").as_llong(-1);
  }
  rig.meter = d.meter;
  rig.doc = std::move(d.doc);
  return rig;
}

struct BlenderExtra {
  bool connect = false;
  std::optional<Eigen::Vector3d> tip;
};

BlenderExtra blender_extra(pugi::xml_node node) {
  BlenderExtra e;
  for (pugi::xml_node t : node.child("extra").children("technique")) {
    if (std::string_view(t.attribute("profile").as_string()) != "blender") continue;
    e.connect = std::string_view(t.child("connect").child_value()) == "1";
    const auto x = parse_double(t.child("tip_x").child_value());
    const auto y = parse_double(t.child("tip_y").child_value());
    const auto z = parse_double(t.child("tip_z").child_value());
    if (x && y && z && std::isfinite(*x) && std::isfinite(*y) && std::isfinite(*z)) e.tip = Eigen::Vector3d(*x, *y, *z);
  }
  return e;
}

}  // namespace

BodyTemplate load_bash_template(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw_in_file(dir, "is not a folder (expected BASH's data/baselineModel folder)");
  }
  BodyTemplate t;
  t.name = "bash";

  // Mesh.
  const fs::path mesh_file = dir / "fix_mesh.obj";
  require_file(mesh_file, "skin mesh (fix_mesh.obj)");
  const io::ObjMesh obj = io::read_obj(mesh_file);
  const auto V = static_cast<int>(obj.positions.rows());
  if (V == 0) throw_in_file(mesh_file, "no vertices (expected the baseline model's skin)");
  t.vertices = obj.positions;
  t.triangles.resize(obj.face_count(), 3);
  for (int f = 0; f < obj.face_count(); ++f) {
    if (obj.face_size(f) != 3) {
      throw_in_file(mesh_file,
                    fmt::format("face {} has {} corners (expected triangles only)", f + 1, obj.face_size(f)));
    }
    for (int k = 0; k < 3; ++k) t.triangles(f, k) = obj.face_vertices[static_cast<std::size_t>(3 * f + k)];
  }
  require_closed_outward(t.vertices, t.triangles, mesh_file);

  // Rig.
  const fs::path dae_file = dir / "baselineModel.dae";
  const Rig rig = read_rig(dae_file);
  const auto B = static_cast<int>(rig.joints.size());
  if (rig.skinned_vertices >= 0 && rig.skinned_vertices != V) {
    throw_in_file(dae_file, fmt::format("the skin controller weights {} vertices, fix_mesh.obj has {} (expected the "
                                        "files of one baseline model)",
                                        rig.skinned_vertices, V));
  }

  // Weights.
  const fs::path counts_file = dir / "fix_weights_numVertex.txt";
  const fs::path ids_file = dir / "fix_weights_jointIDs.txt";
  const fs::path values_file = dir / "fix_weights_values.txt";
  const auto counts = read_counted(counts_file, "influence counts (fix_weights_numVertex.txt)", true);
  const auto ids = read_counted(ids_file, "joint and weight indices (fix_weights_jointIDs.txt)", true);
  const auto values = read_counted(values_file, "weights (fix_weights_values.txt)", false);
  if (static_cast<int>(counts.size()) != V) {
    throw_in_file(counts_file, fmt::format("{} vertices listed, fix_mesh.obj has {} (expected one count per vertex)",
                                           counts.size(), V));
  }
  if (ids.size() % 2 != 0)
    throw_in_file(ids_file, fmt::format("{} entries: expected (joint, weight index) pairs", ids.size()));
  double total = 0;
  for (double c : counts) total += c;
  if (static_cast<std::size_t>(total) != ids.size() / 2) {
    throw_in_file(ids_file,
                  fmt::format("{} (joint, weight index) pairs, but the counts in {} add up to {}", ids.size() / 2,
                              counts_file.filename().string(), static_cast<std::size_t>(total)));
  }
  std::vector<Influence> influences;
  influences.reserve(ids.size() / 2);
  std::size_t pair = 0;
  for (int v = 0; v < V; ++v) {
    const auto n = static_cast<std::size_t>(counts[static_cast<std::size_t>(v)]);
    if (n == 0)
      throw_in_file(counts_file, fmt::format("vertex {} has no influence (expected every vertex weighted)", v));
    for (std::size_t k = 0; k < n; ++k, ++pair) {
      const auto joint = static_cast<std::size_t>(ids[2 * pair]);
      const auto weight_index = static_cast<std::size_t>(ids[2 * pair + 1]);
      if (joint >= static_cast<std::size_t>(B)) {
        throw_in_file(ids_file, fmt::format("pair {}: joint index {} is out of range ({} has {} joints)", pair + 1,
                                            joint, dae_file.filename().string(), B));
      }
      if (weight_index >= values.size()) {
        throw_in_file(ids_file, fmt::format("pair {}: weight index {} is out of range ({} has {} weights)", pair + 1,
                                            weight_index, values_file.filename().string(), values.size()));
      }
      influences.push_back({v, static_cast<int>(joint), values[weight_index]});
    }
  }
  t.weights = build_skin_weights(V, std::move(influences));
  for (int v = 0; v < V; ++v) {
    if (t.weights.influence_count(v) == 0) {
      throw_in_file(values_file, fmt::format("vertex {} has no positive weight (expected every vertex weighted)", v));
    }
  }

  // Bones from the rig.
  t.bones.resize(static_cast<std::size_t>(B));
  std::vector<std::vector<int>> children(static_cast<std::size_t>(B));
  for (int b = 0; b < B; ++b) {
    const Joint& j = rig.joints[static_cast<std::size_t>(b)];
    t.bones[static_cast<std::size_t>(b)].name = j.name;
    t.bones[static_cast<std::size_t>(b)].parent = j.parent;
    t.bones[static_cast<std::size_t>(b)].head = j.bind.block<3, 1>(0, 3);
    if (j.parent >= 0) children[static_cast<std::size_t>(j.parent)].push_back(b);
  }
  for (int b = 0; b < B; ++b) {
    const Joint& j = rig.joints[static_cast<std::size_t>(b)];
    TemplateBone& bone = t.bones[static_cast<std::size_t>(b)];
    const BlenderExtra extra = blender_extra(j.node);
    std::optional<Eigen::Vector3d> tail;
    for (int c : children[static_cast<std::size_t>(b)]) {
      if (blender_extra(rig.joints[static_cast<std::size_t>(c)].node).connect)
        tail = t.bones[static_cast<std::size_t>(c)].head;
    }
    if (!tail && extra.tip) {
      // Blender's tip is in the armature's frame: that of the nearest enclosing node that is
      // not a joint (Blender's armature object), else the scene's.
      Matrix4 armature_frame = Matrix4::Identity();
      for (pugi::xml_node p = j.node.parent(); p && std::string_view(p.name()) == "node"; p = p.parent()) {
        if (std::string_view(p.attribute("type").as_string()) != "JOINT") {
          const auto it = rig.world.find(p.internal_object());
          if (it != rig.world.end()) armature_frame = it->second;
          break;
        }
      }
      tail = bone.head + armature_frame.block<3, 3>(0, 0) * (rig.meter * *extra.tip);
    }
    if (!tail && !children[static_cast<std::size_t>(b)].empty()) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int c : children[static_cast<std::size_t>(b)]) sum += t.bones[static_cast<std::size_t>(c)].head;
      tail = sum / static_cast<double>(children[static_cast<std::size_t>(b)].size());
    }
    if (!tail || !((*tail - bone.head).norm() > 1e-9)) {
      throw_in_file(dae_file, fmt::format("bone \"{}\": no tail (expected a connected child, a Blender tip or a child "
                                          "joint away from the bone's head)",
                                          bone.name));
    }
    bone.tail = *tail;
    const Eigen::Vector3d axis = (bone.tail - bone.head).normalized();
    Eigen::Vector3d y = j.bind.block<3, 1>(0, 1);
    y -= y.dot(axis) * axis;
    if (y.norm() > 1e-6) bone.roll_reference = bone.head + (bone.tail - bone.head).norm() * y.normalized();
  }
  t.joints.reserve(t.bones.size());
  for (const TemplateBone& b : t.bones) t.joints.emplace_back(b.name, b.head);

  // Markers: one object per marker, one vertex each.
  const fs::path markers_file = dir / "markers.obj";
  require_file(markers_file, "markers (markers.obj)");
  const io::ObjMesh m = io::read_obj(markers_file);
  std::vector<int> first(m.object_names.size(), -1), count(m.object_names.size(), 0);
  for (Eigen::Index v = 0; v < m.positions.rows(); ++v) {
    const int o = m.vertex_objects[static_cast<std::size_t>(v)];
    if (o < 0)
      throw_in_file(markers_file,
                    fmt::format("vertex {} is outside any object (expected `o name` then one `v`)", v + 1));
    if (count[static_cast<std::size_t>(o)]++ == 0) first[static_cast<std::size_t>(o)] = static_cast<int>(v);
  }
  for (std::size_t o = 0; o < m.object_names.size(); ++o) {
    if (count[o] != 1) {
      throw_in_file(markers_file, fmt::format("object \"{}\" has {} vertices (expected one vertex per marker)",
                                              m.object_names[o], count[o]));
    }
    t.markers.emplace_back(m.object_names[o], m.positions.row(first[o]).transpose());
  }
  if (t.markers.empty()) throw_in_file(markers_file, "no markers (expected `o name` and one `v x y z` per marker)");

  // What the template was made for.
  const fs::path info = dir / "info.txt";
  if (fs::is_regular_file(info, ec)) {
    t.notes = std::string(trim(io::read_file_bytes(info)));
  }
  return t;
}

}  // namespace osimskin::body
