#include "osimskin/geometry/kabsch.hpp"

#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/SVD>

namespace osimskin::geometry {

Eigen::Matrix3d rotation_from_cross_covariance(const Eigen::Matrix3d& h) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& u = svd.matrixU();
  Eigen::Matrix3d v = svd.matrixV();
  if ((v * u.transpose()).determinant() < 0.0) v.col(2) = -v.col(2);  // the smallest singular value's axis
  return v * u.transpose();
}

namespace {

// Row r of the selection: identity or indices[r].
struct AllRows {
  Eigen::Index size;
  Eigen::Index operator()(Eigen::Index r) const { return r; }
};
struct SomeRows {
  std::span<const int> indices;
  Eigen::Index size;
  Eigen::Index operator()(Eigen::Index r) const { return indices[static_cast<std::size_t>(r)]; }
};

template <typename Rows>
RigidFit fit(const Eigen::Ref<const MatrixX3dR>& source, const Eigen::Ref<const MatrixX3dR>& target, const Rows& rows,
             std::span<const double> weights) {
  if (source.rows() != target.rows())
    throw std::invalid_argument(fmt::format("kabsch: {} source rows, {} target rows", source.rows(), target.rows()));
  if (!weights.empty() && weights.size() != static_cast<std::size_t>(source.rows()))
    throw std::invalid_argument(fmt::format("kabsch: {} weights for {} rows", weights.size(), source.rows()));
  RigidFit out;
  double sum = 0.0;
  Eigen::Vector3d cs = Eigen::Vector3d::Zero(), ct = Eigen::Vector3d::Zero();
  for (Eigen::Index r = 0; r < rows.size; ++r) {
    const Eigen::Index i = rows(r);
    if (i < 0 || i >= source.rows()) throw std::invalid_argument(fmt::format("kabsch: row {} out of range", i));
    const double w = weights.empty() ? 1.0 : weights[static_cast<std::size_t>(i)];
    sum += w;
    cs.noalias() += w * source.row(i).transpose();
    ct.noalias() += w * target.row(i).transpose();
  }
  if (!(sum > 0.0)) return out;
  cs /= sum;
  ct /= sum;
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (Eigen::Index r = 0; r < rows.size; ++r) {
    const Eigen::Index i = rows(r);
    const double w = weights.empty() ? 1.0 : weights[static_cast<std::size_t>(i)];
    if (w == 0.0) continue;
    const Eigen::Vector3d s = source.row(i).transpose() - cs;
    const Eigen::Vector3d t = target.row(i).transpose() - ct;
    h.noalias() += (w * s) * t.transpose();
  }
  out.rotation = rotation_from_cross_covariance(h);
  out.source_centroid = cs;
  out.target_centroid = ct;
  out.weight_sum = sum;
  return out;
}

}  // namespace

RigidFit kabsch(Eigen::Ref<const MatrixX3dR> source, Eigen::Ref<const MatrixX3dR> target,
                std::span<const double> weights) {
  return fit(source, target, AllRows{source.rows()}, weights);
}

RigidFit kabsch(Eigen::Ref<const MatrixX3dR> source, Eigen::Ref<const MatrixX3dR> target, std::span<const int> indices,
                std::span<const double> weights) {
  return fit(source, target, SomeRows{indices, static_cast<Eigen::Index>(indices.size())}, weights);
}

}  // namespace osimskin::geometry
