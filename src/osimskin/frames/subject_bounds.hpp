// Where the subject is over a motion, for framing a picture or a window: the skin's bounds over
// sampled frames of a FrameSource.
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "osimskin/deform/skin_deformer.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::frames {

// The skin's bounds over sampled frames, their bounds relative to the root body (for a following
// camera) and the floor height (the lowest skin point, so the feet stand on the floor).
struct SubjectBounds {
  Eigen::AlignedBox3f world;
  Eigen::AlignedBox3f around_root;  // relative to the root body's origin (x and z only)
  float floor_height = 0.0f;
};

// Over twenty or so of `times` (s; the motion's first time if empty), deformed with `method`
// (DQS for SCAPE, which moves the skin by millimetres against it and costs a factorization).
SubjectBounds subject_bounds(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                             const std::vector<double>& times, deform::Method method);

}  // namespace osimskin::frames
