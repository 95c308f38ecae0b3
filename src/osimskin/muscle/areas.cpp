#include "osimskin/muscle/areas.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "osimskin/osim/kinematics.hpp"

namespace osimskin::muscle {

namespace {

double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

int parent_of(const osim::Model& m, int body) { return body <= 0 ? -1 : m.joints[m.bodies[body].joint].parent_body; }

}  // namespace

std::vector<int> spanned_bodies(const osim::Model& model, const osim::Muscle& muscle) {
  std::set<int> ends;
  for (const auto& p : muscle.points) ends.insert(p.body);
  // The tree path between every pair of attachment bodies: each body up to their common ancestor.
  std::set<int> out(ends.begin(), ends.end());
  for (int a : ends) {
    for (int b : ends) {
      std::vector<int> up_a, up_b;
      for (int x = a; x >= 0; x = parent_of(model, x)) up_a.push_back(x);
      for (int x = b; x >= 0; x = parent_of(model, x)) up_b.push_back(x);
      int common = 0;
      for (int x : up_a) {
        if (std::find(up_b.begin(), up_b.end(), x) != up_b.end()) {
          common = x;
          break;
        }
      }
      for (int x : up_a) {
        out.insert(x);
        if (x == common) break;
      }
      for (int x : up_b) {
        out.insert(x);
        if (x == common) break;
      }
    }
  }
  out.erase(0);
  return {out.begin(), out.end()};
}

std::vector<MuscleArea> muscle_areas(const osim::Model& model, const fit::FittedBody& body,
                                     const AreaOptions& options) {
  const auto x = osim::body_transforms(model, body.q0);
  const std::vector<int> dominant = fit::dominant_body(body);
  // Each body's bone axis at q0: from its joint centre to the centre of its (first) child joint.
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> axis(model.bodies.size());
  std::vector<bool> has_axis(model.bodies.size(), false);
  for (const auto& j : model.joints) {
    const int parent = j.parent_body;
    if (parent <= 0 || has_axis[parent]) continue;
    const auto& pj = model.joints[model.bodies[parent].joint];
    axis[parent] = {x[parent].apply(pj.child_offset.translation), x[j.child_body].apply(j.child_offset.translation)};
    has_axis[parent] = (axis[parent].second - axis[parent].first).norm() > 0.05;
  }
  std::vector<MuscleArea> out(model.muscles.size());
  std::vector<Eigen::Vector3d> path;
  const double c = options.max_distance;
  for (std::size_t m = 0; m < model.muscles.size(); ++m) {
    const auto& muscle = model.muscles[m];
    osim::muscle_path_points(model, muscle, body.q0.data(), x, path);
    const std::vector<int> span = spanned_bodies(model, muscle);
    std::vector<bool> allowed(model.bodies.size(), false);
    for (int b : span) allowed[b] = true;
    Eigen::AlignedBox3d box;
    for (const auto& p : path) box.extend(p);
    box.min().array() -= c;
    box.max().array() += c;
    std::set<int> bodies;
    for (Eigen::Index v = 0; v < body.rest_vertices.rows(); ++v) {
      const Eigen::Vector3d p = body.rest_vertices.row(v).transpose();
      if (!box.contains(p)) continue;
      bool ok = true;
      for (int k = 0; k < 4 && ok; ++k) {
        const int b = body.weight_bodies(v, k);
        if (b >= 0 && body.weight_values(v, k) > 0.0f && !allowed[b]) ok = false;
      }
      if (!ok) continue;
      double d = 1e300;
      for (std::size_t s = 0; s + 1 < path.size(); ++s) d = std::min(d, segment_distance(p, path[s], path[s + 1]));
      if (d > c) continue;
      const int own = dominant[static_cast<std::size_t>(v)];
      if (own > 0 && has_axis[own] && segment_distance(p, axis[own].first, axis[own].second) + 0.01 < d) continue;
      double w = 1.0;
      if (options.falloff) {
        const double t = std::clamp((d - 0.5 * c) / (0.5 * c), 0.0, 1.0);
        w = 1.0 - t * t * (3.0 - 2.0 * t);
        if (w <= 0.0) continue;
      }
      out[m].vertices.push_back(static_cast<int>(v));
      out[m].weights.push_back(static_cast<float>(w));
      if (own > 0) bodies.insert(own);
    }
    out[m].bodies.assign(bodies.begin(), bodies.end());
  }
  return out;
}

}  // namespace osimskin::muscle
