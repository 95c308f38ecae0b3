#include "osimskin/geometry/surface_distance.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

namespace osimskin::geometry {

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c, Eigen::Vector3d* bary) {
  // Voronoi regions of the triangle's vertices, edges and face, in that order.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  auto set = [&](double u, double v, double w) {
    if (bary) *bary = Eigen::Vector3d(u, v, w);
  };
  if (d1 <= 0 && d2 <= 0) {
    set(1, 0, 0);
    return a;
  }
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    set(0, 1, 0);
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    set(1 - v, v, 0);
    return a + v * ab;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    set(0, 0, 1);
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    set(1 - w, 0, w);
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    set(0, 1 - w, w);
    return b + w * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  set(1 - v - w, v, w);
  return a + ab * v + ac * w;
}

SurfacePoint closest_surface_point(const MatrixX3dR& vertices, const MatrixX3iR& triangles, const Eigen::Vector3d& p) {
  SurfacePoint best;
  best.distance = std::numeric_limits<double>::infinity();
  Eigen::Vector3d bary;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d a = vertices.row(triangles(f, 0)).transpose();
    const Eigen::Vector3d b = vertices.row(triangles(f, 1)).transpose();
    const Eigen::Vector3d c = vertices.row(triangles(f, 2)).transpose();
    const Eigen::Vector3d q = closest_point_on_triangle(p, a, b, c, &bary);
    const double d = (q - p).squaredNorm();
    if (d < best.distance) {
      best.distance = d;
      best.point = q;
      best.triangle = static_cast<int>(f);
      best.barycentric = bary;
    }
  }
  best.distance = std::sqrt(best.distance);
  return best;
}

double winding_number(const MatrixX3dR& vertices, const MatrixX3iR& triangles, const Eigen::Vector3d& p) {
  // Van Oosterom and Strackee's solid angle of each triangle.
  double total = 0.0;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d a = vertices.row(triangles(f, 0)).transpose() - p;
    const Eigen::Vector3d b = vertices.row(triangles(f, 1)).transpose() - p;
    const Eigen::Vector3d c = vertices.row(triangles(f, 2)).transpose() - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double numerator = a.dot(b.cross(c));
    const double denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    total += 2.0 * std::atan2(numerator, denominator);
  }
  return total / (4.0 * std::numbers::pi);
}

double signed_distance(const MatrixX3dR& vertices, const MatrixX3iR& triangles, const Eigen::Vector3d& p) {
  const double d = closest_surface_point(vertices, triangles, p).distance;
  return winding_number(vertices, triangles, p) > 0.5 ? -d : d;
}

}  // namespace osimskin::geometry
