// libFuzzer target for an algorithm, not a parser (as meshoptimizer fuzzes its simplifier): Loop
// subdivision (geometry/subdivide.hpp) and the self-intersection count
// (geometry/self_intersection.hpp) on random closed meshes. The input moves the vertices of a
// twice-subdivided icosahedron (162 vertices, 320 triangles, closed) and may collapse some of
// them onto others; whatever comes in, subdivision must keep the mesh closed (V + E vertices,
// 4F triangles, every index in range, finite positions), and the counts must not crash.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "osimskin/geometry/mesh_arrays.hpp"
#include "osimskin/geometry/self_intersection.hpp"
#include "osimskin/geometry/subdivide.hpp"
#include "osimskin/geometry/vertex_normals.hpp"

namespace {

using osimskin::MatrixX3dR;
using osimskin::MatrixX3iR;

// The icosahedron, outward winding.
void icosahedron(MatrixX3dR& v, MatrixX3iR& f) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  v.resize(12, 3);
  v << -1, t, 0, 1, t, 0, -1, -t, 0, 1, -t, 0, 0, -1, t, 0, 1, t, 0, -1, -t, 0, 1, -t, t, 0, -1, t, 0, 1, -t, 0, -1, -t,
      0, 1;
  f.resize(20, 3);
  f << 0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3, 9, 4, 3, 4,
      2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const auto base = [] {
    MatrixX3dR v;
    MatrixX3iR f;
    icosahedron(v, f);
    auto once = osimskin::geometry::loop_subdivide(v, f);
    auto twice = osimskin::geometry::loop_subdivide(once.vertices, once.triangles);
    return std::pair{twice.vertices, twice.triangles};
  }();
  MatrixX3dR v = base.first;
  const MatrixX3iR& f = base.second;
  // 3 signed bytes per vertex move it by up to +-1.3 (the mesh's radius is about 1.9).
  std::size_t at = 0;
  for (Eigen::Index i = 0; i < v.rows() && at + 3 <= size; ++i, at += 3) {
    for (int k = 0; k < 3; ++k) v(i, k) += static_cast<std::int8_t>(data[at + static_cast<std::size_t>(k)]) / 100.0;
  }
  // Then pairs (a, b): vertex a is put where vertex b is (degenerate triangles, touching parts).
  for (; at + 2 <= size; at += 2) v.row(data[at] % v.rows()) = v.row(data[at + 1] % v.rows());

  const auto sub = osimskin::geometry::loop_subdivide(v, f);
  const Eigen::Index edges = f.rows() * 3 / 2;  // closed: every edge on two triangles
  if (sub.vertices.rows() != v.rows() + edges || sub.triangles.rows() != 4 * f.rows()) std::abort();
  if (sub.triangles.minCoeff() < 0 || sub.triangles.maxCoeff() >= sub.vertices.rows()) std::abort();
  if (!sub.vertices.allFinite()) std::abort();
  MatrixX3dR normals(sub.vertices.rows(), 3);
  osimskin::geometry::unit_area_weighted_normals(sub.vertices, sub.triangles, normals);
  if (!normals.allFinite()) std::abort();
  (void)osimskin::geometry::count_self_intersections(v, f);
  return 0;
}
