// Foot-sole height error: how far a deformation method moves the soles vertically relative to
// linear blend skinning, which carries each foot rigidly with its bones (the reference here:
// in stance the OpenSim foot is on the ground, so LBS's sole is where the ground is). BASH's
// SCAPE projection "shifted the feet" (Schleicher et al., GRAPP 2021, limitations); this measures
// it.
//
// Definitions (up = +Y in OpenSim, selectable):
//   foot vertices  the vertices whose dominant body (largest weight) is a foot body
//                  (procrustes.hpp is_foot_body: calcn, talus, toes, foot)
//   sole vertices  the foot vertices whose rest height is within `band` (default 1 cm) of the
//                  lowest foot vertex at rest (both feet stand on the ground in the bind pose)
//   lowest_difference    min_up(method, foot) - min_up(LBS, foot): the vertical difference of the
//                        lowest foot points (negative: the method sinks into the ground)
//   mean_difference      mean over sole vertices of up(method) - up(LBS)
//   max_abs_difference   max over sole vertices of |up(method) - up(LBS)|
// Stance is the caller's to select (e.g. frames where LBS's lowest foot point is within a few
// millimetres of its minimum over the motion); the per-vertex values are meaningful in any frame.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "osimskin/deform/body_roles.hpp"
#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::deform {

struct SoleReference {
  std::vector<int> foot_vertices;
  std::vector<int> sole_vertices;
  int up_axis = 1;
};

// std::invalid_argument when the body has no foot vertices or up_axis is not 0, 1 or 2.
SoleReference sole_reference(const fit::FittedBody& body, double band = 0.01, int up_axis = 1);

struct SoleHeightError {
  double lowest_difference = 0.0;
  double mean_difference = 0.0;
  double max_abs_difference = 0.0;
};

// method and lbs: V x 3, the same frame deformed by the method and by LBS. Allocation-free.
SoleHeightError sole_height_error(const SoleReference& reference, Eigen::Ref<const MatrixX3dR> method,
                                  Eigen::Ref<const MatrixX3dR> lbs);

}  // namespace osimskin::deform
