// Self-intersections of a triangle mesh: the pairs of triangles that share no vertex and
// intersect (touching counts), found with an axis-aligned bounding-box hierarchy over the
// triangles and tested with Möller's interval test (T. Möller, "A Fast Triangle-Triangle
// Intersection Test", Journal of Graphics Tools 2(2), 1997), coplanar pairs by 2D edge and
// containment tests. Skinning artefacts (a collapsed elbow, a knee folding into itself) show as
// intersecting pairs that the rest skin does not have.
//
// Pairs that share a vertex index are adjacent and never counted. Near-coplanarity is decided
// with a relative tolerance of 1e-12 of the pair's size, so exact touching in floating point
// counts as intersecting.
//
// Shapes: vertices V x 3, triangles F x 3 (row-major).
#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>


namespace osimskin {

// Whether two triangles (given by their corners) intersect.
bool triangles_intersect(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                         const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, const Eigen::Vector3d& q2);

// The number of intersecting non-adjacent pairs; with `pairs`, also the pairs (f < g), sorted.
std::size_t count_self_intersections(Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> vertices,
                                     Eigen::Ref<const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>> triangles,
                                     std::vector<std::pair<int, int>>* pairs = nullptr);

}  // namespace osimskin
