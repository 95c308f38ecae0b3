#include "osimskin/fit/hip_joints.hpp"

#include <string>

#include "osimskin/osim/kinematics.hpp"

namespace osimskin::fit {

HipPlacement place_hip_joints(body::BodyTemplate& tmpl, const std::vector<JointCorrespondence>& cs,
                              const osim::Model& model, const Eigen::VectorXd& q_default, double scale,
                              double tolerance) {
  HipPlacement out;
  int r = -1, l = -1;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    if (cs[i].name == "hip_r") r = static_cast<int>(i);
    if (cs[i].name == "hip_l") l = static_cast<int>(i);
  }
  if (r < 0 || l < 0 || scale <= 0.0) return out;
  const auto x = osim::body_transforms(model, q_default);
  const Eigen::Vector3d ar = cs[r].template_point, al = cs[l].template_point;
  out.template_width = (ar - al).norm();
  out.target_width = (x[cs[r].body].apply(cs[r].body_point) - x[cs[l].body].apply(cs[l].body_point)).norm() / scale;
  const double move = 0.5 * (out.template_width - out.target_width);
  if (out.template_width < 1e-6 || move <= tolerance) return out;
  const Eigen::Vector3d u = (al - ar) / out.template_width;  // right to left
  auto shift_bones = [&](const std::vector<int>& bones, const Eigen::Vector3d& d) {
    for (int b : bones) {
      auto& bone = tmpl.bones[static_cast<std::size_t>(b)];
      const Eigen::Vector3d head = bone.head;
      bone.head += d;
      if (bone.parent >= 0) {
        auto& parent = tmpl.bones[static_cast<std::size_t>(bone.parent)];
        if ((parent.tail - head).norm() < 1e-4) parent.tail += d;
      }
      const std::string key = bone.name + "____head";
      for (auto& [name, p] : tmpl.joints) {
        if (name == key) p += d;
      }
    }
  };
  shift_bones(cs[r].template_bones, move * u);
  shift_bones(cs[l].template_bones, -move * u);
  out.moved = move;
  out.applied = true;
  return out;
}

}  // namespace osimskin::fit
