#include "osimskin/fit/trunk_height.hpp"

#include <algorithm>
#include <map>
#include <string>

#include "osimskin/osim/kinematics.hpp"

namespace osimskin::fit {

namespace {

enum class Group { trunk, arm, leg };

Group group_of(Role r) {
  switch (r) {
    case Role::femur:
    case Role::patella:
    case Role::tibia:
    case Role::talus:
    case Role::calcn:
    case Role::toes: return Group::leg;
    case Role::clavicle:
    case Role::scapula:
    case Role::humerus:
    case Role::ulna:
    case Role::radius:
    case Role::hand: return Group::arm;
    default: return Group::trunk;
  }
}

}  // namespace

TrunkStretch stretch_trunk_to_model(body::BodyTemplate& tmpl, const BodyMap& map,
                                    const std::vector<JointCorrespondence>& cs, const osim::Model& model,
                                    const Eigen::VectorXd& q_default, double tolerance) {
  TrunkStretch out;
  std::vector<int> hips, shoulders;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    if (cs[i].name.rfind("hip_", 0) == 0) hips.push_back(static_cast<int>(i));
    if (cs[i].name.rfind("shoulder_", 0) == 0) shoulders.push_back(static_cast<int>(i));
  }
  if (hips.size() != 2 || shoulders.size() != 2) return out;
  const auto x = osim::body_transforms(model, q_default);
  auto mid = [&](const std::vector<int>& g, bool of_model) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (int i : g) s += of_model ? x[cs[i].body].apply(cs[i].body_point) : cs[i].template_point;
    return Eigen::Vector3d(s / static_cast<double>(g.size()));
  };
  const Eigen::Vector3d h = mid(hips, false), s = mid(shoulders, false);
  out.template_length = (s - h).norm();
  out.model_length = (mid(shoulders, true) - mid(hips, true)).norm();
  if (out.template_length < 1e-3) return out;
  const double r = std::clamp(out.model_length / out.template_length, 0.85, 1.2);
  out.ratio = r;
  if (std::abs(r - 1.0) <= tolerance) {
    out.ratio = 1.0;
    return out;
  }
  const Eigen::Vector3d u = (s - h) / out.template_length;
  const double len = out.template_length;
  auto shift = [&](const Eigen::Vector3d& p, Group g) -> Eigen::Vector3d {
    switch (g) {
      case Group::leg: return Eigen::Vector3d::Zero();
      case Group::arm: return (r - 1.0) * len * u;
      case Group::trunk: return (r - 1.0) * std::clamp((p - h).dot(u), 0.0, len) * u;
    }
    return Eigen::Vector3d::Zero();
  };
  std::vector<Group> bone_group(tmpl.bones.size(), Group::trunk);
  for (std::size_t b = 0; b < tmpl.bones.size(); ++b) {
    const int body = map.body_of_bone[b];
    if (body > 0) bone_group[b] = group_of(map.roles[static_cast<std::size_t>(body)].role);
  }
  // Markers on the skin move with their nearest vertex.
  std::vector<Eigen::Index> marker_vertex;
  for (const auto& [name, p] : tmpl.markers) {
    Eigen::Index best = 0;
    (tmpl.vertices.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff(&best);
    marker_vertex.push_back(best);
  }
  const MatrixX3dR before = tmpl.vertices;
  for (int v = 0; v < tmpl.weights.vertex_count(); ++v) {
    const Eigen::Vector3d p = tmpl.vertices.row(v).transpose();
    double w_group[3] = {0.0, 0.0, 0.0};
    double total = 0.0;
    for (int k = tmpl.weights.offsets[v]; k < tmpl.weights.offsets[v + 1]; ++k) {
      w_group[static_cast<int>(bone_group[static_cast<std::size_t>(tmpl.weights.bones[k])])] += tmpl.weights.weights[k];
      total += tmpl.weights.weights[k];
    }
    if (total <= 0.0) {
      tmpl.vertices.row(v) += shift(p, Group::trunk).transpose();
      continue;
    }
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    for (int g = 0; g < 3; ++g) {
      if (w_group[g] > 0.0) d += (w_group[g] / total) * shift(p, static_cast<Group>(g));
    }
    tmpl.vertices.row(v) += d.transpose();
  }
  std::map<std::string, Group> group_by_bone;
  for (std::size_t b = 0; b < tmpl.bones.size(); ++b) {
    auto& bone = tmpl.bones[b];
    group_by_bone[bone.name] = bone_group[b];
    const Eigen::Vector3d dh = shift(bone.head, bone_group[b]);
    if (bone.roll_reference.allFinite()) bone.roll_reference += shift(bone.roll_reference, bone_group[b]);
    bone.tail += shift(bone.tail, bone_group[b]);
    bone.head += dh;
  }
  for (auto& [name, p] : tmpl.joints) {
    const auto it = group_by_bone.find(name.substr(0, name.find("____")));
    p += shift(p, it != group_by_bone.end() ? it->second : Group::trunk);
  }
  for (std::size_t i = 0; i < tmpl.markers.size(); ++i) {
    tmpl.markers[i].second += (tmpl.vertices.row(marker_vertex[i]) - before.row(marker_vertex[i])).transpose();
  }
  out.applied = true;
  return out;
}

}  // namespace osimskin::fit
