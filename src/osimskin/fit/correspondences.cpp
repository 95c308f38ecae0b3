#include "osimskin/fit/correspondences.hpp"

namespace osimskin::fit {

namespace {

const char* side_suffix(Side s) { return s == Side::right ? "_r" : s == Side::left ? "_l" : ""; }

// The anatomical joint between a parent role and a child role, or "" when the pair is not one
// whose centre the template defines well (radio-ulnar, subtalar, scapulothoracic...).
std::string anatomical_joint(Role parent, Role child) {
  if (parent == Role::pelvis && child == Role::femur) return "hip";
  if (parent == Role::femur && child == Role::tibia) return "knee";
  if (parent == Role::tibia && (child == Role::talus || child == Role::calcn)) return "ankle";
  if ((parent == Role::calcn || parent == Role::talus) && child == Role::toes) return "mtp";
  if (parent == Role::pelvis && child == Role::trunk) return "lumbar";
  if (parent == Role::trunk && child == Role::head) return "neck";
  if ((parent == Role::trunk || parent == Role::clavicle || parent == Role::scapula) && child == Role::humerus)
    return "shoulder";
  if (parent == Role::humerus && (child == Role::ulna || child == Role::radius)) return "elbow";
  if ((parent == Role::radius || parent == Role::ulna) && child == Role::hand) return "wrist";
  return "";
}

// The template bones whose heads are the template's centre for that anatomical joint: the
// bones of the child role whose parent bone belongs to another role.
std::vector<int> entry_bones(const body::BodyTemplate& tmpl, Role child_role, Side side, const std::string& joint) {
  std::vector<int> out;
  for (std::size_t i = 0; i < tmpl.bones.size(); ++i) {
    const BodyRole r = template_bone_role(tmpl.bones[i].name);
    Role role = r.role;
    // Template talus bones (BASH) count as the ankle's entry too.
    if (joint == "ankle" && role == Role::talus) role = Role::calcn;
    if (joint == "ankle" && child_role == Role::talus) child_role = Role::calcn;
    if (role != child_role) continue;
    if (r.side != side && side != Side::middle) continue;
    const int p = tmpl.bones[i].parent;
    if (p < 0) continue;
    const BodyRole pr = template_bone_role(tmpl.bones[p].name);
    Role prole = pr.role;
    if (joint == "ankle" && prole == Role::talus)
      continue;  // BASH: calcn's parent is talus; the talus bone is the entry
    if (prole == role) continue;
    if (prole == Role::none) continue;
    out.push_back(static_cast<int>(i));
  }
  return out;
}

}  // namespace

void update_template_points(std::vector<JointCorrespondence>& cs, const body::BodyTemplate& tmpl) {
  for (auto& c : cs) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int b : c.template_bones) sum += tmpl.bones[b].head;
    c.template_point = sum / static_cast<double>(std::max<std::size_t>(1, c.template_bones.size()));
  }
}

std::vector<JointCorrespondence> find_joint_correspondences(const osim::Model& model, const BodyMap& map,
                                                            const body::BodyTemplate& tmpl) {
  std::vector<JointCorrespondence> out;
  for (std::size_t j = 0; j < model.joints.size(); ++j) {
    const auto& joint = model.joints[j];
    const BodyRole& parent = map.roles[joint.parent_body];
    const BodyRole& child = map.roles[joint.child_body];
    const std::string name = anatomical_joint(parent.role, child.role);
    if (name.empty()) continue;
    JointCorrespondence c;
    c.name = name + side_suffix(child.side);
    c.joint = static_cast<int>(j);
    c.body = joint.child_body;
    c.body_point = joint.child_offset.translation;
    // The elbow's centre is where the forearm starts, whichever forearm bone the model hangs there.
    const Role entry_role = name == "elbow" ? Role::ulna : child.role;
    c.template_bones = entry_bones(tmpl, entry_role, child.side, name);
    if (c.template_bones.empty()) continue;
    bool duplicate = false;
    for (const auto& o : out) duplicate |= o.name == c.name;
    if (duplicate) continue;  // e.g. two trunk bodies: the first (lowest) joint keeps the name
    out.push_back(std::move(c));
  }
  update_template_points(out, tmpl);
  return out;
}

}  // namespace osimskin::fit
