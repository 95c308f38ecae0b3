// The template's hip joint centres moved to the model's hip width: a rig correction, with the
// skin left where it is.
//
// MakeHuman places its hip joints under the middle of each thigh's top, 21-22 cm apart for an
// average adult; the hip joint centres of OpenSim's models (and of the anatomy: the femoral head
// sits medial to the greater trochanter, deep in the groin) are 16-18 cm apart. Scaling the
// pelvis's width by the ratio of those distances (0.72-0.82) squeezed the template's whole pelvis
// and pressed the thighs into each other. Here the two hip joints move instead, towards each other
// along the line between them, until their distance is the model's divided by the template's
// overall scale (the median limb scale of eq. 1), so that after scaling it is the model's:
//
//   a_r, a_l   template hip centres;  b_r, b_l  the model's, at its default pose;  g  the scale
//   D = |b_r - b_l| / g;  each hip moves by (|a_r - a_l| - D) / 2 along (a_other - a_self) / |.|
//
// The thigh's bones start at the moved joint (their heads, and the tails of the bones that end
// there); the skin, its weights and the markers do not move. Nothing moves when the template's
// hips are already narrower than D (the skin is then the one to fit), or lack a side.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "osimskin/body/template.hpp"
#include "osimskin/fit/correspondences.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::fit {

struct HipPlacement {
  double template_width = 0.0;  // |a_r - a_l| before, m
  double target_width = 0.0;    // D, m
  double moved = 0.0;           // each hip's move, m (0 when not applied)
  bool applied = false;
};

// Moves the hip joints in `tmpl` (bone heads, coincident parent tails, named joints). Call
// update_template_points afterwards.
HipPlacement place_hip_joints(body::BodyTemplate& tmpl, const std::vector<JointCorrespondence>& cs,
                              const osim::Model& model, const Eigen::VectorXd& q_default, double scale,
                              double tolerance = 0.002);

}  // namespace osimskin::fit
