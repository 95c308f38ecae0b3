#include "support/synthetic_body.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

namespace osimskin::test {

fit::FittedBody tube_chain(const TubeChainSpec& spec) {
  if (spec.segments < 1 || spec.ring_vertices < 3 || spec.rings_per_segment < 1 || !(spec.segment_length > 0.0) ||
      !(spec.radius > 0.0) || spec.blend < 0.0 || spec.blend > 1.0)
    throw std::invalid_argument("tube_chain: invalid spec");
  if (!spec.body_names.empty() && spec.body_names.size() != static_cast<std::size_t>(spec.segments) + 1)
    throw std::invalid_argument(
        fmt::format("tube_chain: {} body names for {} bodies", spec.body_names.size(), spec.segments + 1));
  const int m = spec.ring_vertices;
  const int rings = spec.segments * spec.rings_per_segment + 1;
  const double length = spec.segments * spec.segment_length;
  const int nv = rings * m + 2;
  const int pole0 = rings * m, pole1 = rings * m + 1;

  fit::FittedBody body;
  body.template_name = "tube_chain";
  body.model_name = fmt::format("tube_chain_{}", spec.segments);
  body.body_names = spec.body_names;
  if (body.body_names.empty()) {
    body.body_names.push_back("ground");
    for (int s = 1; s <= spec.segments; ++s) body.body_names.push_back(fmt::format("segment{}", s));
  }
  body.q0 = Eigen::VectorXd::Zero(spec.segments);
  body.bind.resize(static_cast<std::size_t>(spec.segments) + 1);
  for (int s = 0; s < spec.segments; ++s)
    body.bind[static_cast<std::size_t>(s) + 1].translation = {s * spec.segment_length, 0, 0};

  body.rest_vertices.resize(nv, 3);
  body.weight_bodies.setConstant(nv, 4, -1);
  body.weight_values.setZero(nv, 4);
  const double h = 0.5 * spec.blend * spec.segment_length;
  auto weigh = [&](int v, double x) {
    const int seg = std::clamp(static_cast<int>(std::floor(x / spec.segment_length)), 0, spec.segments - 1);
    // The nearest interior joint, if x is within its blend zone.
    const int joint = static_cast<int>(std::lround(x / spec.segment_length));
    if (h > 0.0 && joint >= 1 && joint < spec.segments && std::abs(x - joint * spec.segment_length) < h) {
      const double t = (x - (joint * spec.segment_length - h)) / (2.0 * h);
      const double child = t * t * (3.0 - 2.0 * t);
      body.weight_bodies(v, 0) = joint;      // the parent segment joint - 1 is body `joint`
      body.weight_bodies(v, 1) = joint + 1;  // the child
      body.weight_values(v, 0) = static_cast<float>(1.0 - child);
      body.weight_values(v, 1) = static_cast<float>(child);
      if (body.weight_values(v, 1) == 0.0f) body.weight_bodies(v, 1) = -1;
      if (body.weight_values(v, 0) == 0.0f) {
        body.weight_bodies(v, 0) = body.weight_bodies(v, 1);
        body.weight_values(v, 0) = body.weight_values(v, 1);
        body.weight_bodies(v, 1) = -1;
        body.weight_values(v, 1) = 0.0f;
      }
    } else {
      body.weight_bodies(v, 0) = seg + 1;
      body.weight_values(v, 0) = 1.0f;
    }
  };
  for (int i = 0; i < rings; ++i) {
    const double x = length * i / (rings - 1);
    for (int j = 0; j < m; ++j) {
      const double th = 2.0 * std::numbers::pi * j / m;
      const int v = i * m + j;
      body.rest_vertices.row(v) << x, spec.radius * std::cos(th), spec.radius * std::sin(th);
      weigh(v, x);
    }
  }
  body.rest_vertices.row(pole0) << 0.0, 0.0, 0.0;
  body.rest_vertices.row(pole1) << length, 0.0, 0.0;
  weigh(pole0, 0.0);
  weigh(pole1, length);

  body.triangles.resize(2 * m * (rings - 1) + 2 * m, 3);
  int f = 0;
  for (int i = 0; i + 1 < rings; ++i)
    for (int j = 0; j < m; ++j) {
      const int a = i * m + j, b = i * m + (j + 1) % m, c = (i + 1) * m + j, d = (i + 1) * m + (j + 1) % m;
      body.triangles.row(f++) << a, b, c;
      body.triangles.row(f++) << b, d, c;
    }
  for (int j = 0; j < m; ++j) {
    body.triangles.row(f++) << pole0, (j + 1) % m, j;
    body.triangles.row(f++) << pole1, (rings - 1) * m + j, (rings - 1) * m + (j + 1) % m;
  }
  return body;
}

std::vector<RigidTransform> tube_chain_ground_transforms(const TubeChainSpec& spec,
                                                         std::span<const Eigen::Matrix3d> joint_rotations) {
  if (joint_rotations.size() != static_cast<std::size_t>(spec.segments))
    throw std::invalid_argument(fmt::format("tube_chain_ground_transforms: {} rotations for {} segments",
                                            joint_rotations.size(), spec.segments));
  std::vector<RigidTransform> x(static_cast<std::size_t>(spec.segments) + 1);
  for (int s = 0; s < spec.segments; ++s) {
    RigidTransform joint;
    joint.rotation = joint_rotations[static_cast<std::size_t>(s)];
    joint.translation = s == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(spec.segment_length, 0, 0);
    x[static_cast<std::size_t>(s) + 1] = x[static_cast<std::size_t>(s)] * joint;
  }
  return x;
}

std::vector<Eigen::Vector3d> tube_chain_joint_centres(const TubeChainSpec& spec,
                                                      std::span<const RigidTransform> ground_transforms) {
  if (ground_transforms.size() != static_cast<std::size_t>(spec.segments) + 1)
    throw std::invalid_argument("tube_chain_joint_centres: one transform per body expected");
  std::vector<Eigen::Vector3d> out;
  for (int s = 0; s < spec.segments; ++s) out.push_back(ground_transforms[static_cast<std::size_t>(s) + 1].translation);
  out.push_back(ground_transforms.back().apply(Eigen::Vector3d(spec.segment_length, 0, 0)));
  return out;
}

SimpleMesh box_mesh(const Eigen::Vector3d& centre, const Eigen::Vector3d& half_extents) {
  SimpleMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.vertices.row(i) << centre.x() + ((i & 1) ? half_extents.x() : -half_extents.x()),
        centre.y() + ((i & 2) ? half_extents.y() : -half_extents.y()),
        centre.z() + ((i & 4) ? half_extents.z() : -half_extents.z());
  // Vertex i has x bit 1, y bit 2, z bit 4. Each face as two counter-clockwise triangles seen from outside.
  m.triangles.resize(12, 3);
  m.triangles << 0, 4, 6, 0, 6, 2,  // -x
      1, 3, 7, 1, 7, 5,             // +x
      0, 1, 5, 0, 5, 4,             // -y
      2, 6, 7, 2, 7, 3,             // +y
      0, 2, 3, 0, 3, 1,             // -z
      4, 5, 7, 4, 7, 6;             // +z
  return m;
}

SimpleMesh icosphere(int levels, double radius, const Eigen::Vector3d& centre) {
  if (levels < 0) throw std::invalid_argument("icosphere: negative levels");
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[static_cast<std::size_t>(a)] + v[static_cast<std::size_t>(b)]).normalized());
      const int id = static_cast<int>(v.size()) - 1;
      mid.emplace(key, id);
      return id;
    };
    std::vector<std::array<int, 3>> next;
    next.reserve(f.size() * 4);
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f = std::move(next);
  }
  SimpleMesh m;
  m.vertices.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i)
    m.vertices.row(static_cast<Eigen::Index>(i)) = (centre + radius * v[i]).transpose();
  m.triangles.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.triangles.row(static_cast<Eigen::Index>(i)) << f[i][0], f[i][1], f[i][2];
  return m;
}

SimpleMesh concatenate(const SimpleMesh& a, const SimpleMesh& b) {
  SimpleMesh m;
  m.vertices.resize(a.vertices.rows() + b.vertices.rows(), 3);
  m.vertices << a.vertices, b.vertices;
  m.triangles.resize(a.triangles.rows() + b.triangles.rows(), 3);
  m.triangles.topRows(a.triangles.rows()) = a.triangles;
  m.triangles.bottomRows(b.triangles.rows()) = b.triangles.array() + static_cast<int>(a.vertices.rows());
  return m;
}

}  // namespace osimskin::test
