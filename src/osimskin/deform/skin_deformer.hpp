// Deforms a fitted body frame after frame with one method, keeping what a method precomputes
// (the inverse bind transforms; SCAPE's factorized eq. 4 solve) and every buffer between frames,
// so a frame allocates nothing:
//   lbs    linear blend skinning (linear_blend_skinning.hpp)
//   dqs    dual quaternion skinning (dual_quaternion_skinning.hpp)
//   scape  SCAPE space from the linear-blend-skinned skin (scape_deformer.hpp)
// then, by default for dqs and scape, the volume correction at the joints (volume_correction.hpp);
// lbs is left as the paper ran it, the baseline. Then, by default for dqs and scape too, contact
// (skin_contact.hpp): the parts that the skinning pressed into each other are flattened against
// each other. Contact dents the skin, so with the volume held the correction runs again after it,
// with its whole-skin step (the body's rest volume exactly), and contact once more to settle
// what that pressed back in.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/deform/skin_contact.hpp"
#include "osimskin/deform/volume_correction.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::deform {

enum class Method { lbs, dqs, scape };

// "lbs", "dqs", "scape"; InputError (where "skinning method") otherwise.
Method parse_method(std::string_view name);
const char* method_name(Method m);

// Whether the skin's volume is held at the joints: automatic = for dqs and scape, not for lbs.
enum class VolumeMode { automatic, keep, free };
// "auto", "keep", "free"; InputError (where "volume mode") otherwise.
VolumeMode parse_volume_mode(std::string_view name);
bool keeps_volume(Method method, VolumeMode mode);

// Whether parts pressed into each other are put in contact: automatic = for dqs and scape.
enum class ContactMode { automatic, on, off };
// "auto", "on", "off"; InputError (where "contact mode") otherwise.
ContactMode parse_contact_mode(std::string_view name);
bool resolves_contact(Method method, ContactMode mode);

class SkinDeformer {
 public:
  SkinDeformer(const osim::Model& model, const fit::FittedBody& body, Method method,
               VolumeMode volume = VolumeMode::automatic, ContactMode contact = ContactMode::automatic);
  ~SkinDeformer();
  SkinDeformer(SkinDeformer&&) noexcept;
  SkinDeformer& operator=(SkinDeformer&&) noexcept;

  // The skin at coordinates q (model.dof() values, internal units, couplers applied) into out
  // (V x 3, sized by the caller). The bodies' transforms in ground are left in x_gb().
  void deform(const double* q, Eigen::Ref<MatrixX3dR> out);
  std::span<const RigidTransform> x_gb() const;
  // The bone transforms M_B of the last frame (bone_transforms.hpp).
  std::span<const RigidTransform> bones() const;
  // The volume correction of the last frame (zeros when it does not run).
  const VolumeCorrectionStats& volume_stats() const;
  // The contact step of the last frame (zeros when it does not run).
  const SkinContactStats& contact_stats() const;
  // The method as run, e.g. "dqs, volume kept, contact" or "scape (blended rotations)".
  std::string description() const;
  Method method() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace osimskin::deform
