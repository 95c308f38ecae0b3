#include "osimskin/geometry/cotangent_laplacian.hpp"

#include <algorithm>
#include <vector>

#include <Eigen/Geometry>

namespace osimskin::geometry {

Eigen::SparseMatrix<double> cotangent_laplacian(const MatrixX3dR& vertices, const MatrixX3iR& triangles) {
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(static_cast<std::size_t>(triangles.rows()) * 12);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      // The angle at corner k is opposite the edge (i, j).
      const int c = triangles(f, k), i = triangles(f, (k + 1) % 3), j = triangles(f, (k + 2) % 3);
      const Eigen::Vector3d a = vertices.row(i) - vertices.row(c), b = vertices.row(j) - vertices.row(c);
      const double sine = a.cross(b).norm();
      const double cot = sine > 0.0 ? std::clamp(a.dot(b) / sine, -1e3, 1e3) : 0.0;
      const double w = 0.5 * cot;
      entries.emplace_back(i, j, w);
      entries.emplace_back(j, i, w);
      entries.emplace_back(i, i, -w);
      entries.emplace_back(j, j, -w);
    }
  }
  Eigen::SparseMatrix<double> l(vertices.rows(), vertices.rows());
  l.setFromTriplets(entries.begin(), entries.end());
  return l;
}

Eigen::VectorXd barycentric_vertex_areas(const MatrixX3dR& vertices, const MatrixX3iR& triangles) {
  Eigen::VectorXd m = Eigen::VectorXd::Zero(vertices.rows());
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d a = vertices.row(triangles(f, 0)), b = vertices.row(triangles(f, 1)),
                          c = vertices.row(triangles(f, 2));
    const double third = (b - a).cross(c - a).norm() / 6.0;
    for (int k = 0; k < 3; ++k) m[triangles(f, k)] += third;
  }
  return m;
}

}  // namespace osimskin::geometry
