// The trunk's height, hips to shoulders, matched to the model's: a step of the fit that eq. 1 of
// BASH (Schleicher et al., GRAPP 2021) lacks.
//
// Per-body scaling gives the trunk one uniform scale from its own segment pairs (lumbar to
// shoulder), but the lumbar joint sits at a different height above the hips in every model and
// template (OpenSim's gait models put it 15 cm above the hip centres, the MakeHuman template 9 cm),
// so the distance from the hips to the shoulders can stay several centimetres short (Hamner
// 2010: 6 cm of 52). Pose matching then makes it up by tilting the pelvis 30 degrees and bending
// the lumbar joint the other way, a bind pose no skinning recovers from. Here the template is
// stretched along its trunk axis instead, between the hip and shoulder heights only:
//
//   h, s     midpoints of the template's hip and shoulder joint centres; u = (s - h) / |s - h|
//   r        |model's hips-to-shoulders| / |s - h|, the model at its default pose
//   t(p)     = (p - h) . u, a point's height along the trunk
//   trunk    (pelvis, trunk, head and unmapped parts)  p += (r - 1) clamp(t, 0, |s - h|) u
//   arms     (clavicle, scapula, humerus, ulna, radius, hand)  p += (r - 1) |s - h| u, rigidly
//   legs     unchanged
//
// each vertex by its skin weights over these groups, bones and joints by their bone's group, so
// the neck and head ride up rigidly with the shoulders and the legs do not move.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "osimskin/body/template.hpp"
#include "osimskin/fit/body_map.hpp"
#include "osimskin/fit/correspondences.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::fit {

struct TrunkStretch {
  double ratio = 1.0;            // r; 1 when not applied
  double template_length = 0.0;  // |s - h| before, m
  double model_length = 0.0;     // m
  bool applied = false;
};

// Applies the stretch when the correspondences hold both hips and both shoulders and r differs
// from 1 by more than `tolerance`; r is clamped to [0.85, 1.2] (beyond that the correspondences,
// not the proportions, are wrong). Call update_template_points afterwards.
TrunkStretch stretch_trunk_to_model(body::BodyTemplate& tmpl, const BodyMap& map,
                                    const std::vector<JointCorrespondence>& cs, const osim::Model& model,
                                    const Eigen::VectorXd& q_default, double tolerance = 0.005);

}  // namespace osimskin::fit
