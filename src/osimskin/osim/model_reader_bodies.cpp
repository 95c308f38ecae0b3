// The .osim reader's bodies and their mesh geometry: 4.x <Body> with attached_geometry and
// PhysicalOffsetFrames, 3.x/2.x VisibleObject; the meshes are placed once every frame is known.
#include "osimskin/osim/model_reader.hpp"

namespace osimskin::osim::model_reader {

Body Reader::read_body_common(pugi::xml_node b) {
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

void Reader::collect_attached_geometry(pugi::xml_node frame, const std::string& frame_path) {
  for (auto g : frame.child("attached_geometry").children()) {
    if (std::string_view(g.name()) != "Mesh") continue;  // Brick, Sphere, FrameGeometry...: not meshes
    PendingGeometry p;
    p.node = g;
    p.owner_path = frame_path;
    pending_geometry_.push_back(p);
  }
}

// 3.x/2.x: VisibleObject with geometry_files (2.x) or GeometrySet of DisplayGeometry (3.x).
void Reader::collect_visible_object(pugi::xml_node body_node, int body) {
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

void Reader::read_bodies_4x() {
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

// Geometry::generateDecorations draws nothing when Appearance's visible is false; files older
// than 30505 said so with representation 0 (Appearance::updateFromXMLNode). A <visible> on
// the geometry itself is read too.
bool Reader::geometry_visible(pugi::xml_node g) const {
  const auto appearance = g.child("Appearance");
  if (appearance.child("visible")) return xml::child_bool(doc_, appearance, "visible", true);
  if (appearance && m_.version < 30505 && appearance.child("representation") &&
      xml::child_double(doc_, appearance, "representation", 3.0) == 0.0) {
    return false;
  }
  return xml::child_bool(doc_, g, "visible", true);
}

void Reader::resolve_geometry() {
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

}  // namespace osimskin::osim::model_reader
