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
// Shapes: vertices V x 3, triangles F x 3 (row-major). The tree's queries allocate only while
// their buffers grow.
#pragma once

#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::geometry {

// Whether two triangles (given by their corners) intersect.
bool triangles_intersect(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                         const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, const Eigen::Vector3d& q2);

// The number of intersecting non-adjacent pairs; with `pairs`, also the pairs (f < g), sorted.
std::size_t count_self_intersections(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                                     std::vector<std::pair<int, int>>* pairs = nullptr);

// The hierarchy itself, for a mesh whose vertices move between queries: refit() takes the new
// positions without rebuilding (looser boxes, same answers), and pairs_with() tests only some
// triangles against all, so a step that moved a few vertices re-checks only their triangles.
class SelfIntersectionTree {
 public:
  void build(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles);
  void refit(Eigen::Ref<const MatrixX3dR> vertices);
  // After only the `moved` triangles moved: their boxes anew, and the boxes above them grown to
  // hold them (never shrunk: looser, still right).
  void refit(Eigen::Ref<const MatrixX3dR> vertices, std::span<const int> moved);
  // All intersecting pairs (f < g), sorted; returns their number. `vertices` as last built or
  // refitted. With `groups` (one per triangle), pairs within one group (>= 0) are not tested: the
  // digits, or the triangles that one bone carries rigidly and so cannot cross each other.
  std::size_t all_pairs(Eigen::Ref<const MatrixX3dR> vertices, std::vector<std::pair<int, int>>* pairs,
                        std::span<const int> groups = {}) const;
  // The intersecting pairs (f < g, sorted, each once) with at least one triangle in `query`.
  std::size_t pairs_with(Eigen::Ref<const MatrixX3dR> vertices, std::span<const int> query,
                         std::vector<std::pair<int, int>>& pairs, std::span<const int> groups = {}) const;

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  // children, -1 for a leaf
    int begin = 0, end = 0;     // range in order_
  };
  Eigen::AlignedBox3d triangle_box(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Index f) const;
  void check_groups(std::span<const int> groups) const;
  void test_pair(Eigen::Ref<const MatrixX3dR> vertices, int f, int g, std::span<const int> groups) const;
  // The node pairs whose boxes meet, bar those skip(a, b) leaves out; test(f, g) for each pair of
  // triangles in two leaves met (each unordered pair once).
  template <class Skip, class Test>
  void traverse(Skip&& skip, Test&& test) const;
  // Per node, the one group all its triangles are in, or -1 (node_group_), for skipping node
  // pairs within one group whole.
  void mark_node_groups(std::span<const int> groups) const;
  bool within_one_group(int a, int b) const;

  MatrixX3iR triangles_;
  Eigen::Index vertex_count_ = 0;
  std::vector<Eigen::AlignedBox3d> boxes_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
  std::vector<int> parent_, leaf_of_;  // per node (-1 at the root), per triangle
  mutable std::vector<char> member_, dirty_;
  mutable std::vector<int> node_group_;
  mutable std::vector<std::pair<int, int>> found_, node_pairs_;
};

}  // namespace osimskin::geometry
