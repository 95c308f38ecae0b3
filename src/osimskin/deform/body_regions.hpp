// The skin's body regions: each triangle labelled with the body that carries it most, the
// regions geometry/mesh_volume.hpp's region_volumes and the quality measures work over.
#pragma once

#include <vector>

#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::deform {

// The region of each triangle: the body with the largest summed weight of its vertices (ties: the
// lower body index); -1 when none of its vertices has a weight.
std::vector<int> triangle_dominant_body(const fit::FittedBody& body);

}  // namespace osimskin::deform
