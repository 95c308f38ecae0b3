// Point-in-closed-mesh by ray crossing (the polyhedron form of the crossing test; see Haines,
// "Point in Polygon Strategies", Graphics Gems IV, 1994, and Lane, Magedson, Rarick, "An
// efficient point in polyhedron algorithm", CVGIP 26, 1984), accelerated by a uniform 2D grid:
// the ray from p runs along one axis, so only the triangles whose projection covers p's grid cell
// can cross it. Used to count bone-mesh vertices that poke out of the skin, every frame.
//
//   winding(p) = sum over triangles t whose projection contains p and which lie beyond p along
//                the ray of sign(t's projected orientation)
//
// which is the winding number of the surface around p: +1 inside an outward closed mesh, 0
// outside, whatever the mesh's inner crossings. Exactly degenerate rays (through an edge or a
// vertex of the projection, common for axis-aligned test shapes) are resolved by simulation of
// simplicity (Edelsbrunner and Mücke, ACM TOG 9(1), 1990): p is perturbed by (eps, eps^2) in the
// projection plane, and each edge's orientation test is evaluated once in a canonical vertex
// order, so two triangles sharing an edge always agree and the count stays an integer winding
// number. The ray runs along the axis in which the mesh's bounding box is thinnest.
//
// Shapes: vertices V x 3, triangles F x 3; points N x 3. A point on the surface may be reported
// either way. build() reuses its buffers, so rebuilding every frame allocates only when the mesh
// grows; the queries allocate nothing.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::geometry {

class InsideMeshTester {
 public:
  InsideMeshTester() = default;
  InsideMeshTester(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles) {
    build(vertices, triangles);
  }

  void build(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles);

  int winding_number(const Eigen::Vector3d& p) const;
  bool inside(const Eigen::Vector3d& p) const { return winding_number(p) != 0; }

  // out[i] = inside(points.row(i)) (out.size() == points.rows()); returns how many are inside.
  std::size_t classify(Eigen::Ref<const MatrixX3dR> points, std::span<std::uint8_t> out) const;
  std::size_t count_inside(Eigen::Ref<const MatrixX3dR> points) const;

  int ray_axis() const { return axis_; }

 private:
  int orientation(int i, int j, double pu, double pw) const;

  int axis_ = 0;                   // the ray direction (+axis); u = axis + 1, w = axis + 2 (mod 3)
  std::vector<double> u_, w_, z_;  // per vertex
  MatrixX3iR triangles_;
  double min_u_ = 0, min_w_ = 0, inv_hu_ = 1, inv_hw_ = 1;
  int nu_ = 0, nw_ = 0;
  std::vector<int> cell_start_;  // nu * nw + 1
  std::vector<int> cell_triangles_;
};

}  // namespace osimskin::geometry
