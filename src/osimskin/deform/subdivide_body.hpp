// The fitted body one level finer by Loop subdivision (geometry/subdivide.hpp), its skin weights
// carried along: an old vertex keeps its weights; a new vertex gets the average of its edge's two
// endpoints' weights per body, the 4 largest kept and renormalised to sum 1.
#pragma once

#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::deform {

// rest_vertices and triangles subdivided, weights as above, everything else (names, q0, bind)
// copied.
fit::FittedBody loop_subdivide(const fit::FittedBody& body);

}  // namespace osimskin::deform
