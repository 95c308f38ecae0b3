#include "osimskin/geometry/procrustes.hpp"

#include <algorithm>
#include <cctype>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/geometry/kabsch.hpp"

namespace osimskin::geometry {

RigidTransform procrustes(Eigen::Ref<const MatrixX3dR> source, Eigen::Ref<const MatrixX3dR> target,
                          std::span<const double> weights) {
  return kabsch(source, target, weights).transform();
}

void apply_transform(const RigidTransform& x, Eigen::Ref<MatrixX3dR> points) {
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d p = points.row(i).transpose();
    points.row(i) = (x.rotation * p + x.translation).transpose();
  }
}

void vertex_weights_from_bodies(Eigen::Ref<const MatrixX4iR> bodies, Eigen::Ref<const MatrixX4fR> weights,
                                std::span<const double> body_weights, std::span<double> out) {
  if (weights.rows() != bodies.rows() || out.size() != static_cast<std::size_t>(bodies.rows()))
    throw std::invalid_argument(fmt::format("vertex_weights_from_bodies: {} body rows, {} weight rows, {} outputs",
                                            bodies.rows(), weights.rows(), out.size()));
  for (Eigen::Index v = 0; v < bodies.rows(); ++v) {
    double w = 0.0;
    for (int k = 0; k < 4; ++k) {
      const int b = bodies(v, k);
      if (b < 0) continue;
      if (static_cast<std::size_t>(b) >= body_weights.size())
        throw std::invalid_argument(
            fmt::format("vertex_weights_from_bodies: body {} but {} body weights", b, body_weights.size()));
      w += static_cast<double>(weights(v, k)) * body_weights[static_cast<std::size_t>(b)];
    }
    out[static_cast<std::size_t>(v)] = w;
  }
}

}  // namespace osimskin::geometry
