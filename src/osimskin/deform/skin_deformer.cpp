#include "osimskin/deform/skin_deformer.hpp"

#include <algorithm>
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
  throw InputError("", "skinning method",
                   fmt::format("'{}' is not a skinning method: expected lbs, dqs or scape", name));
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
  throw InputError("", "volume mode", fmt::format("'{}' is not a volume mode: expected auto, keep or free", name));
}

bool keeps_volume(Method method, VolumeMode mode) {
  return mode == VolumeMode::keep || (mode == VolumeMode::automatic && method != Method::lbs);
}

ContactMode parse_contact_mode(std::string_view name) {
  if (name == "auto") return ContactMode::automatic;
  if (name == "on") return ContactMode::on;
  if (name == "off") return ContactMode::off;
  throw InputError("", "contact mode", fmt::format("'{}' is not a contact mode: expected auto, on or off", name));
}

bool resolves_contact(Method method, ContactMode mode) {
  return mode == ContactMode::on || (mode == ContactMode::automatic && method != Method::lbs);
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
  std::optional<SkinContact> contact;
  VolumeCorrectionStats no_stats;
  SkinContactStats contact_stats;
};

SkinDeformer::SkinDeformer(const osim::Model& model, const fit::FittedBody& body, Method method, VolumeMode volume,
                           ContactMode contact_mode)
    : impl_(new Impl{model,
                     body,
                     method,
                     inverse_bind(body.bind),
                     {},
                     {},
                     {},
                     {},
                     std::nullopt,
                     std::nullopt,
                     std::nullopt,
                     {},
                     {}}) {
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
  const bool contact = resolves_contact(method, contact_mode);
  if (keeps_volume(method, volume)) {
    const std::vector<SkinJoint> joints = skin_joints(model, body);
    VolumeCorrectionOptions options;
    // What contact dents is given back in the joints' zones, to the rest volume exactly (run:
    // without it the dents cost up to 1.4 % of the body's volume).
    options.whole_skin = contact;
    impl_->volume.emplace(body, joints, options);
  }
  if (contact) {
    SkinContactOptions options;
    options.rigid_parts = method != Method::scape;
    impl_->contact.emplace(body, firm_vertices(model, body), triangle_digit_groups(model, body), options,
                           hand_parts(model, body));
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
  if (s.contact) {
    s.contact->apply(out);
    s.contact_stats = s.contact->last_stats();
    if (s.volume && s.contact_stats.moved_vertices > 0) {
      s.volume->apply(s.bones, out);
      s.contact->apply(out, true);
      // The frame's figures: what the skinning left, what the last contact step left.
      const SkinContactStats& last = s.contact->last_stats();
      s.contact_stats.pairs_after = last.pairs_after;
      s.contact_stats.passes += last.passes;
      s.contact_stats.moved_vertices = std::max(s.contact_stats.moved_vertices, last.moved_vertices);
      s.contact_stats.max_push = std::max(s.contact_stats.max_push, last.max_push);
      s.contact_stats.max_move = std::max(s.contact_stats.max_move, last.max_move);
      s.contact_stats.max_hand_shift = std::max(s.contact_stats.max_hand_shift, last.max_hand_shift);
    }
  }
}

std::span<const RigidTransform> SkinDeformer::x_gb() const { return impl_->x_gb; }

std::span<const RigidTransform> SkinDeformer::bones() const { return impl_->bones; }

const VolumeCorrectionStats& SkinDeformer::volume_stats() const {
  return impl_->volume ? impl_->volume->last_stats() : impl_->no_stats;
}

const SkinContactStats& SkinDeformer::contact_stats() const { return impl_->contact_stats; }

std::string SkinDeformer::description() const {
  std::string out = impl_->method == Method::scape ? std::string("scape (") + impl_->scape->source_name() + ")"
                                                   : std::string(method_name(impl_->method));
  if (impl_->volume) out += ", volume kept";
  if (impl_->contact) out += ", contact";
  return out;
}

Method SkinDeformer::method() const { return impl_->method; }

}  // namespace osimskin::deform
