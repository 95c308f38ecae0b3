// One level of Loop subdivision (C. Loop, "Smooth Subdivision Surfaces Based on Triangles",
// M.S. thesis, University of Utah, 1987; boundary and crease rules as in Hoppe et al.,
// "Piecewise smooth surface reconstruction", SIGGRAPH 1994) (the fitted body's, with its skin weights: deform/subdivide_body.hpp).
//
// Every triangle (a, b, c) becomes (a, m_ab, m_ca), (m_ab, b, m_bc), (m_ca, m_bc, c),
// (m_ab, m_bc, m_ca), keeping its winding. New (odd) vertex on an edge with two triangles:
// 3/8 (a + b) + 1/8 (c + d), c and d the opposite vertices; on an edge with one triangle or more
// than two (a boundary or a non-manifold crease): the midpoint. Old (even) vertex with n
// neighbours: (1 - n beta) v + beta sum(neighbours), beta = (5/8 - (3/8 + 1/4 cos(2 pi / n))^2) / n;
// on exactly two crease edges: 3/4 v + 1/8 (c1 + c2); on one or more than two: unchanged.
// A vertex in no triangle is copied unchanged. A closed mesh stays closed: V' = V + E, F' = 4F.
//
#pragma once

#include <Eigen/Core>

#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::geometry {

struct LoopSubdivision {
  MatrixX3dR vertices;       // (V + E) x 3: the old vertices moved, then one per edge
  MatrixX3iR triangles;      // 4F x 3
  MatrixX2iR edge_vertices;  // E x 2: the endpoints of new vertex V + e
};

// std::invalid_argument for a vertex index out of range or a degenerate triangle (repeated vertex).
LoopSubdivision loop_subdivide(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles);

}  // namespace osimskin::geometry
