// Area-weighted vertex normals in double precision, for the geometry steps that move vertices
// along their normals (the fit's skin refinement, the volume correction, contact): each
// triangle's unnormalised normal (v1 - v0) x (v2 - v0), whose length is twice its area, summed at
// its three corners (Gouraud 1971; the weighting studied by Max, "Weights for computing vertex
// normals from facet normals", JGT 1999). deform/vertex_normals.hpp gives the renderer's floats.
//
// Shapes: vertices V x 3, triangles F x 3 (0-based, counter-clockwise seen from outside), out
// V x 3, caller-sized (row-major doubles). The sums' length at a vertex is 6 dV/dv there on a
// closed mesh (the volume correction's slope). A vertex on no triangle, or only on degenerate
// ones, gets (0, 0, 0). No allocation.
#pragma once

#include <Eigen/Core>

namespace osimskin {

using NormalsMatrix = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using NormalsTriangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

// The sums themselves (not unit).
void area_weighted_normal_sums(Eigen::Ref<const NormalsMatrix> vertices, Eigen::Ref<const NormalsTriangles> triangles,
                               Eigen::Ref<NormalsMatrix> out);
// The sums made unit.
void unit_area_weighted_normals(Eigen::Ref<const NormalsMatrix> vertices, Eigen::Ref<const NormalsTriangles> triangles,
                                Eigen::Ref<NormalsMatrix> out);

}  // namespace osimskin
