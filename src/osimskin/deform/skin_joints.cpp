#include "osimskin/deform/skin_joints.hpp"

#include <stdexcept>

namespace osimskin::deform {

std::vector<SkinJoint> skin_joints(const osim::Model& model, const fit::FittedBody& body) {
  if (body.bind.size() != model.bodies.size()) {
    throw std::invalid_argument("skin_joints: the fitted body has a bind transform per body of another model");
  }
  std::vector<char> skinned(model.bodies.size(), 0);
  for (Eigen::Index v = 0; v < body.weight_bodies.rows(); ++v) {
    for (int k = 0; k < 4; ++k) {
      const int b = body.weight_bodies(v, k);
      if (b > 0 && static_cast<std::size_t>(b) < skinned.size() && body.weight_values(v, k) > 0.0f)
        skinned[static_cast<std::size_t>(b)] = 1;
    }
  }
  auto parent_of = [&](int b) {
    const int j = model.bodies[static_cast<std::size_t>(b)].joint;
    return j < 0 ? -1 : model.joints[static_cast<std::size_t>(j)].parent_body;
  };
  std::vector<SkinJoint> out;
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    if (!skinned[b]) continue;
    int top = static_cast<int>(b), parent = parent_of(top);
    while (parent > 0 && !skinned[static_cast<std::size_t>(parent)]) {
      top = parent;
      parent = parent_of(top);
    }
    if (parent <= 0) continue;  // the root, or a chain up to ground without skin
    const osim::Joint& joint =
        model.joints[static_cast<std::size_t>(model.bodies[static_cast<std::size_t>(top)].joint)];
    out.push_back(
        {parent, static_cast<int>(b), body.bind[static_cast<std::size_t>(top)].apply(joint.child_offset.translation)});
  }
  return out;
}

}  // namespace osimskin::deform
