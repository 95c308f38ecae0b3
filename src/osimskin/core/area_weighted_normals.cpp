#include "osimskin/core/area_weighted_normals.hpp"

#include <stdexcept>

#include <Eigen/Geometry>

namespace osimskin {

void area_weighted_normal_sums(Eigen::Ref<const NormalsMatrix> vertices, Eigen::Ref<const NormalsTriangles> triangles,
                               Eigen::Ref<NormalsMatrix> out) {
  if (out.rows() != vertices.rows()) throw std::invalid_argument("area_weighted_normal_sums: out needs one row per vertex");
  out.setZero();
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const int a = triangles(f, 0), b = triangles(f, 1), c = triangles(f, 2);
    const Eigen::RowVector3d n = (vertices.row(b) - vertices.row(a)).cross(vertices.row(c) - vertices.row(a));
    out.row(a) += n;
    out.row(b) += n;
    out.row(c) += n;
  }
}

void unit_area_weighted_normals(Eigen::Ref<const NormalsMatrix> vertices, Eigen::Ref<const NormalsTriangles> triangles,
                                Eigen::Ref<NormalsMatrix> out) {
  area_weighted_normal_sums(vertices, triangles, out);
  for (Eigen::Index v = 0; v < out.rows(); ++v) {
    const double length = out.row(v).norm();
    if (length > 0.0) out.row(v) /= length;
  }
}

}  // namespace osimskin
