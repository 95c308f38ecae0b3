#include "osimskin/geometry/mesh_volume.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <Eigen/Geometry>

namespace osimskin::geometry {

double signed_volume(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles) {
  double six_v = 0.0;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d a = vertices.row(triangles(f, 0)).transpose();
    const Eigen::Vector3d b = vertices.row(triangles(f, 1)).transpose();
    const Eigen::Vector3d c = vertices.row(triangles(f, 2)).transpose();
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

std::vector<double> region_volumes(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                                   const std::vector<int>& triangle_regions, int region_count) {
  if (triangle_regions.size() != static_cast<std::size_t>(triangles.rows()))
    throw std::invalid_argument(
        fmt::format("region_volumes: {} labels for {} triangles", triangle_regions.size(), triangles.rows()));
  const auto rc = static_cast<std::size_t>(std::max(region_count, 0));
  std::vector<Eigen::Vector3d> centroid(rc, Eigen::Vector3d::Zero());
  std::vector<double> area(rc, 0.0);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const int r = triangle_regions[static_cast<std::size_t>(f)];
    if (r < 0 || r >= region_count) continue;
    const Eigen::Vector3d a = vertices.row(triangles(f, 0)).transpose();
    const Eigen::Vector3d b = vertices.row(triangles(f, 1)).transpose();
    const Eigen::Vector3d c = vertices.row(triangles(f, 2)).transpose();
    const double w = 0.5 * (b - a).cross(c - a).norm();
    centroid[static_cast<std::size_t>(r)] += w * (a + b + c) / 3.0;
    area[static_cast<std::size_t>(r)] += w;
  }
  for (std::size_t r = 0; r < rc; ++r)
    if (area[r] > 0.0) centroid[r] /= area[r];
  std::vector<double> volume(rc, 0.0);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const int r = triangle_regions[static_cast<std::size_t>(f)];
    if (r < 0 || r >= region_count) continue;
    const Eigen::Vector3d& o = centroid[static_cast<std::size_t>(r)];
    const Eigen::Vector3d a = vertices.row(triangles(f, 0)).transpose() - o;
    const Eigen::Vector3d b = vertices.row(triangles(f, 1)).transpose() - o;
    const Eigen::Vector3d c = vertices.row(triangles(f, 2)).transpose() - o;
    volume[static_cast<std::size_t>(r)] += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

}  // namespace osimskin::geometry
