#include "osimskin/fit/segment_scaling.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "osimskin/osim/kinematics.hpp"

namespace osimskin::fit {

namespace {
int parent_body(const osim::Model& m, int body) { return body <= 0 ? -1 : m.joints[m.bodies[body].joint].parent_body; }
}  // namespace

SegmentScaling compute_segment_scaling(const osim::Model& model, const std::vector<JointCorrespondence>& cs,
                                       const Eigen::VectorXd& q) {
  const std::size_t nb = model.bodies.size();
  const auto x = osim::body_transforms(model, q);
  std::vector<Eigen::Vector3d> model_point(cs.size());
  for (std::size_t i = 0; i < cs.size(); ++i) model_point[i] = x[cs[i].body].apply(cs[i].body_point);

  // The correspondence at each body's entry, and each correspondence's nearest ancestor one.
  std::vector<int> entry(nb, -1);
  for (std::size_t i = 0; i < cs.size(); ++i) entry[cs[i].body] = static_cast<int>(i);
  auto ancestor_entry = [&](int body) {
    for (int b = parent_body(model, body); b > 0; b = parent_body(model, b)) {
      if (entry[b] >= 0) return entry[b];
    }
    return -1;
  };
  // Ratios per body: segments from a correspondence to its children correspondences belong to
  // the body of the first; correspondences with no ancestor (hips, lumbar: all on the root)
  // give the root's ratios pairwise.
  std::vector<double> ratio_sum(nb, 0.0);
  std::vector<int> ratio_count(nb, 0);
  std::vector<int> roots;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const int a = ancestor_entry(cs[i].body);
    if (a < 0) {
      roots.push_back(static_cast<int>(i));
      continue;
    }
    const double dt = (cs[i].template_point - cs[a].template_point).norm();
    const double dm = (model_point[i] - model_point[a]).norm();
    if (dt < 1e-6) continue;
    ratio_sum[cs[a].body] += dm / dt;
    ++ratio_count[cs[a].body];
  }
  int root_body = 0;
  for (std::size_t b = 1; b < nb && root_body == 0; ++b) {
    if (parent_body(model, static_cast<int>(b)) == 0) root_body = static_cast<int>(b);
  }
  // The root's pairs; the lateral ones (mostly along Z: hip to hip) give the root's width.
  double lateral_sum = 0.0;
  int lateral_n = 0;
  for (std::size_t i = 0; i < roots.size(); ++i) {
    for (std::size_t k = i + 1; k < roots.size(); ++k) {
      const Eigen::Vector3d t = cs[roots[i]].template_point - cs[roots[k]].template_point;
      const double dt = t.norm();
      if (dt < 1e-6) continue;
      const double ratio = (model_point[roots[i]] - model_point[roots[k]]).norm() / dt;
      ratio_sum[root_body] += ratio;
      ++ratio_count[root_body];
      if (std::abs(t.z()) > 0.9 * dt) {
        lateral_sum += ratio;
        ++lateral_n;
      }
    }
  }

  SegmentScaling s;
  s.scale.assign(nb, 1.0);
  s.origin.assign(nb, Eigen::Vector3d::Zero());
  s.new_origin.assign(nb, Eigen::Vector3d::Zero());
  s.scale3.assign(nb, Eigen::Vector3d::Ones());
  s.pairs = ratio_count;
  // The overall ratio, for bodies with nothing of their own above them either.
  double all = 0.0;
  int all_n = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    all += ratio_sum[b];
    all_n += ratio_count[b];
  }
  // Bodies with no segment of their own below the root (a trunk without arms or head, feet
  // without toes) take the median of the limb segments' scales: the lumbar joint is placed
  // differently in every model, so the root's own height ratio is a poor guide for the trunk.
  std::vector<double> limb;
  for (std::size_t b = 0; b < nb; ++b) {
    if (ratio_count[b] > 0 && static_cast<int>(b) != root_body) limb.push_back(ratio_sum[b] / ratio_count[b]);
  }
  double global = all_n > 0 ? all / all_n : 1.0;
  if (!limb.empty()) {
    std::nth_element(limb.begin(), limb.begin() + static_cast<std::ptrdiff_t>(limb.size() / 2), limb.end());
    global = limb[limb.size() / 2];
  }
  Eigen::Vector3d root_origin = Eigen::Vector3d::Zero();
  for (int r : roots) root_origin += cs[r].template_point;
  if (!roots.empty()) root_origin /= static_cast<double>(roots.size());
  for (const auto& j : model.joints) {  // parents first
    const int b = j.child_body;
    const int p = j.parent_body;
    if (ratio_count[b] > 0) {
      s.scale[b] = ratio_sum[b] / ratio_count[b];
    } else if (p > 0 && p != root_body) {
      s.scale[b] = s.scale[p];
    } else {
      s.scale[b] = global;
    }
    s.scale3[b] = Eigen::Vector3d::Constant(s.scale[b]);
    if (p <= 0 && lateral_n > 0) {
      // The root: its width from the hips, its height and depth from the limbs (see above).
      const double lateral = lateral_sum / lateral_n;
      s.scale3[b] = Eigen::Vector3d(global, global, lateral);
      s.scale[b] = (2 * global + lateral) / 3.0;
    }
    if (p <= 0) {
      s.origin[b] = root_origin;
      s.new_origin[b] = root_origin;
    } else {
      s.origin[b] = entry[b] >= 0 ? cs[entry[b]].template_point : s.origin[p];
      s.new_origin[b] = s.apply(p, s.origin[b]);
    }
  }
  return s;
}

void merge_weights_per_body(const body::BodyTemplate& tmpl, const BodyMap& map, MatrixX4iR& bodies,
                            MatrixX4fR& weights) {
  const int nv = tmpl.weights.vertex_count();
  bodies.setConstant(nv, 4, -1);
  weights.setZero(nv, 4);
  std::vector<std::pair<int, float>> acc;
  for (int v = 0; v < nv; ++v) {
    acc.clear();
    for (int k = tmpl.weights.offsets[v]; k < tmpl.weights.offsets[v + 1]; ++k) {
      const int body = map.body_of_bone[tmpl.weights.bones[k]];
      const float w = tmpl.weights.weights[k];
      auto it = std::find_if(acc.begin(), acc.end(), [&](const auto& e) { return e.first == body; });
      if (it == acc.end()) {
        acc.emplace_back(body, w);
      } else {
        it->second += w;
      }
    }
    std::sort(acc.begin(), acc.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
    const std::size_t n = std::min<std::size_t>(4, acc.size());
    float total = 0.0f;
    for (std::size_t k = 0; k < n; ++k) total += acc[k].second;
    for (std::size_t k = 0; k < n; ++k) {
      bodies(v, static_cast<Eigen::Index>(k)) = acc[k].first;
      weights(v, static_cast<Eigen::Index>(k)) = total > 0 ? acc[k].second / total : 0.0f;
    }
  }
}

void apply_segment_scaling(body::BodyTemplate& tmpl, const BodyMap& map, const SegmentScaling& s,
                           const MatrixX4iR& bodies, const MatrixX4fR& weights) {
  apply_body_maps(
      tmpl, map, [&s](int b, const Eigen::Vector3d& x) { return s.apply(b, x); }, bodies, weights);
}

void apply_body_maps(body::BodyTemplate& tmpl, const BodyMap& map,
                     const std::function<Eigen::Vector3d(int, const Eigen::Vector3d&)>& apply, const MatrixX4iR& bodies,
                     const MatrixX4fR& weights) {
  const Eigen::Index nv = tmpl.vertices.rows();
  auto blend = [&](Eigen::Index v, const Eigen::Vector3d& p) {
    Eigen::Vector3d out = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) {
      const int b = bodies(v, k);
      if (b < 0) continue;
      out += static_cast<double>(weights(v, k)) * apply(b, p);
    }
    return out;
  };
  // Markers follow their nearest vertex's blend (found before the vertices move).
  std::vector<Eigen::Index> marker_vertex(tmpl.markers.size(), 0);
  for (std::size_t m = 0; m < tmpl.markers.size(); ++m) {
    (tmpl.vertices.rowwise() - tmpl.markers[m].second.transpose()).rowwise().squaredNorm().minCoeff(&marker_vertex[m]);
  }
  for (std::size_t m = 0; m < tmpl.markers.size(); ++m)
    tmpl.markers[m].second = blend(marker_vertex[m], tmpl.markers[m].second);
  for (Eigen::Index v = 0; v < nv; ++v) {
    const Eigen::Vector3d p = tmpl.vertices.row(v).transpose();
    tmpl.vertices.row(v) = blend(v, p).transpose();
  }
  std::map<std::string, int> bone_by_name;
  for (std::size_t i = 0; i < tmpl.bones.size(); ++i) bone_by_name[tmpl.bones[i].name] = static_cast<int>(i);
  for (std::size_t i = 0; i < tmpl.bones.size(); ++i) {
    auto& bone = tmpl.bones[i];
    const int b = map.body_of_bone[i];
    // A bone's head is its joint with the parent bone: where the parent's body puts it when the
    // bodies differ (that is the eq. 1 continuity), else its own body's map.
    const int parent_body_of_head = bone.parent >= 0 ? map.body_of_bone[bone.parent] : b;
    bone.head = apply(parent_body_of_head, bone.head);
    bone.tail = apply(b, bone.tail);
    if (bone.roll_reference.allFinite()) bone.roll_reference = apply(b, bone.roll_reference);
  }
  for (auto& [name, p] : tmpl.joints) {
    // MakeHuman joint names are "<bone>____head" / "<bone>____tail".
    const auto sep = name.find("____");
    const auto it = bone_by_name.find(sep == std::string::npos ? name : name.substr(0, sep));
    if (it == bone_by_name.end()) continue;
    const auto& bone = tmpl.bones[it->second];
    const bool head = sep != std::string::npos && name.substr(sep + 4) == "head";
    const int b = head && bone.parent >= 0 ? map.body_of_bone[bone.parent] : map.body_of_bone[it->second];
    p = apply(b, p);
  }
}

}  // namespace osimskin::fit
