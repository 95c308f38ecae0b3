#include "osimskin/deform/mesh_volume.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>
#include <fmt/format.h>

namespace osimskin::deform {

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

std::vector<int> triangle_dominant_body(const fit::FittedBody& body) {
  std::vector<int> out(static_cast<std::size_t>(body.triangles.rows()), -1);
  for (Eigen::Index f = 0; f < body.triangles.rows(); ++f) {
    std::array<std::pair<int, double>, 12> acc{};
    int n = 0;
    for (int c = 0; c < 3; ++c) {
      const int v = body.triangles(f, c);
      for (int k = 0; k < 4; ++k) {
        const int b = body.weight_bodies(v, k);
        if (b < 0 || body.weight_values(v, k) <= 0.0f) continue;
        int i = 0;
        while (i < n && acc[static_cast<std::size_t>(i)].first != b) ++i;
        if (i == n) acc[static_cast<std::size_t>(n++)] = {b, 0.0};
        acc[static_cast<std::size_t>(i)].second += body.weight_values(v, k);
      }
    }
    int best = -1;
    double best_w = -1.0;
    for (int i = 0; i < n; ++i) {
      const auto& [b, w] = acc[static_cast<std::size_t>(i)];
      if (w > best_w || (w == best_w && b < best)) {
        best = b;
        best_w = w;
      }
    }
    out[static_cast<std::size_t>(f)] = best;
  }
  return out;
}

std::vector<double> region_volumes(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                                   const std::vector<int>& triangle_regions, int region_count) {
  if (triangle_regions.size() != static_cast<std::size_t>(triangles.rows()))
    throw std::invalid_argument(fmt::format("region_volumes: {} labels for {} triangles", triangle_regions.size(),
                                            triangles.rows()));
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

}  // namespace osimskin::deform
