#include "osimskin/deform/dual_quaternion_skinning.hpp"

#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/SVD>

#include "osimskin/deform/linear_blend_skinning.hpp"

namespace osimskin::deform {

Eigen::Matrix3d nearest_rotation_matrix(const Eigen::Matrix3d& m) {
  if ((m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-12 && m.determinant() > 0.0)
    return m;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  if ((u * svd.matrixV().transpose()).determinant() < 0.0) u.col(2) = -u.col(2);
  return u * svd.matrixV().transpose();
}

DualQuaternion to_dual_quaternion(const RigidTransform& x) {
  DualQuaternion q;
  q.real = Eigen::Quaterniond(nearest_rotation_matrix(x.rotation)).normalized();
  const Eigen::Quaterniond t(0.0, x.translation.x(), x.translation.y(), x.translation.z());
  q.dual = t * q.real;
  q.dual.coeffs() *= 0.5;
  return q;
}

RigidTransform to_rigid_transform(const DualQuaternion& q) {
  const double len = q.real.norm();
  const Eigen::Quaterniond r(q.real.coeffs() / len);
  const Eigen::Quaterniond e(q.dual.coeffs() / len);
  RigidTransform x;
  x.rotation = r.toRotationMatrix();
  const Eigen::Quaterniond t = e * r.conjugate();
  x.translation = 2.0 * t.vec();
  return x;
}

void bone_dual_quaternions(std::span<const RigidTransform> bones, std::span<DualQuaternion> out) {
  if (bones.size() != out.size())
    throw std::invalid_argument(fmt::format("bone_dual_quaternions: {} bones, {} outputs", bones.size(), out.size()));
  for (std::size_t b = 0; b < bones.size(); ++b) out[b] = to_dual_quaternion(bones[b]);
}

namespace {

// The blended, normalised dual quaternion of vertex v as (real, dual) coefficient 4-vectors
// (x, y, z, w). Returns false for a vertex without weight.
inline bool blend(Eigen::Index v, const Eigen::Ref<const MatrixX4iR>& bodies,
                  const Eigen::Ref<const MatrixX4fR>& weights, std::span<const DualQuaternion> bones, const char* who,
                  Eigen::Vector4d& b0, Eigen::Vector4d& be) {
  int pivot = -1;
  float best = 0.0f;
  for (int k = 0; k < 4; ++k) {
    const int b = bodies(v, k);
    if (b < 0) continue;
    if (static_cast<std::size_t>(b) >= bones.size()) throw_bad_body(who, v, b, bones.size());
    if (weights(v, k) > best) {
      best = weights(v, k);
      pivot = b;
    }
  }
  if (pivot < 0) return false;
  const Eigen::Vector4d& ref = bones[static_cast<std::size_t>(pivot)].real.coeffs();
  b0.setZero();
  be.setZero();
  for (int k = 0; k < 4; ++k) {
    const int b = bodies(v, k);
    if (b < 0) continue;
    double w = weights(v, k);
    if (w == 0.0) continue;
    const DualQuaternion& q = bones[static_cast<std::size_t>(b)];
    if (q.real.coeffs().dot(ref) < 0.0) w = -w;
    b0.noalias() += w * q.real.coeffs();
    be.noalias() += w * q.dual.coeffs();
  }
  const double len = b0.norm();
  if (len == 0.0) return false;
  b0 /= len;
  be /= len;
  return true;
}

}  // namespace

void dual_quaternion_skinning(Eigen::Ref<const MatrixX3dR> rest, Eigen::Ref<const MatrixX4iR> bodies,
                              Eigen::Ref<const MatrixX4fR> weights, std::span<const DualQuaternion> bones,
                              Eigen::Ref<MatrixX3dR> out) {
  constexpr const char* who = "dual_quaternion_skinning";
  check_skin(rest.rows(), bodies, weights, out.rows(), who);
  Eigen::Vector4d b0, be;
  for (Eigen::Index v = 0; v < rest.rows(); ++v) {
    const Eigen::Vector3d p = rest.row(v).transpose();
    if (!blend(v, bodies, weights, bones, who, b0, be)) {
      out.row(v) = p.transpose();
      continue;
    }
    const Eigen::Vector3d r = b0.head<3>(), re = be.head<3>();
    const double w = b0.w(), we = be.w();
    const Eigen::Vector3d t = 2.0 * (w * re - we * r + r.cross(re));
    const Eigen::Vector3d rotated = p + 2.0 * r.cross(r.cross(p) + w * p);
    out.row(v) = (rotated + t).transpose();
  }
}

void dual_quaternion_skinning_normals(Eigen::Ref<const MatrixX3dR> rest_normals, Eigen::Ref<const MatrixX4iR> bodies,
                                      Eigen::Ref<const MatrixX4fR> weights, std::span<const DualQuaternion> bones,
                                      Eigen::Ref<MatrixX3dR> out) {
  constexpr const char* who = "dual_quaternion_skinning_normals";
  check_skin(rest_normals.rows(), bodies, weights, out.rows(), who);
  Eigen::Vector4d b0, be;
  for (Eigen::Index v = 0; v < rest_normals.rows(); ++v) {
    const Eigen::Vector3d n = rest_normals.row(v).transpose();
    if (!blend(v, bodies, weights, bones, who, b0, be)) {
      out.row(v) = n.transpose();
      continue;
    }
    const Eigen::Vector3d r = b0.head<3>();
    out.row(v) = (n + 2.0 * r.cross(r.cross(n) + b0.w() * n)).transpose();
  }
}

void dual_quaternion_skinning(const fit::FittedBody& body, std::span<const DualQuaternion> bones,
                              Eigen::Ref<MatrixX3dR> out) {
  dual_quaternion_skinning(body.rest_vertices, body.weight_bodies, body.weight_values, bones, out);
}

}  // namespace osimskin::deform
