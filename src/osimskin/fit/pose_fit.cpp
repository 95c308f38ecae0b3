#include "osimskin/fit/pose_fit.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include <Eigen/Dense>

#include "osimskin/fit/internal_markers.hpp"
#include "osimskin/fit/pose_match.hpp"
#include "osimskin/fit/shape_fit.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::fit {

namespace {

// Rigid alignment of the template onto the model's default pose (Kabsch over the joint
// correspondences), so that pose matching starts close and works for models with a fixed root.
RigidTransform align_template(const osim::Model& model, const std::vector<JointCorrespondence>& cs) {
  const auto x = osim::body_transforms(model, osim::default_coordinates(model));
  const std::size_t n = cs.size();
  if (n < 3) return {};
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> a(n), b(n);
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = cs[i].template_point;
    b[i] = x[cs[i].body].apply(cs[i].body_point);
    ca += a[i];
    cb += b[i];
  }
  ca /= static_cast<double>(n);
  cb /= static_cast<double>(n);
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) h += (a[i] - ca) * (b[i] - cb).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  RigidTransform t;
  t.rotation = svd.matrixV() * d * svd.matrixU().transpose();
  // Keep the template upright: only the rotation about the vertical survives (arms and legs
  // of the A-pose would otherwise tilt it). The line through the hips, where both exist, fixes
  // that rotation better than all the joints together.
  const Eigen::Vector3d fwd = t.rotation.col(0);
  double yaw = std::atan2(-fwd.z(), fwd.x());
  int hip_r = -1, hip_l = -1;
  for (std::size_t i = 0; i < n; ++i) {
    if (cs[i].name == "hip_r") hip_r = static_cast<int>(i);
    if (cs[i].name == "hip_l") hip_l = static_cast<int>(i);
  }
  if (hip_r >= 0 && hip_l >= 0) {
    const Eigen::Vector3d lt = a[hip_r] - a[hip_l], lm = b[hip_r] - b[hip_l];
    yaw = std::atan2(lt.x(), lt.z()) - std::atan2(lm.x(), lm.z());
    const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
    t.rotation = r;
    t.translation = 0.5 * (b[hip_r] + b[hip_l]) - r * (0.5 * (a[hip_r] + a[hip_l]));
    return t;
  }
  t.rotation = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
  t.translation = cb - t.rotation * ca;
  return t;
}

void transform_template(body::BodyTemplate& t, const RigidTransform& x) {
  for (Eigen::Index v = 0; v < t.vertices.rows(); ++v)
    t.vertices.row(v) = x.apply(t.vertices.row(v).transpose()).transpose();
  for (auto& b : t.bones) {
    b.head = x.apply(b.head);
    b.tail = x.apply(b.tail);
    if (b.roll_reference.allFinite()) b.roll_reference = x.apply(b.roll_reference);
  }
  for (auto& [n, p] : t.joints) p = x.apply(p);
  for (auto& [n, p] : t.markers) p = x.apply(p);
}

// Re-poses the limb segments of the template that pose matching could not reach (a planar
// model's legs cannot spread as the template's do; arms that a model lacks the freedom for):
// each segment whose distal joint misses the model's by more than 1 cm is turned about its
// proximal joint onto the model's segment direction, carrying everything below it. Returns
// whether anything moved.
bool repose_unreachable_segments(body::BodyTemplate& tmpl, const BodyMap& map, std::vector<JointCorrespondence>& cs,
                                 const osim::Model& model, const Eigen::VectorXd& q, const MatrixX4iR& wb,
                                 const MatrixX4fR& wv) {
  const std::size_t nb = model.bodies.size();
  const auto x = osim::body_transforms(model, q);
  const auto pairs = segment_pairs(model, cs);
  std::vector<int> depth(nb, 0), children(nb, 0);
  for (const auto& j : model.joints) depth[j.child_body] = depth[j.parent_body] + 1;
  auto in_subtree = [&](int b, int root) {
    for (; b > 0; b = model.joints[model.bodies[b].joint].parent_body) {
      if (b == root) return true;
    }
    return false;
  };
  // Segments down a limb (not the root's pairs), and only single chains: one segment leaving
  // the body, so that turning it moves nothing else.
  std::vector<std::pair<int, int>> limb;
  for (const auto& [a, c] : pairs) {
    if (cs[c].body != cs[a].body && in_subtree(cs[c].body, cs[a].body)) {
      limb.emplace_back(a, c);
      ++children[cs[a].body];
    }
  }
  std::erase_if(limb, [&](const auto& l) { return children[cs[l.first].body] != 1; });
  std::sort(limb.begin(), limb.end(),
            [&](const auto& l, const auto& r) { return depth[cs[l.first].body] < depth[cs[r.first].body]; });
  std::vector<RigidTransform> t(nb);
  bool moved = false;
  for (const auto& [a, c] : limb) {
    const int ba = cs[a].body;
    const Eigen::Vector3d pa = t[ba].apply(cs[a].template_point), pc = t[ba].apply(cs[c].template_point);
    const Eigen::Vector3d ma = x[ba].apply(cs[a].body_point), mc = x[cs[c].body].apply(cs[c].body_point);
    if ((pc - mc).norm() < 0.01 || (pc - pa).norm() < 1e-6 || (mc - ma).norm() < 1e-6) continue;
    RigidTransform turn;
    turn.rotation = Eigen::Quaterniond::FromTwoVectors(pc - pa, mc - ma).toRotationMatrix();
    turn.translation = pa - turn.rotation * pa;
    for (std::size_t b = 1; b < nb; ++b) {
      if (in_subtree(static_cast<int>(b), ba)) t[b] = turn * t[b];
    }
    moved = true;
  }
  if (!moved) return false;
  apply_body_maps(
      tmpl, map, [&t](int b, const Eigen::Vector3d& p) { return t[b].apply(p); }, wb, wv);
  update_template_points(cs, tmpl);
  return true;
}

// Per template vertex, the summed skin weight of the bones in `part` (template bone indices).
std::vector<double> part_weight_per_vertex(const body::BodyTemplate& tmpl, const std::vector<int>& part) {
  std::vector<bool> in_part(tmpl.bones.size(), false);
  for (int b : part) in_part[static_cast<std::size_t>(b)] = true;
  std::vector<double> w(static_cast<std::size_t>(tmpl.vertices.rows()), 0.0);
  for (int v = 0; v < tmpl.weights.vertex_count(); ++v) {
    for (int k = tmpl.weights.offsets[v]; k < tmpl.weights.offsets[v + 1]; ++k) {
      if (in_part[static_cast<std::size_t>(tmpl.weights.bones[k])])
        w[static_cast<std::size_t>(v)] += tmpl.weights.weights[k];
    }
  }
  return w;
}

// The template's head and neck bones (role head, face bones by inheritance from theirs).
std::vector<int> head_bones(const body::BodyTemplate& tmpl) {
  std::vector<int> out;
  std::vector<Role> roles(tmpl.bones.size(), Role::none);
  for (std::size_t i = 0; i < tmpl.bones.size(); ++i) {
    roles[i] = template_bone_role(tmpl.bones[i].name).role;
    const int p = tmpl.bones[i].parent;
    if (roles[i] == Role::none && p >= 0) roles[i] = roles[static_cast<std::size_t>(p)];
    if (roles[i] == Role::head) out.push_back(static_cast<int>(i));
  }
  return out;
}

// ---- The pose fit's steps (4-5 of fit.hpp) -----------------------------------------------------

// The feet's bodies and, per side (right, left), the template bones they map to, sorted.
void foot_parts(const osim::Model& model, const BodyMap& map, std::vector<int>& bodies,
                std::array<std::vector<int>, 2>& parts) {
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    const Role r = map.roles[b].role;
    const Side side = map.roles[b].side;
    if ((r == Role::talus || r == Role::calcn || r == Role::toes) && side != Side::middle) {
      bodies.push_back(static_cast<int>(b));
      auto& part = parts[side == Side::right ? 0 : 1];
      part.insert(part.end(), map.bones_of_body[b].begin(), map.bones_of_body[b].end());
    }
  }
  for (auto& part : parts) std::sort(part.begin(), part.end());
}

}  // namespace

FitBones sample_fit_bones(const osim::Model& model, const BodyMap& map, const FitOptions& options,
                          const BoneVertices& meshes) {
  FitBones out;
  if (options.bone_weight <= 0.0) return out;
  std::vector<int> trunk;
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    const Role r = map.roles[b].role;
    if ((r == Role::trunk || r == Role::head) && !map.bones_of_body[b].empty()) trunk.push_back(static_cast<int>(b));
  }
  out.trunk = sample_bone_cloud(meshes, trunk, 400, options.bone_weight);
  if (options.correct_feet) {
    // One bone cloud for both feet: each part takes only the samples under its own skin.
    std::vector<int> feet;
    std::array<std::vector<int>, 2> parts;
    foot_parts(model, map, feet, parts);
    out.feet = sample_bone_cloud(meshes, feet, 400, options.bone_weight);
  }
  if (options.refine_skin) {
    // The hands are left out: the template's hand rests in its own pose (fingers spread), not
    // in the model's. 2000 samples a body: with 400 the thoracic spine's processes and the upper
    // ribs stood out between the samples (gait2392: 86 of the spine's 5434 vertices outside at
    // rest).
    std::vector<int> bodies;
    for (std::size_t b = 1; b < model.bodies.size(); ++b) {
      if (map.roles[b].role != Role::hand) bodies.push_back(static_cast<int>(b));
    }
    out.skin = sample_bone_cloud(meshes, bodies, 2000, 1.0);
  }
  return out;
}

namespace {

// Step 4: the template put where the model stands, upright, and scaled per segment (eq. 1), its
// hip joints moved to the model's width and its trunk stretched to the model's; the template's
// skin weights merged per model body (V x 4). `cs`' template points follow the template.
struct Placement {
  SegmentScaling scaling;
  HipPlacement hip_placement;
  TrunkStretch trunk_stretch;
  MatrixX4iR weight_bodies;
  MatrixX4fR weight_values;
};

Placement place_on_model(const osim::Model& model, const FitOptions& options, const BodyMap& map,
                         body::BodyTemplate& tmpl, std::vector<JointCorrespondence>& cs) {
  Placement out;
  update_template_points(cs, tmpl);
  transform_template(tmpl, align_template(model, cs));
  update_template_points(cs, tmpl);
  merge_weights_per_body(tmpl, map, out.weight_bodies, out.weight_values);
  const Eigen::VectorXd q_default = osim::default_coordinates(model);
  out.scaling = compute_segment_scaling(model, cs, q_default);
  if (options.place_hips && out.scaling.origin.size() > 1) {
    // The hip joints to the model's width before the pelvis is scaled (hip_joints.hpp); the
    // root's scale along y is the median limb scale.
    int root = 0;
    for (std::size_t b = 1; b < model.bodies.size() && root == 0; ++b) {
      if (model.joints[model.bodies[b].joint].parent_body == 0) root = static_cast<int>(b);
    }
    out.hip_placement =
        place_hip_joints(tmpl, cs, model, q_default, out.scaling.scale3[static_cast<std::size_t>(root)].y());
    if (out.hip_placement.applied) {
      update_template_points(cs, tmpl);
      out.scaling = compute_segment_scaling(model, cs, q_default);
    }
  }
  apply_segment_scaling(tmpl, map, out.scaling, out.weight_bodies, out.weight_values);
  update_template_points(cs, tmpl);
  out.trunk_stretch = stretch_trunk_to_model(tmpl, map, cs, model, q_default);
  update_template_points(cs, tmpl);
  return out;
}

// Step 5's targets and what it carries from round to round: the joint centres [0, joints), the
// skin markers [joints, joints + markers) at their points on the skin (the virtual markers),
// then the bone samples' hinge targets, remade each round.
class PoseMatch {
 public:
  PoseMatch(const osim::Model& model, const FitOptions& options, const std::vector<JointCorrespondence>& cs,
            const std::vector<std::string>& internal, const BoneCloud& bones)
      : model_(model), internal_(internal), bones_(bones) {
    for (const auto& c : cs) {
      // Lumbar, neck and toe joints are placed differently in every model and template: they
      // steer the pose only lightly.
      const bool soft = c.name.rfind("lumbar", 0) == 0 || c.name.rfind("neck", 0) == 0 || c.name.rfind("mtp", 0) == 0;
      targets_.push_back({c.body, c.body_point, c.template_point, options.joint_weight * (soft ? 0.1 : 1.0)});
    }
    joints_ = targets_.size();
    // Joint-centre and other internal markers stay out: they are not on the skin
    // (internal_markers.hpp).
    for (std::size_t i = 0; i < model.markers.size(); ++i) {
      const auto& mk = model.markers[i];
      markers_.push_back(
          {mk.body, mk.location, Eigen::Vector3d::Zero(), internal[i].empty() ? options.marker_weight : 0.0});
      virtual_markers_.emplace_back(mk.name, Eigen::Vector3d::Zero());
    }
  }

  // The joint centres' targets moved with the template's points.
  void update_joint_centres(const std::vector<JointCorrespondence>& cs) {
    for (std::size_t i = 0; i < joints_; ++i) targets_[i].target = cs[i].template_point;
  }

  // The joint centres alone, with the pull to the default pose.
  Eigen::VectorXd joint_centres(const Eigen::VectorXd& q, const Eigen::VectorXd& q_default, double prior_weight) const {
    return match_pose(model_, targets_, q, &q_default, prior_weight);
  }

  // The markers carried onto the skin at their closest points, and the pose solved again with
  // the joint centres, the markers and the bones' hinge targets (bone_containment.hpp);
  // repeated, an iterative-closest-point fit of the markers to the skin, which also orients
  // what the joints leave free (a trunk with only a lumbar joint). Up to max_rounds rounds.
  Eigen::VectorXd markers_and_bones(const body::BodyTemplate& tmpl, Eigen::VectorXd q, int max_rounds) {
    const SkinProximity skin(tmpl.vertices, tmpl.triangles);
    const int rounds = model_.markers.empty() && bones_.empty() ? 0 : max_rounds;
    std::vector<osim::PointTarget> all;
    for (int round = 0; round < rounds; ++round) {
      const auto x = osim::body_transforms(model_, q);
      double moved = 0.0;
      for (std::size_t i = 0; i < model_.markers.size(); ++i) {
        const auto& mk = model_.markers[i];
        if (!internal_[i].empty()) continue;
        const Eigen::Vector3d p = skin.closest_point(x[mk.body].apply(mk.location)).point;
        moved = std::max(moved, (p - virtual_markers_[i].second).norm());
        virtual_markers_[i].second = p;
        markers_[i].target = p;
      }
      all = targets_;
      all.insert(all.end(), markers_.begin(), markers_.end());
      for (const auto& t : bone_targets(bones_, skin, x)) {
        all.push_back({bones_.body[t.sample], bones_.local[t.sample], t.target, bones_.weight[t.sample]});
      }
      const Eigen::VectorXd before = q;
      q = match_pose(model_, all, q);
      if (moved < 1e-4 && (q - before).norm() < 1e-4) break;
    }
    return q;
  }

  std::vector<std::pair<std::string, Eigen::Vector3d>>& virtual_markers() { return virtual_markers_; }

 private:
  const osim::Model& model_;
  const std::vector<std::string>& internal_;
  const BoneCloud& bones_;
  std::vector<osim::PointTarget> targets_;  // the joint centres
  std::size_t joints_ = 0;
  std::vector<osim::PointTarget> markers_;  // one per model marker (weight 0 for internal ones)
  std::vector<std::pair<std::string, Eigen::Vector3d>> virtual_markers_;
};

// The model's skin markers (not internal ones) in ground at x.
std::vector<Eigen::Vector3d> skin_marker_points(const osim::Model& model, const std::vector<std::string>& internal,
                                                const std::vector<RigidTransform>& x) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < model.markers.size(); ++i) {
    const auto& mk = model.markers[i];
    if (internal[i].empty()) out.push_back(x[mk.body].apply(mk.location));
  }
  return out;
}

// A part of the template (template bone indices) moved as one against the model's bones under
// it and the markers on it at q (fit_part_to_bones), blended into the rest by the part's skin
// weight. move_rig: the part's bones and joints move with its skin (the head, whose neck joints
// are soft); else only the skin moves about them (the feet: the ankle is a hard
// correspondence). nullopt (nothing moved) when the part is empty or has no root.
std::optional<PartCorrection> correct_part(const osim::Model& model, const std::vector<std::string>& internal,
                                           body::BodyTemplate& tmpl, const std::vector<int>& part,
                                           const BoneCloud& cloud, const Eigen::VectorXd& q, bool move_rig) {
  if (part.empty()) return std::nullopt;
  std::vector<bool> in_part(tmpl.bones.size(), false);
  for (int b : part) in_part[static_cast<std::size_t>(b)] = true;
  const std::vector<double> w = part_weight_per_vertex(tmpl, part);
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  int roots = 0;
  for (int b : part) {
    const int p = tmpl.bones[static_cast<std::size_t>(b)].parent;
    if (p >= 0 && !in_part[static_cast<std::size_t>(p)]) {
      pivot += tmpl.bones[static_cast<std::size_t>(b)].head;
      ++roots;
    }
  }
  if (roots == 0) return std::nullopt;
  pivot /= roots;
  const auto x = osim::body_transforms(model, q);
  const PartCorrection c =
      fit_part_to_bones(tmpl.vertices, tmpl.triangles, w, pivot, cloud, x, skin_marker_points(model, internal, x));
  for (Eigen::Index v = 0; v < tmpl.vertices.rows(); ++v) {
    const double wv = w[static_cast<std::size_t>(v)];
    if (wv <= 0.0) continue;
    const Eigen::Vector3d p = tmpl.vertices.row(v).transpose();
    tmpl.vertices.row(v) = (p + wv * (c.apply(p) - p)).transpose();
  }
  if (!move_rig) return c;
  std::map<std::string, int> bone_by_name;
  for (std::size_t i = 0; i < tmpl.bones.size(); ++i) bone_by_name[tmpl.bones[i].name] = static_cast<int>(i);
  for (int b : part) {
    auto& bone = tmpl.bones[static_cast<std::size_t>(b)];
    bone.head = c.apply(bone.head);
    bone.tail = c.apply(bone.tail);
    if (bone.roll_reference.allFinite()) bone.roll_reference = c.apply(bone.roll_reference);
  }
  for (auto& [name, p] : tmpl.joints) {
    const auto it = bone_by_name.find(name.substr(0, name.find("____")));
    if (it != bone_by_name.end() && in_part[static_cast<std::size_t>(it->second)]) p = c.apply(p);
  }
  return c;
}

// Step 5, last: the skin itself moved smoothly onto the markers and over the bones at q
// (skin_refinement.hpp).
SkinRefinementOutcome refine_fitted_skin(const osim::Model& model, const FitOptions& options, const BodyMap& map,
                                         const std::vector<std::string>& internal, BoneCloud all,
                                         body::BodyTemplate& tmpl, const Eigen::VectorXd& q) {
  SkinRefinementOutcome out;
  const auto x = osim::body_transforms(model, q);
  // Nor the skull and jaw: the head's part was fitted to them as a whole, and the face's thin,
  // touching features (lips, eyelids) fold into each other under a displacement that differs
  // across them.
  {
    const std::vector<double> head_weight = part_weight_per_vertex(tmpl, head_bones(tmpl));
    const SkinProximity near(tmpl.vertices, tmpl.triangles);
    BoneCloud kept;
    for (std::size_t i = 0; i < all.body.size(); ++i) {
      // Only the trunk's and the head's bones lie under the head's skin (the neck).
      const Role role = map.roles[static_cast<std::size_t>(all.body[i])].role;
      if (role == Role::trunk || role == Role::head || role == Role::none) {
        const int v = near.nearest_vertex(x[static_cast<std::size_t>(all.body[i])].apply(all.local[i]));
        if (v >= 0 && head_weight[static_cast<std::size_t>(v)] > 0.5) continue;
      }
      kept.body.push_back(all.body[i]);
      kept.local.push_back(all.local[i]);
      kept.margin.push_back(all.margin[i]);
      kept.weight.push_back(all.weight[i]);
    }
    all = std::move(kept);
  }
  // The digits' groups, for the untangling: both hands one group, each foot one (its toes
  // touch at rest, and the foot's skin was fitted to its bones).
  SkinRefinementOptions refinement = options.skin_refinement;
  {
    std::vector<int> vertex_group(static_cast<std::size_t>(tmpl.vertices.rows()), -1);
    for (std::size_t b = 1; b < model.bodies.size(); ++b) {
      const Role r = map.roles[b].role;
      if (r != Role::hand && r != Role::toes && r != Role::calcn && r != Role::talus) continue;
      const int group = r == Role::hand ? 0 : (map.roles[b].side == Side::left ? 2 : 1);
      const std::vector<double> w = part_weight_per_vertex(tmpl, map.bones_of_body[b]);
      for (std::size_t v = 0; v < w.size(); ++v) {
        if (w[v] > 0.5) vertex_group[v] = group;
      }
    }
    refinement.triangle_digits.assign(static_cast<std::size_t>(tmpl.triangles.rows()), -1);
    for (Eigen::Index f = 0; f < tmpl.triangles.rows(); ++f) {
      const int g = vertex_group[static_cast<std::size_t>(tmpl.triangles(f, 0))];
      if (g >= 0 && g == vertex_group[static_cast<std::size_t>(tmpl.triangles(f, 1))] &&
          g == vertex_group[static_cast<std::size_t>(tmpl.triangles(f, 2))]) {
        refinement.triangle_digits[static_cast<std::size_t>(f)] = g;
      }
    }
  }
  const std::vector<Eigen::Vector3d> marker_points = skin_marker_points(model, internal, x);
  // Held out: the skin refined without every k-th marker, and where those markers end up.
  if (options.holdout_folds > 1 && marker_points.size() >= static_cast<std::size_t>(options.holdout_folds)) {
    double sum2 = 0.0, lo = 1e300, hi = -1e300;
    for (int k = 0; k < options.holdout_folds; ++k) {
      std::vector<Eigen::Vector3d> train, test;
      for (std::size_t i = 0; i < marker_points.size(); ++i) {
        (static_cast<int>(i % static_cast<std::size_t>(options.holdout_folds)) == k ? test : train)
            .push_back(marker_points[i]);
      }
      MatrixX3dR v = tmpl.vertices;
      refine_skin(v, tmpl.triangles, train, all, x, refinement);
      const SkinProximity skin(v, tmpl.triangles);
      for (const auto& p : test) {
        const double sd = skin.signed_surface_distance(p);
        sum2 += sd * sd;
        lo = std::min(lo, sd);
        hi = std::max(hi, sd);
      }
    }
    out.holdout_folds = options.holdout_folds;
    out.holdout = std::array<double, 3>{std::sqrt(sum2 / static_cast<double>(marker_points.size())), lo, hi};
  }
  const auto t_refine = std::chrono::steady_clock::now();
  out.result = refine_skin(tmpl.vertices, tmpl.triangles, marker_points, all, x, refinement);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_refine).count();
  out.bone_samples = all.body.size();
  return out;
}

}  // namespace

// Steps 4-5 for a template of a given shape: placement and scaling, pose matching, the head's
// and feet's corrections, the skin refinement, and the fitted body. `result` comes with the
// body map and correspondences set; its scaling, placements, markers, body and template are set.
PoseFitOutcome pose_fit(const osim::Model& model, const FitOptions& options, const FitBones& bones,
                        body::BodyTemplate tmpl, FitResult& result) {
  PoseFitOutcome out;
  auto& cs = result.correspondences;
  const Placement placed = place_on_model(model, options, result.map, tmpl, cs);
  result.scaling = placed.scaling;
  result.hip_placement = placed.hip_placement;
  result.trunk_stretch = placed.trunk_stretch;

  // 5. Pose matching: joint centres first (segments the model cannot reach turned onto its
  // own), then with the markers carried onto the skin and the trunk's bones under it.
  result.internal_markers = internal_marker_reasons(model);
  PoseMatch match(model, options, cs, result.internal_markers, bones.trunk);
  const Eigen::VectorXd q_default = osim::default_coordinates(model);
  Eigen::VectorXd q = match.joint_centres(q_default, q_default, options.pose_prior_weight);
  for (int round = 0; round < 3; ++round) {
    if (!repose_unreachable_segments(tmpl, result.map, cs, model, q, placed.weight_bodies, placed.weight_values)) break;
    out.reposed = true;
    match.update_joint_centres(cs);
    q = match.joint_centres(q, q_default, options.pose_prior_weight);
  }
  q = match.markers_and_bones(tmpl, q, 6);
  // The template's head and neck against the skull and jaw: the template carries its head
  // differently on the trunk than each model does (forward, lower, bigger), which no pose of
  // the model's joints can make up for where the head rides on the trunk's body.
  if (!bones.trunk.empty() && options.correct_head) {
    out.head = correct_part(model, result.internal_markers, tmpl, head_bones(tmpl), bones.trunk, q, true);
    if (out.head) {
      update_template_points(cs, tmpl);
      match.update_joint_centres(cs);
      q = match.markers_and_bones(tmpl, q, 3);
    }
  }
  // Each foot against its bones (calcaneus, talus, toes) and the markers on it: the template's
  // foot is placed on the ankle and the soft toe joint only, and its heel and toes missed the
  // model's by 2-3 cm. One pose match after both.
  if (options.bone_weight > 0.0 && options.correct_feet) {
    out.feet_tried = true;
    std::vector<int> feet;
    std::array<std::vector<int>, 2> parts;
    foot_parts(model, result.map, feet, parts);
    bool moved = false;
    for (std::size_t k = 0; k < 2 && !bones.feet.empty(); ++k) {
      out.feet[k] = correct_part(model, result.internal_markers, tmpl, parts[k], bones.feet, q, false);
      moved = moved || out.feet[k].has_value();
    }
    if (moved) q = match.markers_and_bones(tmpl, q, 3);
  }
  if (options.refine_skin && (!model.markers.empty() || options.bone_weight > 0.0)) {
    out.refinement = refine_fitted_skin(model, options, result.map, result.internal_markers, bones.skin, tmpl, q);
  }

  // The virtual markers on the final skin, and the fitted body.
  const SkinProximity skin(tmpl.vertices, tmpl.triangles);
  const auto x0 = osim::body_transforms(model, q);
  result.virtual_markers = std::move(match.virtual_markers());
  for (std::size_t i = 0; i < model.markers.size(); ++i) {
    if (!result.internal_markers[i].empty()) continue;
    const auto& mk = model.markers[i];
    result.virtual_markers[i].second = skin.closest_point(x0[mk.body].apply(mk.location)).point;
  }
  FittedBody& fb = result.body;
  fb.template_name = tmpl.name;
  fb.model_name = model.name;
  fb.body_names.clear();
  for (const auto& b : model.bodies) fb.body_names.push_back(b.name);
  fb.rest_vertices = tmpl.vertices;
  fb.triangles = tmpl.triangles;
  fb.weight_bodies = placed.weight_bodies;
  fb.weight_values = placed.weight_values;
  fb.q0 = q;
  fb.bind = x0;
  result.fitted_template = std::move(tmpl);
  return out;
}

}  // namespace osimskin::fit
