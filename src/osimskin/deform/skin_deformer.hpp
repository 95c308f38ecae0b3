// Deforms a fitted body frame after frame with one method, keeping what a method precomputes
// (the inverse bind transforms; SCAPE's factorized eq. 4 solve) and every buffer between frames,
// so a frame allocates nothing:
//   lbs    linear blend skinning (linear_blend_skinning.hpp)
//   dqs    dual quaternion skinning (dual_quaternion_skinning.hpp)
//   scape  SCAPE space from the linear-blend-skinned skin (scape_deformer.hpp)
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/deform/types.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::deform {

enum class Method { lbs, dqs, scape };

// "lbs", "dqs", "scape"; InputError (where "--deform") otherwise.
Method parse_method(std::string_view name);
const char* method_name(Method m);

class SkinDeformer {
 public:
  SkinDeformer(const osim::Model& model, const fit::FittedBody& body, Method method);
  ~SkinDeformer();
  SkinDeformer(SkinDeformer&&) noexcept;
  SkinDeformer& operator=(SkinDeformer&&) noexcept;

  // The skin at coordinates q (model.dof() values, internal units, couplers applied) into out
  // (V x 3, sized by the caller). The bodies' transforms in ground are left in x_gb().
  void deform(const double* q, Eigen::Ref<MatrixX3dR> out);
  std::span<const RigidTransform> x_gb() const;
  // The method as run, e.g. "dqs" or "scape (blended)".
  std::string description() const;
  Method method() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace osimskin::deform
