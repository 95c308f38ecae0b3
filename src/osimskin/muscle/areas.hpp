// Areas of influence of muscles on the skin (step 6 of src/osimskin/README.md), computed once in the bind
// pose q0 against each muscle's path at q0, as BASH does, and kept better than the paper:
//   - a vertex is in a muscle's area when it lies within max_distance (C_maxDist, 8 cm) of a
//     segment of the muscle's path polyline (the paper's rule);
//   - only on the bodies the path spans: every body the vertex is skinned to (any weight) must
//     be a body a path point is fixed in or a body between them in the tree (the paper's
//     gracilis reached into the other leg);
//   - only on the muscle's side of the bone: a vertex closer to the axis of its body's bone
//     (proximal to distal joint centre) than to the path, by more than 1 cm, is left out (the
//     paper's peroneus longus covered the whole shank);
//   - each vertex carries a weight: 1 (hard edge, the paper's) or, with a falloff, a smooth
//     1 - smoothstep(max_distance / 2, max_distance, d).
#pragma once

#include <string>
#include <vector>

#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::muscle {

struct AreaOptions {
  double max_distance = 0.08;  // C_maxDist, m
  bool falloff = false;
};

struct MuscleArea {
  std::vector<int> vertices;   // ascending
  std::vector<float> weights;  // parallel to vertices, in (0, 1]
  std::vector<int> bodies;     // the bodies the area's vertices are skinned to most (ascending)
};

// One area per model muscle (Model::muscles order).
std::vector<MuscleArea> muscle_areas(const osim::Model& model, const fit::FittedBody& body,
                                     const AreaOptions& options = {});

// The bodies a muscle's path spans: those its points are fixed in and those between them.
std::vector<int> spanned_bodies(const osim::Model& model, const osim::Muscle& muscle);

}  // namespace osimskin::muscle
