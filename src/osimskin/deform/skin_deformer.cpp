#include "osimskin/deform/skin_deformer.hpp"

#include <optional>

#include "osimskin/core/error.hpp"
#include "osimskin/deform/bone_transforms.hpp"
#include "osimskin/deform/dual_quaternion_skinning.hpp"
#include "osimskin/deform/linear_blend_skinning.hpp"
#include "osimskin/deform/scape_deformer.hpp"
#include "osimskin/deform/skin_joints.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::deform {

Method parse_method(std::string_view name) {
  if (name == "lbs") return Method::lbs;
  if (name == "dqs") return Method::dqs;
  if (name == "scape") return Method::scape;
  throw InputError("", "--deform", fmt::format("'{}' is not a skinning method: expected lbs, dqs or scape", name));
}

const char* method_name(Method m) {
  switch (m) {
    case Method::lbs: return "lbs";
    case Method::dqs: return "dqs";
    case Method::scape: return "scape";
  }
  return "?";
}

VolumeMode parse_volume_mode(std::string_view name) {
  if (name == "auto") return VolumeMode::automatic;
  if (name == "keep") return VolumeMode::keep;
  if (name == "free") return VolumeMode::free;
  throw InputError("", "--volume", fmt::format("'{}' is not a volume mode: expected auto, keep or free", name));
}

bool keeps_volume(Method method, VolumeMode mode) {
  return mode == VolumeMode::keep || (mode == VolumeMode::automatic && method != Method::lbs);
}

struct SkinDeformer::Impl {
  const osim::Model& model;
  const fit::FittedBody& body;
  Method method;
  std::vector<RigidTransform> inverse_bind, x_gb, bones;
  std::vector<DualQuaternion> dq;
  MatrixX3dR lbs;
  std::optional<ScapeDeformer> scape;
  std::optional<VolumeCorrection> volume;
  VolumeCorrectionStats no_stats;
};

SkinDeformer::SkinDeformer(const osim::Model& model, const fit::FittedBody& body, Method method, VolumeMode volume)
    : impl_(new Impl{model, body, method, inverse_bind(body.bind), {}, {}, {}, {}, std::nullopt, std::nullopt, {}}) {
  if (body.bind.size() != model.bodies.size()) {
    throw std::invalid_argument("SkinDeformer: the fitted body has a bind transform per body of another model");
  }
  impl_->x_gb.resize(model.bodies.size());
  impl_->bones.resize(model.bodies.size());
  impl_->dq.resize(model.bodies.size());
  if (method == Method::scape) {
    impl_->lbs.resize(body.rest_vertices.rows(), 3);
    impl_->scape.emplace(body, nullptr, scape_options_for(model));
  }
  if (keeps_volume(method, volume)) {
    const std::vector<SkinJoint> joints = skin_joints(model, body);
    impl_->volume.emplace(body, joints);
  }
}

SkinDeformer::~SkinDeformer() = default;
SkinDeformer::SkinDeformer(SkinDeformer&&) noexcept = default;
SkinDeformer& SkinDeformer::operator=(SkinDeformer&&) noexcept = default;

void SkinDeformer::deform(const double* q, Eigen::Ref<MatrixX3dR> out) {
  Impl& s = *impl_;
  osim::body_transforms(s.model, q, s.x_gb);
  bone_transforms(s.x_gb, s.inverse_bind, s.bones);
  switch (s.method) {
    case Method::lbs: linear_blend_skinning(s.body, s.bones, out); break;
    case Method::dqs:
      bone_dual_quaternions(s.bones, s.dq);
      dual_quaternion_skinning(s.body, s.dq, out);
      break;
    case Method::scape:
      linear_blend_skinning(s.body, s.bones, s.lbs);
      s.scape->deform(s.lbs, s.bones, out);
      break;
  }
  if (s.volume) s.volume->apply(s.bones, out);
}

std::span<const RigidTransform> SkinDeformer::x_gb() const { return impl_->x_gb; }

std::span<const RigidTransform> SkinDeformer::bones() const { return impl_->bones; }

const VolumeCorrectionStats& SkinDeformer::volume_stats() const {
  return impl_->volume ? impl_->volume->last_stats() : impl_->no_stats;
}

std::string SkinDeformer::description() const {
  std::string out = impl_->method == Method::scape ? std::string("scape (") + impl_->scape->source_name() + ")"
                                                    : std::string(method_name(impl_->method));
  if (impl_->volume) out += ", volume kept";
  return out;
}

Method SkinDeformer::method() const { return impl_->method; }

}  // namespace osimskin::deform
