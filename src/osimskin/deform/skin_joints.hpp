// The joints of a fitted skin, for the volume correction (volume_correction.hpp): one per body
// with skin weights whose nearest ancestor also has skin weights. Bodies without skin in between
// (gait2392's talus between tibia and calcaneus) are passed over; the joint's centre is that of
// the topmost joint of the chain (the ankle there), taken at the bind pose: the origin of the
// joint's child frame, X_GB(q0) X_BM.
#pragma once

#include <vector>

#include "osimskin/deform/volume_correction.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::deform {

std::vector<SkinJoint> skin_joints(const osim::Model& model, const fit::FittedBody& body);

}  // namespace osimskin::deform
