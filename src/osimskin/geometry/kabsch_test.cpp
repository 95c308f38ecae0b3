// Kabsch rotations (eq. 2) and the weighted Procrustes registration, on random point sets with
// known answers.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/geometry/kabsch.hpp"
#include "osimskin/geometry/procrustes.hpp"

namespace osimskin::geometry {
namespace {

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

MatrixX3dR random_points(std::mt19937& rng, int count, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  MatrixX3dR p(count, 3);
  for (int i = 0; i < count; ++i) p.row(i) << u(rng), u(rng), u(rng);
  return p;
}

MatrixX3dR transformed(const MatrixX3dR& p, const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  MatrixX3dR out(p.rows(), 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) out.row(i) = (r * p.row(i).transpose() + t).transpose();
  return out;
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

void expect_rotation(const Eigen::Matrix3d& r) {
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

TEST(Kabsch, RecoversKnownRotationsExactly) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d r = random_rotation(rng);
    const Eigen::Vector3d t(0.3 * trial, -1.0, 2.0);
    const MatrixX3dR s = random_points(rng, 50);
    const MatrixX3dR d = transformed(s, r, t);
    const RigidFit fit = kabsch(s, d);
    EXPECT_LT((fit.rotation - r).norm(), 1e-12) << "trial " << trial;
    expect_rotation(fit.rotation);
    const RigidTransform x = fit.transform();
    EXPECT_LT((x.translation - t).norm(), 1e-12);
  }
}

TEST(Kabsch, RecoversRotationsUnderNoise) {
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0.0, 1e-3);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Matrix3d r = random_rotation(rng);
    const MatrixX3dR s = random_points(rng, 400, 0.2);  // a 40 cm body part with 1 mm noise
    MatrixX3dR d = transformed(s, r, {0.1, 0.2, 0.3});
    for (Eigen::Index i = 0; i < d.rows(); ++i) d.row(i) += Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
    const RigidFit fit = kabsch(s, d);
    expect_rotation(fit.rotation);
    EXPECT_LT(angle_between(fit.rotation, r), 2e-3) << "trial " << trial;
    EXPECT_GT(angle_between(fit.rotation, r), 0.0);
  }
}

TEST(Kabsch, NeverReturnsAReflection) {
  std::mt19937 rng(3);
  // A mirrored copy: the best orthogonal map is the mirror itself, the best rotation is not.
  const MatrixX3dR s = random_points(rng, 30);
  MatrixX3dR mirrored = s;
  mirrored.col(0) *= -1.0;
  const RigidFit fit = kabsch(s, mirrored);
  expect_rotation(fit.rotation);
  // Its residual is no worse than that of any of many random rotations.
  auto residual = [&](const Eigen::Matrix3d& r) {
    double e = 0.0;
    for (Eigen::Index i = 0; i < s.rows(); ++i)
      e += (r * (s.row(i).transpose() - fit.source_centroid) - (mirrored.row(i).transpose() - fit.target_centroid))
               .squaredNorm();
    return e;
  };
  const double best = residual(fit.rotation);
  double others = 1e300;
  for (int k = 0; k < 2000; ++k) others = std::min(others, residual(random_rotation(rng)));
  EXPECT_LE(best, others + 1e-12);

  // Planar input (rank-2 covariance), where the SVD's third axis has an arbitrary sign.
  for (int trial = 0; trial < 20; ++trial) {
    MatrixX3dR flat = random_points(rng, 20);
    flat.col(2).setZero();
    const Eigen::Matrix3d r = random_rotation(rng);
    const RigidFit f = kabsch(flat, transformed(flat, r, Eigen::Vector3d::Zero()));
    expect_rotation(f.rotation);
    EXPECT_LT((f.rotation - r).norm(), 1e-10) << "trial " << trial;
  }
}

TEST(Kabsch, WeightsAndIndicesSelectThePointsThatCount) {
  std::mt19937 rng(4);
  const Eigen::Matrix3d r = random_rotation(rng);
  const MatrixX3dR s = random_points(rng, 60);
  MatrixX3dR d = transformed(s, r, {1, 2, 3});
  std::vector<double> w(60, 1.0);
  std::vector<int> inliers;
  for (int i = 0; i < 60; ++i) {
    if (i % 3 == 0) {
      d.row(i) = random_points(rng, 1, 5.0);  // outliers, weighted 0
      w[static_cast<std::size_t>(i)] = 0.0;
    } else {
      inliers.push_back(i);
    }
  }
  EXPECT_LT((kabsch(s, d, w).rotation - r).norm(), 1e-12);
  EXPECT_LT((kabsch(s, d, inliers).rotation - r).norm(), 1e-12);
  EXPECT_GT((kabsch(s, d).rotation - r).norm(), 1e-3) << "unweighted, the outliers must matter";
  // Per-row weights with an index subset: rows outside the subset are ignored whatever their weight.
  std::vector<double> w2(60, 1.0);
  EXPECT_LT((kabsch(s, d, inliers, w2).rotation - r).norm(), 1e-12);

  const RigidFit none = kabsch(s, d, std::vector<double>(60, 0.0));
  EXPECT_EQ(none.rotation, Eigen::Matrix3d::Identity());
  EXPECT_EQ(none.weight_sum, 0.0);
  EXPECT_THROW(kabsch(s, d, std::vector<double>(3, 1.0)), std::invalid_argument);
  EXPECT_THROW(kabsch(s, d, std::vector<int>{0, 60}), std::invalid_argument);
}

TEST(Procrustes, RegistersARigidMotion) {
  std::mt19937 rng(5);
  const Eigen::Matrix3d r = random_rotation(rng);
  const Eigen::Vector3d t(0.5, -0.2, 1.5);
  MatrixX3dR s = random_points(rng, 100);
  const MatrixX3dR d = transformed(s, r, t);
  const RigidTransform x = procrustes(s, d);
  apply_transform(x, s);
  EXPECT_LT((s - d).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Procrustes, FootWeightsPinTheFeet) {
  // Per-body weights as deform/body_roles.hpp's foot_emphasis_weights gives them for the bodies
  // ground, pelvis, tibia_r, calcn_r, toes_r.
  const auto per_body = [](double foot_weight) { return std::vector<double>{1, 1, 1, foot_weight, foot_weight}; };

  // Source: a 70 cm column of 40 leg points over 10 sole points spread on the floor (two feet,
  // 60 cm across). Target: the soles where they were, the leg moved 5 cm forward (a shape change
  // no rigid motion can undo, as eq. 4's parts end up displaced from one another). Unweighted, the
  // fit drags the soles along; the heavier their weight, the less they move. The rotation follows
  // whichever part has the larger weighted spread (sum w |x - centroid|^2), so a weight of 100 on
  // ten sole points against forty leg points only halves the drift here.
  std::mt19937 rng(6);
  MatrixX3dR s = random_points(rng, 50, 0.1);
  for (int i = 0; i < 40; ++i) s(i, 1) = 0.3 + 3.5 * (s(i, 1) + 0.1);
  for (int i = 40; i < 50; ++i) {
    s(i, 0) *= 3.0;
    s(i, 1) *= 0.2;
    s(i, 2) *= 3.0;
  }
  MatrixX3dR d = s;
  for (int i = 0; i < 40; ++i) d(i, 0) += 0.05;
  MatrixX4iR bodies = MatrixX4iR::Constant(50, 4, -1);
  MatrixX4fR weights = MatrixX4fR::Zero(50, 4);
  for (int i = 0; i < 50; ++i) {
    bodies(i, 0) = i < 40 ? 2 : 3;
    weights(i, 0) = 1.0f;
  }
  auto foot_error = [&](double foot_weight) {
    std::vector<double> w(50);
    vertex_weights_from_bodies(bodies, weights, per_body(foot_weight), w);
    const RigidTransform x = procrustes(s, d, w);
    double e = 0.0;
    for (int i = 40; i < 50; ++i) e = std::max(e, (x.apply(s.row(i).transpose()) - d.row(i).transpose()).norm());
    return e;
  };
  std::vector<double> w(50);
  vertex_weights_from_bodies(bodies, weights, per_body(100.0), w);
  EXPECT_EQ(w[0], 1.0);
  EXPECT_EQ(w[45], 100.0);
  const double unweighted = foot_error(1.0), heavy = foot_error(100.0), heavier = foot_error(1e4),
               pinned = foot_error(1e9);
  EXPECT_GT(unweighted, 0.015) << "unweighted, the moved leg drags the soles along";
  EXPECT_LT(heavy, 0.75 * unweighted);
  EXPECT_LT(heavier, 0.1 * unweighted);
  EXPECT_LT(pinned, 1e-6) << "in the limit the soles alone decide";
}

}  // namespace
}  // namespace osimskin::geometry
