#include "osimskin/deform/linear_blend_skinning.hpp"

#include <stdexcept>

#include <fmt/format.h>

namespace osimskin::deform {

void check_skin(Eigen::Index rest_rows, Eigen::Ref<const MatrixX4iR> bodies, Eigen::Ref<const MatrixX4fR> weights,
                Eigen::Index out_rows, const char* who) {
  if (bodies.rows() != rest_rows || weights.rows() != rest_rows || out_rows != rest_rows)
    throw std::invalid_argument(fmt::format("{}: {} rest rows, {} body rows, {} weight rows, {} output rows", who,
                                            rest_rows, bodies.rows(), weights.rows(), out_rows));
}

void throw_bad_body(const char* who, Eigen::Index vertex, int body, std::size_t bone_count) {
  throw std::invalid_argument(
      fmt::format("{}: vertex {} names body {}, but there are {} bone transforms", who, vertex, body, bone_count));
}

void linear_blend_skinning(Eigen::Ref<const MatrixX3dR> rest, Eigen::Ref<const MatrixX4iR> bodies,
                           Eigen::Ref<const MatrixX4fR> weights, std::span<const RigidTransform> bones,
                           Eigen::Ref<MatrixX3dR> out) {
  check_skin(rest.rows(), bodies, weights, out.rows(), "linear_blend_skinning");
  for (Eigen::Index v = 0; v < rest.rows(); ++v) {
    const Eigen::Vector3d p = rest.row(v).transpose();
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    double sum = 0.0;
    for (int k = 0; k < 4; ++k) {
      const int b = bodies(v, k);
      if (b < 0) continue;
      if (static_cast<std::size_t>(b) >= bones.size()) throw_bad_body("linear_blend_skinning", v, b, bones.size());
      const double w = weights(v, k);
      if (w == 0.0) continue;
      const RigidTransform& m = bones[static_cast<std::size_t>(b)];
      acc.noalias() += w * (m.rotation * p + m.translation);
      sum += w;
    }
    out.row(v) = (sum > 0.0 ? Eigen::Vector3d(acc / sum) : acc).transpose();
  }
}

void linear_blend_skinning_normals(Eigen::Ref<const MatrixX3dR> rest_normals, Eigen::Ref<const MatrixX4iR> bodies,
                                   Eigen::Ref<const MatrixX4fR> weights, std::span<const RigidTransform> bones,
                                   Eigen::Ref<MatrixX3dR> out) {
  check_skin(rest_normals.rows(), bodies, weights, out.rows(), "linear_blend_skinning_normals");
  for (Eigen::Index v = 0; v < rest_normals.rows(); ++v) {
    const Eigen::Vector3d n = rest_normals.row(v).transpose();
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) {
      const int b = bodies(v, k);
      if (b < 0) continue;
      if (static_cast<std::size_t>(b) >= bones.size())
        throw_bad_body("linear_blend_skinning_normals", v, b, bones.size());
      const double w = weights(v, k);
      if (w == 0.0) continue;
      acc.noalias() += w * (bones[static_cast<std::size_t>(b)].rotation * n);
    }
    const double len = acc.norm();
    out.row(v) = (len > 0.0 ? Eigen::Vector3d(acc / len) : acc).transpose();
  }
}

void linear_blend_skinning(const fit::FittedBody& body, std::span<const RigidTransform> bones,
                           Eigen::Ref<MatrixX3dR> out) {
  linear_blend_skinning(body.rest_vertices, body.weight_bodies, body.weight_values, bones, out);
}

}  // namespace osimskin::deform
