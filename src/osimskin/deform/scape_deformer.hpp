// BASH's transformation into SCAPE space, per frame (Schleicher et al., GRAPP 2021, section 5.2;
// SCAPE: Anguelov et al., SIGGRAPH 2005): from the linear-blend-skinned skin and the frame's bone
// transforms to a skin whose triangles follow per-triangle transforms T_f, by the vertex solve of
// eq. 4 and a global rigid registration back onto the skinned mesh.
//
// Two sources of T_f (source() says which one runs):
//  - learned: a SCAPE pose model (scape_model.hpp) over the same vertices as the fitted body.
//    Per part p, R_p = Kabsch(template part -> skinned part) (eq. 2); joint twists from adjacent
//    parts (eq. 3's r = B^T rho(R_part1^T R_part0)); Q_f from the regression (eq. 3), and
//      T_f = R_p(f) Q_f R0_p(f),   R0_p = Kabsch(fitted rest part -> SCAPE template part),
//    so the rest edges of eq. 4 are the fitted body's (its proportions are kept; BASH used the
//    SCAPE template's own edges and then a scaled alignment) and R0 carries them into the frame
//    the regression was learned in (identity when the fitted rest pose is the template's).
//  - blended (no learned model): each triangle's rotation is the normalised blend of its bodies'
//    rotation quaternions (signs aligned to its dominant body), weighted by the summed skin
//    weights of its three vertices (top 4 bodies kept), and T_f = that rotation. The bodies'
//    rotations are those of the bone transforms M_B (default) or, optionally, Kabsch rotations of
//    each body's region (the vertices it dominates) from rest to the skinned mesh. Eq. 4 then
//    joins the parts smoothly with no training data.
//
// Placement: BASH registers the solved mesh rigidly onto the skinned one, which shifted the feet
// (the paper's reported problem); a rigid registration weighted to the feet still left them
// 6-14 mm off in stance, as the solve bends the legs' own shape. By default the feet and the
// pelvis are instead held in the solve itself: their vertices are soft positions (weights 10 and
// 1) pulled to their skinned places, and the solve joins the rest in between. Measured on the
// Hamner run (every 20th frame): sole error 14 mm -> 0.5 mm; deep bones inside 53% with the feet
// alone, 88% with the pelvis held too (LBS: 93%), for a whole-body volume change of 4.6% against
// 3.5% (gait2392 walk: 59% -> 88% inside, volume 0.8% -> 2.0%). Holding the torso too adds 3
// points of containment on the run for another half point of volume; not the default. The hands
// are held like the feet (weight 10): the arms otherwise hang free off the torso in the solve and
// drifted off their bones (run: deep bones 93.4 % -> 99.1 %, since the fit's refinement). With no
// soft positions, the Procrustes registration weighted per vertex by
// sum_k w_k * body_weight[b_k] (foot bodies foot_weight) runs as before.
//
// Shapes: lbs and out V x 3 (row-major, caller-sized, out must not be lbs); bones one M_B per body.
// deform() allocates nothing.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/deform/body_roles.hpp"
#include "osimskin/deform/deformation_gradient_solve.hpp"
#include "osimskin/deform/scape_model.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::deform {

enum class GradientSource { learned, blended };
const char* gradient_source_name(GradientSource source);  // "learned SCAPE model", "blended rotations"

enum class PartRotationSource { bone_transforms, kabsch };

struct ScapeDeformerOptions {
  SparseSolver solver = SparseSolver::cholmod;
  PartRotationSource blended_rotations = PartRotationSource::bone_transforms;  // blended source only
  // One registration weight per body (FittedBody::body_names order); empty: foot bodies
  // (is_foot_body) get foot_weight, the others 1.
  std::vector<double> registration_body_weights;
  double foot_weight = 100.0;
  bool register_rigidly = true;  // false: leave the eq. 4 result where its anchors put it
  // Soft positions (deformation_gradient_solve.hpp): every vertex pulled towards its skinned
  // position with lambda_v = sum_k w_k lambda[b_k], lambda = foot_position_weight on the foot
  // bodies, hand_position_weight on the hands, root_position_weight on root_body (scape_options_for: the model's first body under
  // ground, the pelvis of every gait and full-body model; -1: none) and position_weight
  // elsewhere. With any positive, the solve itself
  // places the skin and the rigid registration is skipped (it would move the feet off their
  // skinned places again).
  double position_weight = 0.0;
  double foot_position_weight = 10.0;
  // The hands too (is_hand_body): they end the arms' chains as the feet end the legs', and with
  // the arms free the solve carried the forearms off their bones (figures in docs/quality.md).
  double hand_position_weight = 10.0;
  double root_position_weight = 1.0;
  int root_body = -1;
};

// The options every command uses for a model: the defaults with the model's root body held.
ScapeDeformerOptions scape_options_for(const osim::Model& model);

class ScapeDeformer {
 public:
  // Precomputes everything that depends only on the body (and model): the factorised eq. 4
  // matrix, rest edges, per-triangle blend weights or regression, registration weights.
  // model == nullptr selects the blended source; the model is copied from (not kept). InputError
  // (naming the model file) when the model does not fit the body (vertex count, a body triangle
  // that is not a model triangle); std::invalid_argument for an inconsistent body.
  explicit ScapeDeformer(const fit::FittedBody& body, const ScapeModel* model = nullptr,
                         ScapeDeformerOptions options = {});
  ~ScapeDeformer();
  ScapeDeformer(ScapeDeformer&&) noexcept;
  ScapeDeformer& operator=(ScapeDeformer&&) noexcept;

  GradientSource source() const;
  const char* source_name() const { return gradient_source_name(source()); }

  // One frame: lbs = the frame's LBS skin, bones = the frame's M_B (one per body; the learned
  // source reads only lbs). Uses the deformer's own buffers: one frame at a time per instance.
  void deform(Eigen::Ref<const MatrixX3dR> lbs, std::span<const RigidTransform> bones, Eigen::Ref<MatrixX3dR> out);

  // The last frame's per-triangle transforms T_f and registration.
  std::span<const Eigen::Matrix3d> gradients() const;
  const RigidTransform& registration() const;
  const DeformationGradientSolver& solver() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace osimskin::deform
