// Bone transforms of BASH's pose transformation (Schleicher et al., "BASH: Biomechanical
// Animated Skinned Human for Visualization of Kinematics and Muscle Activity", GRAPP 2021;
// src/osimskin/README.md step 4):
//
//   M_B(t) = X_GB(q(t)) * X_GB(q0)^-1            for every body B
//
// X_GB(q) is body B's frame in ground at coordinates q (osim::body_transforms) and
// X_GB(q0) = FittedBody::bind[B] its frame in the bind pose, so M_B(t) carries a point bound to
// B from the rest skin (ground, bind pose) to its place at frame t, in ground.
//
// Shapes: one RigidTransform per model body (Model::bodies order, body 0 = ground) in every
// span. The per-frame functions allocate nothing.
#pragma once

#include <span>
#include <vector>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::deform {

// Precompute: X_GB(q0)^-1 for each body, once per fitted body.
std::vector<RigidTransform> inverse_bind(std::span<const RigidTransform> bind);

// out[B] = x_gb[B] * inverse_bind[B]. All spans the same size (std::invalid_argument otherwise);
// out may be x_gb itself.
void bone_transforms(std::span<const RigidTransform> x_gb, std::span<const RigidTransform> inverse_bind,
                     std::span<RigidTransform> out);

// Forward kinematics then the above, with `out` as the only buffer: q holds every coordinate in
// internal units with couplers applied (as osim::body_transforms expects);
// out.size() == inverse_bind.size() == model.bodies.size().
void bone_transforms(const osim::Model& model, const double* q, std::span<const RigidTransform> inverse_bind,
                     std::span<RigidTransform> out);

}  // namespace osimskin::deform
