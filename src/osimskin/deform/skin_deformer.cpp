#include "osimskin/deform/skin_deformer.hpp"

#include <optional>

#include "osimskin/core/error.hpp"
#include "osimskin/deform/bone_transforms.hpp"
#include "osimskin/deform/dual_quaternion_skinning.hpp"
#include "osimskin/deform/linear_blend_skinning.hpp"
#include "osimskin/deform/scape_deformer.hpp"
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

struct SkinDeformer::Impl {
  const osim::Model& model;
  const fit::FittedBody& body;
  Method method;
  std::vector<RigidTransform> inverse_bind, x_gb, bones;
  std::vector<DualQuaternion> dq;
  MatrixX3dR lbs;
  std::optional<ScapeDeformer> scape;
};

SkinDeformer::SkinDeformer(const osim::Model& model, const fit::FittedBody& body, Method method)
    : impl_(new Impl{model, body, method, inverse_bind(body.bind), {}, {}, {}, {}, std::nullopt}) {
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
}

std::span<const RigidTransform> SkinDeformer::x_gb() const { return impl_->x_gb; }

std::string SkinDeformer::description() const {
  if (impl_->method == Method::scape) return std::string("scape (") + impl_->scape->source_name() + ")";
  return method_name(impl_->method);
}

Method SkinDeformer::method() const { return impl_->method; }

}  // namespace osimskin::deform
