#include "osimskin/deform/bone_transforms.hpp"

#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/osim/kinematics.hpp"

namespace osimskin::deform {

std::vector<RigidTransform> inverse_bind(std::span<const RigidTransform> bind) {
  std::vector<RigidTransform> out(bind.size());
  for (std::size_t b = 0; b < bind.size(); ++b) out[b] = bind[b].inverse();
  return out;
}

void bone_transforms(std::span<const RigidTransform> x_gb, std::span<const RigidTransform> inverse_bind,
                     std::span<RigidTransform> out) {
  if (x_gb.size() != inverse_bind.size() || out.size() != x_gb.size())
    throw std::invalid_argument(fmt::format("bone_transforms: {} body transforms, {} inverse binds, {} outputs",
                                            x_gb.size(), inverse_bind.size(), out.size()));
  for (std::size_t b = 0; b < x_gb.size(); ++b) out[b] = x_gb[b] * inverse_bind[b];
}

void bone_transforms(const osim::Model& model, const double* q, std::span<const RigidTransform> inverse_bind,
                     std::span<RigidTransform> out) {
  if (out.size() != model.bodies.size() || inverse_bind.size() != model.bodies.size())
    throw std::invalid_argument(fmt::format("bone_transforms: model has {} bodies, {} inverse binds, {} outputs",
                                            model.bodies.size(), inverse_bind.size(), out.size()));
  osim::body_transforms(model, q, out);
  for (std::size_t b = 0; b < out.size(); ++b) out[b] = out[b] * inverse_bind[b];
}

}  // namespace osimskin::deform
