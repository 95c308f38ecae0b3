// Volume of a closed triangle mesh by the divergence theorem (the signed volume of the
// tetrahedra each triangle spans with a reference point; e.g. Zhang and Chen, "Efficient feature
// extraction for 2D/3D objects in mesh representation", ICIP 2001), and per-body-region volumes
// to measure where a skinning method loses volume (the collapse at elbow and hip that BASH's
// linear blend skinning showed).
//
//   V = 1/6 sum_f (v0 - c) . ((v1 - c) x (v2 - c))
//
// For a closed mesh V does not depend on c (c = origin here) and is positive for outward
// (counter-clockwise from outside) winding.
//
// Region volume (a definition, since a region of a closed skin is an open surface): triangles are
// assigned to the body with the largest summed skin weight over their three vertices
// (deform/body_regions.hpp), and region r's volume is the formula above over r's triangles with c
// the area-weighted centroid of r's triangles, i.e. the volume of the cone from the region's own
// centroid to its surface. For a region that is itself closed this is its exact volume. It is
// invariant under rigid motion of the region, so a rigidly carried limb keeps its value and the
// change between rest and a pose measures non-rigid loss or gain; the values of the regions do
// not in general add up to the whole mesh's volume.
//
// Shapes: vertices V x 3, triangles F x 3 (row-major).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::geometry {

double signed_volume(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles);

// region_count values, region r over the triangles with triangle_regions[f] == r (other labels,
// such as -1, are skipped); a region without triangles has volume 0.
std::vector<double> region_volumes(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                                   const std::vector<int>& triangle_regions, int region_count);

}  // namespace osimskin::geometry
