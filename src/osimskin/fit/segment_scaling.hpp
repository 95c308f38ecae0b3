// Per-body scaling of the template, eq. 1 of Schleicher et al. (GRAPP 2021), "BASH":
//   N'_B = N'_parent * N_B * S_B * S_parent^-1   (identity for the root)
// A uniform scale S_B per body, from the ratio of model to template distances between the
// joint-centre correspondences that bound the body (the paper uses marker pairs); the scale is
// not inherited down the hierarchy: each body's template part is scaled about its own proximal
// joint, which is then carried to where the scaled parent puts it. The mesh follows by linear
// blend skinning of these per-body affine maps.
#pragma once

#include <functional>
#include <vector>

#include <Eigen/Core>

#include "osimskin/body/template.hpp"
#include "osimskin/fit/body_map.hpp"
#include "osimskin/fit/correspondences.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::fit {

// Per model body: x -> new_origin + scale3 (*) (x - origin), component-wise. scale3 is the
// uniform S_B on every axis except for the root, which scales its width (ground Z, across the
// hips) by the hip-width ratio and its height and depth by the median limb scale: the
// template's hip joints sit wider than any OpenSim model's (22 cm against 16-18 cm), and the
// lumbar joint sits differently in every model, so neither says much about the trunk's size.
struct SegmentScaling {
  std::vector<double> scale;  // S_B (the mean over axes for the root)
  std::vector<Eigen::Vector3d> scale3;
  std::vector<Eigen::Vector3d> origin;      // o_B, template frame
  std::vector<Eigen::Vector3d> new_origin;  // o'_B = A_parent(o_B)
  std::vector<int> pairs;                   // how many distance ratios each S_B averages (0: inherited)

  Eigen::Vector3d apply(int body, const Eigen::Vector3d& x) const {
    return new_origin[body] + scale3[body].cwiseProduct(x - origin[body]);
  }
};

// Model distances between correspondences are measured in ground at `q` (joint centres that
// move with a coordinate, such as the knee, are taken there).
SegmentScaling compute_segment_scaling(const osim::Model& model,
                                       const std::vector<JointCorrespondence>& correspondences,
                                       const Eigen::VectorXd& q);

// Per-vertex weights over model bodies: the template's bone weights summed per body (via the
// body map), the 4 largest kept and renormalised. V x 4 each.
void merge_weights_per_body(const body::BodyTemplate& tmpl, const BodyMap& map, MatrixX4iR& bodies,
                            MatrixX4fR& weights);

// Moves the template by one map per model body, x -> map(body, x): vertices blended by the
// per-body weights, bone heads by their parent bone's body (continuity at joints), tails and
// named joints by their own bone's body, markers by their nearest vertex's blend.
void apply_body_maps(body::BodyTemplate& tmpl, const BodyMap& map,
                     const std::function<Eigen::Vector3d(int, const Eigen::Vector3d&)>& body_map,
                     const MatrixX4iR& bodies, const MatrixX4fR& weights);

// Applies the scaling to vertices (blended by the per-body weights), bone heads and tails (by
// their body), named joints (by the bone they belong to) and markers (by the nearest vertex's
// weights), in place.
void apply_segment_scaling(body::BodyTemplate& tmpl, const BodyMap& map, const SegmentScaling& s,
                           const MatrixX4iR& bodies, const MatrixX4fR& weights);

}  // namespace osimskin::fit
