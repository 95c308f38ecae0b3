// Markers that are not on the skin. Marker sets of OpenSim models often carry virtual markers
// at joint centres (RHJC, LKJC, RSJC, REJC, ... in the Hamner and Rajagopal models; computed
// from functional or regression methods during scaling) or at internal landmarks (a tibial
// plateau). Carried onto the skin by the fit's closest-point matching they would pull the pose
// several centimetres (a hip centre lies 8-9 cm under the skin) and spoil the marker-to-skin
// figures, so the fit leaves them out of the skin matching and reports them apart.
//
// A marker is internal when
//   (a) its name says joint centre: "jc" not followed by a letter (RHJC, L_KJC, hjc_r, R.SJC)
//       or "jointcent"/"joint_cent" anywhere (case-insensitive), or
//   (b) at the model's default coordinates it lies within `joint_tolerance` of the centre of a
//       joint of its own body (as parent or child): skin markers over bony landmarks sit 2.5 cm
//       or more from the nearest joint centre in every model in the shared data (heel 2.7 cm,
//       lateral epicondyle 3.2 cm), joint-centre markers within 1.4 cm.
#pragma once

#include <string>
#include <vector>

#include "osimskin/osim/model.hpp"

namespace osimskin::fit {

// One entry per model marker: empty for a skin marker, else why it is internal.
std::vector<std::string> internal_marker_reasons(const osim::Model& model, double joint_tolerance = 0.015);

// Whether the name alone says joint centre (rule (a) above).
bool joint_centre_marker_name(const std::string& name);

}  // namespace osimskin::fit
