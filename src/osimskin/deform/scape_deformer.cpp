#include "osimskin/deform/scape_deformer.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "osimskin/core/error.hpp"
#include "osimskin/deform/body_roles.hpp"
#include "osimskin/deform/dual_quaternion_skinning.hpp"
#include "osimskin/geometry/kabsch.hpp"
#include "osimskin/geometry/procrustes.hpp"

namespace osimskin::deform {

ScapeDeformerOptions scape_options_for(const osim::Model& model) {
  ScapeDeformerOptions o;
  for (std::size_t b = 1; b < model.bodies.size() && o.root_body < 0; ++b) {
    if (model.joints[static_cast<std::size_t>(model.bodies[b].joint)].parent_body == 0)
      o.root_body = static_cast<int>(b);
  }
  return o;
}

const char* gradient_source_name(GradientSource source) {
  switch (source) {
    case GradientSource::learned: return "learned SCAPE model";
    case GradientSource::blended: return "blended rotations";
  }
  return "?";
}

namespace {

std::uint64_t triangle_key(int a, int b, int c) {
  std::array<int, 3> v{a, b, c};
  std::sort(v.begin(), v.end());
  // 21 bits per index covers 2 million vertices.
  return (static_cast<std::uint64_t>(v[0]) << 42) | (static_cast<std::uint64_t>(v[1]) << 21) |
         static_cast<std::uint64_t>(v[2]);
}

}  // namespace

struct ScapeDeformer::Impl {
  GradientSource source = GradientSource::blended;
  Eigen::Index n_vertices = 0, n_triangles = 0;
  std::size_t n_bodies = 0;
  MatrixX3dR rest;
  DeformationGradientSolver solve;
  std::vector<Eigen::Matrix3d> gradients;
  MatrixX3dR anchor_positions;
  std::vector<double> registration_weights;
  bool register_rigidly = true;
  bool soft_positions = false;
  RigidTransform registration;
  std::vector<int> isolated;  // vertices in no triangle: they keep their skinned position

  // Blended source.
  PartRotationSource part_rotations = PartRotationSource::bone_transforms;
  MatrixX4iR tri_bodies;  // F x 4, -1 = unused
  Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor> tri_weights;
  std::vector<Eigen::Quaterniond> body_quaternions;
  std::vector<std::vector<int>> body_regions;  // kabsch option: vertices each body dominates

  // Learned source (copied from the model, reordered to the body's triangles).
  MatrixX3dR scape_template;
  std::vector<std::vector<int>> part_vertices;
  std::vector<Eigen::Matrix3d> part_rest_to_template;  // R0_p
  std::vector<Eigen::Matrix3d> part_frame;             // R_p of this frame
  std::vector<std::array<int, 2>> joint_parts;
  std::vector<Eigen::Matrix3d> joint_bases;
  std::vector<Eigen::Vector3d> twists;
  std::vector<int> tri_part;
  std::vector<std::array<int, 2>> tri_joints;
  std::vector<double> regression;  // 63 per body triangle

  void blended_gradients(Eigen::Ref<const MatrixX3dR> lbs, std::span<const RigidTransform> bones);
  void learned_gradients(Eigen::Ref<const MatrixX3dR> lbs);
};

ScapeDeformer::ScapeDeformer(const fit::FittedBody& body, const ScapeModel* model, ScapeDeformerOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.n_vertices = body.rest_vertices.rows();
  s.n_triangles = body.triangles.rows();
  s.n_bodies = body.bind.size();
  if (body.weight_bodies.rows() != s.n_vertices || body.weight_values.rows() != s.n_vertices)
    throw std::invalid_argument(fmt::format("ScapeDeformer: {} vertices but {} / {} weight rows", s.n_vertices,
                                            body.weight_bodies.rows(), body.weight_values.rows()));
  if (s.n_bodies == 0) s.n_bodies = body.body_names.size();
  for (Eigen::Index v = 0; v < s.n_vertices; ++v)
    for (int k = 0; k < 4; ++k)
      if (body.weight_bodies(v, k) >= static_cast<int>(s.n_bodies))
        throw std::invalid_argument(fmt::format("ScapeDeformer: vertex {} names body {}, but the body has {} bodies", v,
                                                body.weight_bodies(v, k), s.n_bodies));
  s.rest = body.rest_vertices;
  std::vector<double> position_weights;
  {
    // Soft positions only where some body is held (a skin with neither feet nor hands nor a held
    // root is placed by the rigid registration).
    std::vector<double> per_body(s.n_bodies, 0.0);
    for (std::size_t b = 0; b < per_body.size(); ++b) {
      const bool named = b < body.body_names.size();
      per_body[b] = named && is_foot_body(body.body_names[b])   ? options.foot_position_weight
                    : named && is_hand_body(body.body_names[b]) ? options.hand_position_weight
                    : static_cast<int>(b) == options.root_body  ? options.root_position_weight
                                                                : options.position_weight;
    }
    if (std::any_of(per_body.begin(), per_body.end(), [](double w) { return w > 0.0; })) {
      position_weights.resize(static_cast<std::size_t>(s.n_vertices));
      geometry::vertex_weights_from_bodies(body.weight_bodies, body.weight_values, per_body, position_weights);
      s.soft_positions = true;
    }
  }
  s.solve.precompute(body.rest_vertices, body.triangles, options.solver, {}, position_weights);
  s.gradients.assign(static_cast<std::size_t>(s.n_triangles), Eigen::Matrix3d::Identity());
  s.anchor_positions.resize(static_cast<Eigen::Index>(s.solve.anchors().size()), 3);
  {
    std::vector<char> used(static_cast<std::size_t>(s.n_vertices), 0);
    for (Eigen::Index f = 0; f < s.n_triangles; ++f)
      for (int c = 0; c < 3; ++c) used[static_cast<std::size_t>(body.triangles(f, c))] = 1;
    for (Eigen::Index v = 0; v < s.n_vertices; ++v)
      if (!used[static_cast<std::size_t>(v)]) s.isolated.push_back(static_cast<int>(v));
  }

  // Registration weights.
  s.register_rigidly = options.register_rigidly;
  std::vector<double> body_weights = options.registration_body_weights;
  if (body_weights.empty()) {
    body_weights = foot_emphasis_weights(body.body_names, options.foot_weight);
    body_weights.resize(s.n_bodies, 1.0);
  }
  if (body_weights.size() != s.n_bodies)
    throw std::invalid_argument(
        fmt::format("ScapeDeformer: {} registration body weights for {} bodies", body_weights.size(), s.n_bodies));
  s.registration_weights.resize(static_cast<std::size_t>(s.n_vertices));
  geometry::vertex_weights_from_bodies(body.weight_bodies, body.weight_values, body_weights, s.registration_weights);

  if (model == nullptr) {
    s.source = GradientSource::blended;
    s.part_rotations = options.blended_rotations;
    s.tri_bodies.resize(s.n_triangles, 4);
    s.tri_weights.resize(s.n_triangles, 4);
    for (Eigen::Index f = 0; f < s.n_triangles; ++f) {
      std::array<std::pair<double, int>, 12> acc{};
      int n = 0;
      for (int c = 0; c < 3; ++c) {
        const int v = body.triangles(f, c);
        for (int k = 0; k < 4; ++k) {
          const int b = body.weight_bodies(v, k);
          const double w = body.weight_values(v, k);
          if (b < 0 || w <= 0.0) continue;
          int i = 0;
          while (i < n && acc[static_cast<std::size_t>(i)].second != b) ++i;
          if (i == n) acc[static_cast<std::size_t>(n++)] = {0.0, b};
          acc[static_cast<std::size_t>(i)].first += w;
        }
      }
      for (int i = 1; i < n; ++i)  // insertion sort of at most 12 entries, largest first
        for (int j = i; j > 0 && acc[static_cast<std::size_t>(j)].first > acc[static_cast<std::size_t>(j - 1)].first;
             --j)
          std::swap(acc[static_cast<std::size_t>(j)], acc[static_cast<std::size_t>(j - 1)]);
      const int keep = std::min(n, 4);
      double sum = 0.0;
      for (int i = 0; i < keep; ++i) sum += acc[static_cast<std::size_t>(i)].first;
      for (int i = 0; i < 4; ++i) {
        s.tri_bodies(f, i) = i < keep ? acc[static_cast<std::size_t>(i)].second : -1;
        s.tri_weights(f, i) = i < keep && sum > 0.0 ? acc[static_cast<std::size_t>(i)].first / sum : 0.0;
      }
    }
    s.body_quaternions.assign(s.n_bodies, Eigen::Quaterniond::Identity());
    if (s.part_rotations == PartRotationSource::kabsch) {
      s.body_regions.assign(s.n_bodies, {});
      const std::vector<int> dominant = fit::dominant_body(body);
      for (Eigen::Index v = 0; v < s.n_vertices; ++v)
        if (dominant[static_cast<std::size_t>(v)] >= 0)
          s.body_regions[static_cast<std::size_t>(dominant[static_cast<std::size_t>(v)])].push_back(
              static_cast<int>(v));
    }
    return;
  }

  // Learned source.
  s.source = GradientSource::learned;
  const std::string file = model->file.string();
  if (model->vertex_count() != s.n_vertices)
    throw InputError(file, "",
                     fmt::format("the SCAPE model has {} template vertices, the fitted body {}: a learned "
                                 "model only applies to a body with the model's own topology",
                                 model->vertex_count(), s.n_vertices));
  std::unordered_map<std::uint64_t, int> by_vertices;
  by_vertices.reserve(static_cast<std::size_t>(model->triangle_count()) * 2);
  for (Eigen::Index t = 0; t < model->triangle_count(); ++t)
    by_vertices.emplace(triangle_key(model->triangles(t, 0), model->triangles(t, 1), model->triangles(t, 2)),
                        static_cast<int>(t));
  s.scape_template = model->vertices;
  s.part_vertices.resize(model->parts.size());
  s.part_rest_to_template.resize(model->parts.size());
  s.part_frame.assign(model->parts.size(), Eigen::Matrix3d::Identity());
  for (std::size_t p = 0; p < model->parts.size(); ++p) {
    s.part_vertices[p] = model->parts[p].vertices;
    s.part_rest_to_template[p] = geometry::kabsch(body.rest_vertices, model->vertices, s.part_vertices[p]).rotation;
  }
  for (const ScapeJoint& j : model->joints) s.joint_parts.push_back({j.part0, j.part1});
  s.joint_bases = model->joint_bases;
  s.twists.assign(model->joints.size(), Eigen::Vector3d::Zero());
  s.tri_part.resize(static_cast<std::size_t>(s.n_triangles));
  s.tri_joints.resize(static_cast<std::size_t>(s.n_triangles));
  s.regression.resize(static_cast<std::size_t>(s.n_triangles) * 63);
  for (Eigen::Index f = 0; f < s.n_triangles; ++f) {
    const auto it = by_vertices.find(triangle_key(body.triangles(f, 0), body.triangles(f, 1), body.triangles(f, 2)));
    if (it == by_vertices.end())
      throw InputError(file, "",
                       fmt::format("the fitted body's triangle {} ({}, {}, {}) is not a triangle of the SCAPE "
                                   "model",
                                   f, body.triangles(f, 0), body.triangles(f, 1), body.triangles(f, 2)));
    const std::size_t t = static_cast<std::size_t>(it->second), fi = static_cast<std::size_t>(f);
    s.tri_part[fi] = model->triangle_parts[t];
    s.tri_joints[fi] = {model->triangle_joints(it->second, 0), model->triangle_joints(it->second, 1)};
    std::copy_n(model->regression.begin() + static_cast<std::ptrdiff_t>(t * 63), 63,
                s.regression.begin() + static_cast<std::ptrdiff_t>(fi * 63));
  }
}

ScapeDeformer::~ScapeDeformer() = default;
ScapeDeformer::ScapeDeformer(ScapeDeformer&&) noexcept = default;
ScapeDeformer& ScapeDeformer::operator=(ScapeDeformer&&) noexcept = default;

GradientSource ScapeDeformer::source() const { return impl_->source; }
std::span<const Eigen::Matrix3d> ScapeDeformer::gradients() const { return impl_->gradients; }
const RigidTransform& ScapeDeformer::registration() const { return impl_->registration; }
const DeformationGradientSolver& ScapeDeformer::solver() const { return impl_->solve; }

void ScapeDeformer::Impl::blended_gradients(Eigen::Ref<const MatrixX3dR> lbs, std::span<const RigidTransform> bones) {
  for (std::size_t b = 0; b < n_bodies; ++b) {
    Eigen::Matrix3d r;
    if (part_rotations == PartRotationSource::kabsch && body_regions[b].size() >= 3)
      r = geometry::kabsch(rest, lbs, body_regions[b]).rotation;
    else r = nearest_rotation_matrix(bones[b].rotation);
    body_quaternions[b] = Eigen::Quaterniond(r).normalized();
  }
  for (Eigen::Index f = 0; f < n_triangles; ++f) {
    const int pivot = tri_bodies(f, 0);
    if (pivot < 0) {
      gradients[static_cast<std::size_t>(f)].setIdentity();
      continue;
    }
    const Eigen::Vector4d& ref = body_quaternions[static_cast<std::size_t>(pivot)].coeffs();
    Eigen::Vector4d q = Eigen::Vector4d::Zero();
    for (int k = 0; k < 4; ++k) {
      const int b = tri_bodies(f, k);
      if (b < 0) break;
      const Eigen::Vector4d& c = body_quaternions[static_cast<std::size_t>(b)].coeffs();
      q.noalias() += (c.dot(ref) < 0.0 ? -tri_weights(f, k) : tri_weights(f, k)) * c;
    }
    gradients[static_cast<std::size_t>(f)] = Eigen::Quaterniond(q / q.norm()).toRotationMatrix();
  }
}

void ScapeDeformer::Impl::learned_gradients(Eigen::Ref<const MatrixX3dR> lbs) {
  for (std::size_t p = 0; p < part_vertices.size(); ++p)
    part_frame[p] = geometry::kabsch(scape_template, lbs, part_vertices[p]).rotation;
  for (std::size_t j = 0; j < joint_parts.size(); ++j)
    twists[j] = scape_joint_twist(part_frame[static_cast<std::size_t>(joint_parts[j][0])],
                                  part_frame[static_cast<std::size_t>(joint_parts[j][1])], joint_bases[j]);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  for (std::size_t f = 0; f < static_cast<std::size_t>(n_triangles); ++f) {
    const int j0 = tri_joints[f][0], j1 = tri_joints[f][1];
    const Eigen::Vector3d& r0 = j0 >= 0 ? twists[static_cast<std::size_t>(j0)] : zero;
    const Eigen::Vector3d& r1 = j1 >= 0 ? twists[static_cast<std::size_t>(j1)] : zero;
    const double* a = regression.data() + f * 63;
    Eigen::Matrix3d q;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k, a += 7)
        q(i, k) = r0.x() * a[0] + r0.y() * a[1] + r0.z() * a[2] + r1.x() * a[3] + r1.y() * a[4] + r1.z() * a[5] + a[6];
    const std::size_t p = static_cast<std::size_t>(tri_part[f]);
    gradients[f].noalias() = part_frame[p] * (q * part_rest_to_template[p]);
  }
}

void ScapeDeformer::deform(Eigen::Ref<const MatrixX3dR> lbs, std::span<const RigidTransform> bones,
                           Eigen::Ref<MatrixX3dR> out) {
  Impl& s = *impl_;
  if (lbs.rows() != s.n_vertices || out.rows() != s.n_vertices)
    throw std::invalid_argument(fmt::format("ScapeDeformer::deform: {} skinned rows, {} output rows for {} vertices",
                                            lbs.rows(), out.rows(), s.n_vertices));
  if (lbs.data() == out.data()) throw std::invalid_argument("ScapeDeformer::deform: out must not be the skinned input");
  if (s.source == GradientSource::blended) {
    if (bones.size() != s.n_bodies)
      throw std::invalid_argument(
          fmt::format("ScapeDeformer::deform: {} bone transforms for {} bodies", bones.size(), s.n_bodies));
    s.blended_gradients(lbs, bones);
  } else {
    s.learned_gradients(lbs);
  }
  const std::vector<int>& anchors = s.solve.anchors();
  for (std::size_t k = 0; k < anchors.size(); ++k)
    s.anchor_positions.row(static_cast<Eigen::Index>(k)) = lbs.row(anchors[k]);
  s.solve.solve(s.gradients, s.anchor_positions, lbs, out);
  if (s.register_rigidly && !s.soft_positions) {
    s.registration = geometry::procrustes(out, lbs, s.registration_weights);
    geometry::apply_transform(s.registration, out);
  } else {
    s.registration = RigidTransform::identity();
  }
  for (int v : s.isolated) out.row(v) = lbs.row(v);
}

}  // namespace osimskin::deform
