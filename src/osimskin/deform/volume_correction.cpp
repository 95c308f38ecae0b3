#include "osimskin/deform/volume_correction.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/geometry/mesh_volume.hpp"
#include "osimskin/geometry/vertex_normals.hpp"

namespace osimskin::deform {

namespace {

// The weight of `body` at vertex v over the vertex's summed weight (0 when it has none).
double normalised_weight(Eigen::Ref<const MatrixX4iR> bodies, Eigen::Ref<const MatrixX4fR> weights, Eigen::Index v,
                         int body) {
  double w = 0.0, sum = 0.0;
  for (int k = 0; k < 4; ++k) {
    if (bodies(v, k) < 0) continue;
    sum += weights(v, k);
    if (bodies(v, k) == body) w += weights(v, k);
  }
  return sum > 0.0 ? w / sum : 0.0;
}

Eigen::Vector3d row(Eigen::Ref<const MatrixX3dR> m, int i) { return m.row(i).transpose(); }

}  // namespace

VolumeCorrection::VolumeCorrection(const fit::FittedBody& body, std::span<const SkinJoint> joints,
                                   VolumeCorrectionOptions options)
    : VolumeCorrection(body.rest_vertices, body.triangles, body.weight_bodies, body.weight_values, joints, options) {}

VolumeCorrection::VolumeCorrection(Eigen::Ref<const MatrixX3dR> rest, Eigen::Ref<const MatrixX3iR> triangles,
                                   Eigen::Ref<const MatrixX4iR> bodies, Eigen::Ref<const MatrixX4fR> weights,
                                   std::span<const SkinJoint> joints, VolumeCorrectionOptions options)
    : triangles_(triangles), options_(options) {
  const Eigen::Index nv = rest.rows();
  if (bodies.rows() != nv || weights.rows() != nv) {
    throw std::invalid_argument(
        fmt::format("VolumeCorrection: {} rest rows, {} body rows, {} weight rows", nv, bodies.rows(), weights.rows()));
  }
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      if (triangles(f, c) < 0 || triangles(f, c) >= nv)
        throw std::invalid_argument(
            fmt::format("VolumeCorrection: triangle {} names vertex {} of {}", f, triangles(f, c), nv));
    }
  }
  // Each joint's influence per vertex; joints with no blend zone are dropped.
  std::vector<std::vector<Influence>> per_vertex(static_cast<std::size_t>(nv));
  for (const SkinJoint& joint : joints) {
    const int j = static_cast<int>(joints_.size());
    bool any = false;
    for (Eigen::Index v = 0; v < nv; ++v) {
      const double s = 4.0 * normalised_weight(bodies, weights, v, joint.parent_body) *
                       normalised_weight(bodies, weights, v, joint.child_body);
      if (s < options_.min_influence) continue;
      per_vertex[static_cast<std::size_t>(v)].push_back({j, std::min(1.0, s)});
      any = true;
    }
    if (any) joints_.push_back(joint);
  }
  const auto m = static_cast<Eigen::Index>(joints_.size());
  vertex_start_.assign(static_cast<std::size_t>(nv) + 1, 0);
  whole_field_.assign(static_cast<std::size_t>(nv), 0.0);
  for (Eigen::Index v = 0; v < nv; ++v) {
    const auto& list = per_vertex[static_cast<std::size_t>(v)];
    vertex_start_[static_cast<std::size_t>(v) + 1] =
        vertex_start_[static_cast<std::size_t>(v)] + static_cast<int>(list.size());
    for (const Influence& in : list) {
      vertex_influence_.push_back(in);
      whole_field_[static_cast<std::size_t>(v)] = std::max(whole_field_[static_cast<std::size_t>(v)], in.s);
    }
    if (!list.empty()) moving_vertices_.push_back(static_cast<int>(v));
  }
  // Each joint's triangles: every triangle with a corner in its blend zone counts whole (a
  // triangle's change is the joint's however little the corner's influence), shared between
  // the joints whose zones overlap there in proportion to their mean influence.
  std::vector<std::vector<WeightedTriangle>> per_joint(static_cast<std::size_t>(m));
  std::vector<double> mean(static_cast<std::size_t>(m));
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    std::fill(mean.begin(), mean.end(), 0.0);
    double sum = 0.0;
    for (int c = 0; c < 3; ++c) {
      const int v = triangles(f, c);
      for (int e = vertex_start_[static_cast<std::size_t>(v)]; e < vertex_start_[static_cast<std::size_t>(v) + 1];
           ++e) {
        const Influence& in = vertex_influence_[static_cast<std::size_t>(e)];
        mean[static_cast<std::size_t>(in.joint)] += in.s / 3.0;
        sum += in.s / 3.0;
      }
    }
    if (!(sum > 0.0)) continue;
    for (Eigen::Index j = 0; j < m; ++j) {
      if (mean[static_cast<std::size_t>(j)] > 0.0) {
        per_joint[static_cast<std::size_t>(j)].push_back(
            {static_cast<int>(f), mean[static_cast<std::size_t>(j)] / sum});
      }
    }
  }
  joint_start_.assign(static_cast<std::size_t>(m) + 1, 0);
  for (Eigen::Index j = 0; j < m; ++j) {
    const auto& list = per_joint[static_cast<std::size_t>(j)];
    joint_start_[static_cast<std::size_t>(j) + 1] =
        joint_start_[static_cast<std::size_t>(j)] + static_cast<int>(list.size());
    joint_triangles_.insert(joint_triangles_.end(), list.begin(), list.end());
  }
  normals_.resize(nv, 3);
  start_.resize(nv, 3);
  centres_.resize(static_cast<std::size_t>(m));
  volume_.resize(m);
  step_.resize(m);
  jacobian_.resize(m, m);
  rhs_.resize(m);
  lu_ = Eigen::PartialPivLU<Eigen::MatrixXd>(m);
  for (Eigen::Index j = 0; j < m; ++j)
    centres_[static_cast<std::size_t>(j)] = joints_[static_cast<std::size_t>(j)].rest_centre;
  std::vector<char> touches(static_cast<std::size_t>(triangles.rows()), 0);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int v = triangles(f, c);
      if (vertex_start_[static_cast<std::size_t>(v) + 1] > vertex_start_[static_cast<std::size_t>(v)])
        touches[static_cast<std::size_t>(f)] = 1;
    }
    if (touches[static_cast<std::size_t>(f)]) normal_triangles_.push_back(static_cast<int>(f));
  }
  total_.resize(m);
  held_.assign(static_cast<std::size_t>(m), 0);
  measure(rest, false);
  rest_volume_ = volume_;
  rest_whole_volume_ = geometry::signed_volume(rest, triangles_);
}

// volume_: the joints' cone volumes about centres_ at skin; with the jacobian, also normals_
// (unit, area-weighted, at the moving vertices) and jacobian_ (d volume_ / d a).
void VolumeCorrection::measure(Eigen::Ref<const MatrixX3dR> skin, bool with_jacobian) {
  if (with_jacobian) {
    for (int v : moving_vertices_) normals_.row(v).setZero();
    for (int f : normal_triangles_) {
      const int a = triangles_(f, 0), b = triangles_(f, 1), c = triangles_(f, 2);
      const Eigen::Vector3d n = (row(skin, b) - row(skin, a)).cross(row(skin, c) - row(skin, a));
      for (int v : {a, b, c}) normals_.row(v) += n.transpose();
    }
    for (int v : moving_vertices_) {
      const double len = normals_.row(v).norm();
      if (len > 0.0) normals_.row(v) /= len;
    }
    jacobian_.setZero();
  }
  volume_.setZero();
  const auto m = static_cast<Eigen::Index>(joints_.size());
  for (Eigen::Index j = 0; j < m; ++j) {
    const Eigen::Vector3d& centre = centres_[static_cast<std::size_t>(j)];
    for (int e = joint_start_[static_cast<std::size_t>(j)]; e < joint_start_[static_cast<std::size_t>(j) + 1]; ++e) {
      const WeightedTriangle& wt = joint_triangles_[static_cast<std::size_t>(e)];
      const int corner[3] = {triangles_(wt.triangle, 0), triangles_(wt.triangle, 1), triangles_(wt.triangle, 2)};
      const Eigen::Vector3d p[3] = {row(skin, corner[0]) - centre, row(skin, corner[1]) - centre,
                                    row(skin, corner[2]) - centre};
      volume_(j) += wt.s * p[0].dot(p[1].cross(p[2])) / 6.0;
      if (!with_jacobian) continue;
      for (int c = 0; c < 3; ++c) {
        const int v = corner[c];
        const int first = vertex_start_[static_cast<std::size_t>(v)],
                  last = vertex_start_[static_cast<std::size_t>(v) + 1];
        if (first == last) continue;
        const Eigen::Vector3d gradient = p[(c + 1) % 3].cross(p[(c + 2) % 3]) / 6.0;
        const double along_normal = wt.s * normals_.row(v).dot(gradient.transpose());
        for (int i = first; i < last; ++i) {
          const Influence& in = vertex_influence_[static_cast<std::size_t>(i)];
          jacobian_(j, in.joint) += in.s * along_normal;
        }
      }
    }
  }
}

void VolumeCorrection::apply(std::span<const RigidTransform> bones, Eigen::Ref<MatrixX3dR> skin) {
  if (skin.rows() != static_cast<Eigen::Index>(vertex_start_.size()) - 1) {
    throw std::invalid_argument(fmt::format("VolumeCorrection::apply: {} skin rows for a skin of {} vertices",
                                            skin.rows(), vertex_start_.size() - 1));
  }
  stats_ = {};
  const bool measure_whole = options_.whole_skin;
  if (measure_whole) stats_.volume_before = geometry::signed_volume(skin, triangles_);
  if (joints_.empty()) return;
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const int child = joints_[j].child_body;
    if (child < 0 || static_cast<std::size_t>(child) >= bones.size() || joints_[j].parent_body < 0 ||
        static_cast<std::size_t>(joints_[j].parent_body) >= bones.size()) {
      throw std::invalid_argument(
          fmt::format("VolumeCorrection::apply: joint {} names bodies {} and {}, but there are {} bones", j,
                      joints_[j].parent_body, child, bones.size()));
    }
    centres_[j] = bones[static_cast<std::size_t>(child)].apply(joints_[j].rest_centre);
  }
  for (int v : moving_vertices_) start_.row(v) = skin.row(v);
  const auto m = static_cast<Eigen::Index>(joints_.size());
  // Newton's method with the Jacobian and the normals of the skin as the method left it (a
  // chord method: the later steps only re-measure the volumes), each joint's total bounded.
  measure(skin, true);
  for (Eigen::Index j = 0; j < m; ++j) {
    held_[static_cast<std::size_t>(j)] = !(jacobian_(j, j) > 1e-12);
    if (held_[static_cast<std::size_t>(j)]) {  // a zone whose displacement cannot change its volume
      jacobian_.row(j).setZero();
      jacobian_.col(j).setZero();
      jacobian_(j, j) = 1.0;
    }
  }
  lu_.compute(jacobian_);
  total_.setZero();
  for (int step = 0; step < options_.newton_steps; ++step) {
    if (step > 0) measure(skin, false);
    rhs_ = rest_volume_ - volume_;
    for (Eigen::Index j = 0; j < m; ++j) {
      if (held_[static_cast<std::size_t>(j)]) rhs_(j) = 0.0;
    }
    step_.noalias() = lu_.solve(rhs_);
    for (Eigen::Index j = 0; j < m; ++j) {
      const double want = std::isfinite(step_(j)) ? total_(j) + step_(j) : total_(j);
      const double bounded = std::clamp(want, -options_.max_displacement, options_.max_displacement);
      step_(j) = bounded - total_(j);
      total_(j) = bounded;
    }
    for (int v : moving_vertices_) {
      double d = 0.0;
      for (int i = vertex_start_[static_cast<std::size_t>(v)]; i < vertex_start_[static_cast<std::size_t>(v) + 1];
           ++i) {
        d += step_(vertex_influence_[static_cast<std::size_t>(i)].joint) *
             vertex_influence_[static_cast<std::size_t>(i)].s;
      }
      skin.row(v) += d * normals_.row(v);
    }
  }
  if (options_.whole_skin) {
    // dV/da for the field f_i n_i is sum_i f_i |N_i| / 6 (N_i the unnormalised area-weighted
    // normal, 6 dV/dv_i on a closed mesh); two steps take the quadratic term out.
    for (int step = 0; step < 2; ++step) {
      geometry::area_weighted_normal_sums(skin, triangles_, normals_);
      double slope = 0.0;
      for (int v : moving_vertices_) slope += whole_field_[static_cast<std::size_t>(v)] * normals_.row(v).norm() / 6.0;
      if (!(slope > 0.0)) break;
      const double a = std::clamp((rest_whole_volume_ - geometry::signed_volume(skin, triangles_)) / slope,
                                  -options_.max_displacement, options_.max_displacement);
      for (int v : moving_vertices_) {
        const double len = normals_.row(v).norm();
        if (len > 0.0) skin.row(v) += (a * whole_field_[static_cast<std::size_t>(v)] / len) * normals_.row(v);
      }
    }
  }
  if (measure_whole) stats_.volume_after = geometry::signed_volume(skin, triangles_);
  for (int v : moving_vertices_) {
    stats_.largest_displacement = std::max(stats_.largest_displacement, (skin.row(v) - start_.row(v)).norm());
  }
}

}  // namespace osimskin::deform
