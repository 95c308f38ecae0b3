// Closest points on a triangle surface and signed distances to a closed surface.
//
// Closest point on a triangle: Ericson, "Real-Time Collision Detection" (2005), 5.1.5.
// Inside/outside: the generalized winding number (Jacobson, Kavan, Sorkine-Hornung, "Robust
// Inside-Outside Segmentation using Generalized Winding Numbers", SIGGRAPH 2013): the sum of
// the signed solid angles of the triangles seen from the point, over 4 pi; 1 inside, 0 outside,
// robust to small holes. Brute force over all triangles: meant for tens of query points (markers),
// not for per-vertex work.
#pragma once

#include <Eigen/Core>

#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::geometry {

struct SurfacePoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  int triangle = -1;
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();  // weights of the triangle's corners
  double distance = 0.0;
};

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c, Eigen::Vector3d* barycentric);

// The closest point of the surface (vertices V x 3, triangles F x 3) to p.
SurfacePoint closest_surface_point(const MatrixX3dR& vertices, const MatrixX3iR& triangles, const Eigen::Vector3d& p);

// Generalized winding number of the surface at p (about 1 inside a closed outward surface).
double winding_number(const MatrixX3dR& vertices, const MatrixX3iR& triangles, const Eigen::Vector3d& p);

// Distance to the surface, positive outside and negative inside.
double signed_distance(const MatrixX3dR& vertices, const MatrixX3iR& triangles, const Eigen::Vector3d& p);

}  // namespace osimskin::geometry
