#include "osimskin/fit/fit.hpp"
#include "osimskin/fit_sources_hash.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "osimskin/body/bash_template.hpp"
#include "osimskin/body/makehuman.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/fit/bone_containment.hpp"
#include "osimskin/fit/internal_markers.hpp"
#include "osimskin/fit/surface_distance.hpp"
#include "osimskin/fit/hip_joints.hpp"
#include "osimskin/fit/skin_refinement.hpp"
#include "osimskin/fit/trunk_height.hpp"
#include "osimskin/io/geometry_lookup.hpp"
#include "osimskin/io/mesh.hpp"
#include "osimskin/osim/jacobian.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::fit {

namespace {

using nlohmann::json;

std::filesystem::path makehuman_dir(const FitOptions& o) { return o.data_dir / "makehuman" / "makehuman" / "data"; }
std::filesystem::path bash_dir(const FitOptions& o) { return o.data_dir / "bash-model" / "data" / "baselineModel"; }

// ---- Pose matching: weighted least squares of point targets ----------------------------------

struct PointTarget {
  std::string name;
  int body = 0;
  Eigen::Vector3d in_body = Eigen::Vector3d::Zero();
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // ground
  double weight = 1.0;
};

// Damped Gauss-Newton (Levenberg-Marquardt) over the free coordinates: locked coordinates held,
// coupled ones following their couplers (folded into the Jacobian), clamped ones kept in range.
// The fit's pose matching; the same objective as OpenSim's IK with markers at fixed targets.
Eigen::VectorXd solve_pose(const osim::Model& model, const std::vector<PointTarget>& targets, Eigen::VectorXd q,
                           const Eigen::VectorXd* prior = nullptr, double prior_weight = 0.0) {
  const std::size_t dof = model.dof();
  std::vector<int> column_of(dof, -1);
  std::vector<int> free;
  for (std::size_t c = 0; c < dof; ++c) {
    const auto& coord = model.coordinates[c];
    if (coord.locked || coord.coupler >= 0) continue;
    column_of[c] = static_cast<int>(free.size());
    free.push_back(static_cast<int>(c));
  }
  const auto n = static_cast<Eigen::Index>(free.size());
  // The prior's rows: the free rotational coordinates below the root joint.
  std::vector<Eigen::Index> prior_cols;
  if (prior != nullptr && prior_weight > 0.0) {
    for (Eigen::Index k = 0; k < n; ++k) {
      const auto& coord = model.coordinates[static_cast<std::size_t>(free[k])];
      if (coord.angular && model.joints[coord.joint].parent_body != 0) prior_cols.push_back(k);
    }
  }
  const double prior_sqrt = std::sqrt(prior_weight);
  const auto m_points = static_cast<Eigen::Index>(3 * targets.size());
  const auto m = m_points + static_cast<Eigen::Index>(prior_cols.size());
  osim::JacobianWorkspace ws(model);
  Eigen::MatrixXd jac(m, n), jb(3, n);
  Eigen::VectorXd r(m);
  auto clamp = [&](Eigen::VectorXd& v) {
    for (int c : free) {
      const auto& coord = model.coordinates[c];
      if (coord.clamped) v[c] = std::clamp(v[c], coord.range_min, coord.range_max);
    }
    osim::apply_couplers(model, v);
  };
  auto residuals = [&](const Eigen::VectorXd& v, Eigen::VectorXd& out) {
    const auto x = osim::body_transforms(model, v);
    for (std::size_t t = 0; t < targets.size(); ++t) {
      const auto& pt = targets[t];
      out.segment<3>(static_cast<Eigen::Index>(3 * t)) = std::sqrt(pt.weight) * (x[pt.body].apply(pt.in_body) - pt.target);
    }
    for (std::size_t i = 0; i < prior_cols.size(); ++i) {
      const int c = free[static_cast<std::size_t>(prior_cols[i])];
      out[m_points + static_cast<Eigen::Index>(i)] = prior_sqrt * (v[c] - (*prior)[c]);
    }
    return out.squaredNorm();
  };
  clamp(q);
  double cost = residuals(q, r);
  double lambda = 1e-3;
  for (int iter = 0; iter < 200; ++iter) {
    ws.update(q.data());
    const auto x = ws.body_transforms();
    for (std::size_t t = 0; t < targets.size(); ++t) {
      const auto& pt = targets[t];
      osim::point_jacobian(ws, pt.body, x[pt.body].apply(pt.in_body), column_of, jb);
      jac.middleRows<3>(static_cast<Eigen::Index>(3 * t)) = std::sqrt(pt.weight) * jb;
    }
    for (std::size_t i = 0; i < prior_cols.size(); ++i) {
      jac.row(m_points + static_cast<Eigen::Index>(i)).setZero();
      jac(m_points + static_cast<Eigen::Index>(i), prior_cols[i]) = prior_sqrt;
    }
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd g = jac.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() += lambda * (jtj.diagonal().array() + 1e-9).matrix();
      Eigen::VectorXd step = a.ldlt().solve(-g);
      // No step turns a joint by more than 0.3 rad (or moves one by more than 0.1 m): the pose
      // moves continuously from where it starts, so that what the targets leave almost free (a
      // straight leg's roll about itself) stays near its start instead of jumping to a far,
      // mirrored minimum (the leg turned half a turn, the knee bent backwards).
      double over = 1.0;
      for (Eigen::Index k = 0; k < n; ++k) {
        const bool translation = !model.coordinates[static_cast<std::size_t>(free[k])].angular;
        over = std::max(over, std::abs(step[k]) / (translation ? 0.1 : 0.3));
      }
      step /= over;
      Eigen::VectorXd trial = q;
      for (Eigen::Index k = 0; k < n; ++k) trial[free[k]] += step[k];
      clamp(trial);
      Eigen::VectorXd rt(m);
      const double ct = residuals(trial, rt);
      if (ct < cost) {
        const double gain = cost - ct;
        q = trial;
        r = rt;
        cost = ct;
        lambda = std::max(lambda * 0.3, 1e-9);
        improved = true;
        if (gain < 1e-14 * std::max(1.0, cost)) return q;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return q;
}

// ---- Shape fit -------------------------------------------------------------------------------

// Segment-length pairs between correspondences (the same pairs as the scaling uses).
std::vector<std::pair<int, int>> segment_pairs(const osim::Model& model, const std::vector<JointCorrespondence>& cs) {
  std::vector<int> entry(model.bodies.size(), -1);
  for (std::size_t i = 0; i < cs.size(); ++i) entry[cs[i].body] = static_cast<int>(i);
  std::vector<std::pair<int, int>> pairs;
  std::vector<int> roots;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    int a = -1;
    for (int b = model.joints[model.bodies[cs[i].body].joint].parent_body; b > 0 && a < 0;
         b = model.joints[model.bodies[b].joint].parent_body) {
      a = entry[b];
    }
    if (a >= 0) {
      pairs.emplace_back(a, static_cast<int>(i));
    } else {
      roots.push_back(static_cast<int>(i));
    }
  }
  for (std::size_t i = 0; i < roots.size(); ++i) {
    for (std::size_t k = i + 1; k < roots.size(); ++k) pairs.emplace_back(roots[i], roots[k]);
  }
  return pairs;
}

struct ShapeFitOutcome {
  body::ShapeParameters shape;
  double rms_before = 0.0, rms_after = 0.0;  // segment-length residual before the mass step, m
  double mass_template = 0.0;
  std::vector<std::string> fitted;
};

// Least squares of segment lengths over height, proportions, gender and the segment-length
// measure targets (Gauss-Newton on the exact linearisation of the shape space, re-linearised),
// then the weight slider so that the body's mass (volume x 1000 kg/m^3, the density of the
// human body to within 5%) matches the model's.
ShapeFitOutcome fit_shape(const body::MakeHumanAssets& assets, const osim::Model& model,
                          std::vector<JointCorrespondence>& cs, std::optional<double> fixed_gender = std::nullopt) {
  ShapeFitOutcome out;
  const auto names = body::shape_parameter_names(assets);
  const std::vector<std::string> chosen = {"height", "proportions", "gender", "upperleg-height", "lowerleg-height",
                                           "upperarm-length", "lowerarm-length", "neck-height", "napetowaist-dist",
                                           "waisttohip-dist", "shoulder-dist", "hips-circ"};
  std::vector<int> param;
  for (const auto& c : chosen) {
    const auto it = std::find(names.begin(), names.end(), c);
    if (it != names.end()) param.push_back(static_cast<int>(it - names.begin()));
  }
  if (fixed_gender) {
    param.erase(std::remove_if(param.begin(), param.end(), [&](int q) { return names[q] == "gender"; }), param.end());
  }
  for (int p : param) out.fitted.push_back(names[p]);
  const Eigen::VectorXd lo = body::shape_parameter_lower_bounds(assets), hi = body::shape_parameter_upper_bounds(assets);
  // Model segment lengths at the default pose: the scaling's pairs, plus the trunk's height from
  // the hips' midpoint to the shoulders' and the shoulders' width where the model has them. The lumbar joint is placed
  // differently in every model and template, so the pairs through it say little of how tall
  // the trunk is; without the hip-to-shoulder pair a trunk too short for the model's shoulders
  // is made up for by pose matching with a pelvis tilted 30 degrees (the Hamner and Rajagopal
  // models).
  const auto x = osim::body_transforms(model, osim::default_coordinates(model));
  std::vector<std::pair<std::vector<int>, std::vector<int>>> pairs;
  for (const auto& [a, b] : segment_pairs(model, cs)) pairs.push_back({{a}, {b}});
  {
    std::vector<int> hips, shoulders;
    for (std::size_t i = 0; i < cs.size(); ++i) {
      if (cs[i].name.rfind("hip_", 0) == 0) hips.push_back(static_cast<int>(i));
      if (cs[i].name.rfind("shoulder_", 0) == 0) shoulders.push_back(static_cast<int>(i));
    }
    if (hips.size() == 2 && shoulders.size() == 2) pairs.push_back({hips, shoulders});
    // The shoulders' width: both hang on the trunk, so no scaling pair joins them.
    if (shoulders.size() == 2) pairs.push_back({{shoulders[0]}, {shoulders[1]}});
  }
  if (pairs.empty()) return out;
  auto model_point = [&](const std::vector<int>& group) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (int i : group) s += x[cs[i].body].apply(cs[i].body_point);
    return Eigen::Vector3d(s / static_cast<double>(group.size()));
  };
  std::vector<double> model_len;
  for (const auto& [a, b] : pairs) model_len.push_back((model_point(a) - model_point(b)).norm());
  std::vector<std::vector<int>> joint_ids(cs.size());
  body::ShapeParameters shape;
  if (fixed_gender) shape.gender = *fixed_gender;
  const body::BodyTemplate t0 = body::instantiate(assets, shape);
  for (std::size_t i = 0; i < cs.size(); ++i) {
    for (int bone : cs[i].template_bones) {
      const int j = assets.joint_index(t0.bones[bone].name + "____head");
      if (j >= 0) joint_ids[i].push_back(j);
    }
  }
  Eigen::VectorXd p = body::shape_parameter_vector(assets, shape);
  const Eigen::VectorXd p_default = p;
  // A group's template point is the mean of its correspondences' points, each the mean of its
  // joints; its derivative by each shape parameter likewise.
  auto point = [&](const io::MatrixX3dR& joints, const std::vector<int>& group) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (int i : group) {
      Eigen::Vector3d si = Eigen::Vector3d::Zero();
      for (int j : joint_ids[i]) si += joints.row(j).transpose();
      s += si / static_cast<double>(std::max<std::size_t>(1, joint_ids[i].size()));
    }
    return Eigen::Vector3d(s / static_cast<double>(group.size()));
  };
  auto derivative = [&](const Eigen::MatrixXd& d_joints, const std::vector<int>& group, int parameter) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (int i : group) {
      Eigen::Vector3d si = Eigen::Vector3d::Zero();
      for (int j : joint_ids[i]) si += d_joints.block<3, 1>(3 * j, parameter);
      s += si / static_cast<double>(std::max<std::size_t>(1, joint_ids[i].size()));
    }
    return Eigen::Vector3d(s / static_cast<double>(group.size()));
  };
  auto rms = [&](const io::MatrixX3dR& joints) {
    double sum = 0.0;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const double d = (point(joints, pairs[k].first) - point(joints, pairs[k].second)).norm() - model_len[k];
      sum += d * d;
    }
    return std::sqrt(sum / static_cast<double>(pairs.size()));
  };
  auto true_rms = [&](const Eigen::VectorXd& params) {
    const body::BodyTemplate t = body::instantiate(assets, body::shape_parameters_from_vector(assets, params));
    io::MatrixX3dR joints(static_cast<Eigen::Index>(t.joints.size()), 3);
    for (std::size_t j = 0; j < t.joints.size(); ++j) joints.row(static_cast<Eigen::Index>(j)) = t.joints[j].second.transpose();
    return rms(joints);
  };
  const double regularisation = 0.02;  // m of segment length per unit of slider away from the default
  for (int outer = 0; outer < 4; ++outer) {
    const auto lin = body::linearize_shape(assets, body::shape_parameters_from_vector(assets, p));
    if (outer == 0) out.rms_before = rms(lin.joints);
    const auto np = static_cast<Eigen::Index>(param.size());
    Eigen::MatrixXd jac(static_cast<Eigen::Index>(pairs.size()) + np, np);
    Eigen::VectorXd res(static_cast<Eigen::Index>(pairs.size()) + np);
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const Eigen::Vector3d pa = point(lin.joints, pairs[k].first), pb = point(lin.joints, pairs[k].second);
      const Eigen::Vector3d d = pa - pb;
      const double len = d.norm();
      res[static_cast<Eigen::Index>(k)] = len - model_len[k];
      const Eigen::Vector3d u = len > 1e-12 ? Eigen::Vector3d(d / len) : Eigen::Vector3d::Zero();
      for (Eigen::Index c = 0; c < np; ++c) {
        jac(static_cast<Eigen::Index>(k), c) =
            u.dot(derivative(lin.d_joints, pairs[k].first, param[c]) - derivative(lin.d_joints, pairs[k].second, param[c]));
      }
    }
    for (Eigen::Index c = 0; c < np; ++c) {
      jac.row(static_cast<Eigen::Index>(pairs.size()) + c).setZero();
      jac(static_cast<Eigen::Index>(pairs.size()) + c, c) = regularisation;
      res[static_cast<Eigen::Index>(pairs.size()) + c] = regularisation * (p[param[c]] - p_default[param[c]]);
    }
    const Eigen::VectorXd step = jac.colPivHouseholderQr().solve(-res);
    // Backtracking on the true residual: the shape space is only piecewise linear (kinks at
    // the sliders' mid points), so a full step can cross a kink and overshoot.
    const double current = true_rms(p);
    bool improved = false;
    for (double alpha = 1.0; alpha > 0.05 && !improved; alpha *= 0.5) {
      Eigen::VectorXd trial = p;
      for (Eigen::Index c = 0; c < np; ++c) trial[param[c]] = std::clamp(p[param[c]] + alpha * step[c], lo[param[c]], hi[param[c]]);
      if (true_rms(trial) < current) {
        p = trial;
        improved = true;
      }
    }
    if (!improved) break;
  }
  out.rms_after = true_rms(p);
  shape = body::shape_parameters_from_vector(assets, p);
  // Mass: the weight slider, by secant on volume.
  const double mass = model.total_mass();
  constexpr double density = 1000.0;
  auto mass_at = [&](double w) {
    body::ShapeParameters s = shape;
    s.weight = w;
    return body::mesh_volume(body::instantiate(assets, s)) * density;
  };
  if (mass > 20.0 && mass < 250.0) {
    double w0 = 0.3, w1 = 0.7;
    double m0 = mass_at(w0) - mass, m1 = mass_at(w1) - mass;
    for (int k = 0; k < 6 && std::abs(m1) > 0.2 && std::abs(m1 - m0) > 1e-9; ++k) {
      const double w2 = std::clamp(w1 - m1 * (w1 - w0) / (m1 - m0), 0.0, 1.0);
      w0 = w1;
      m0 = m1;
      w1 = w2;
      m1 = mass_at(w1) - mass;
      if (w1 <= 0.0 || w1 >= 1.0) break;
    }
    shape.weight = w1;
    out.fitted.push_back("weight");
  }
  out.shape = shape;
  return out;
}

json shape_json(const body::ShapeParameters& s) {
  json j{{"gender", s.gender}, {"age", s.age}, {"muscle", s.muscle}, {"weight", s.weight}, {"height", s.height},
         {"proportions", s.proportions}, {"african", s.african}, {"asian", s.asian}, {"caucasian", s.caucasian}};
  json m = json::object();
  for (const auto& [k, v] : s.measures) m[k] = v;
  j["measures"] = m;
  return j;
}

// The height of the model's skeleton: the vertical extent of its bone meshes at q.
std::optional<double> skeleton_height(const osim::Model& model, const Eigen::VectorXd& q, const std::filesystem::path& data_dir) {
  const auto x = osim::body_transforms(model, q);
  double lo = 1e300, hi = -1e300;
  bool any = false;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    for (const auto& g : model.bodies[b].geometry) {
      if (!g.visible) continue;  // hidden geometry (a phantom scapula block) is no bone
      const auto file = io::find_geometry_file(g.mesh_file, model.file.parent_path(), {}, data_dir);
      if (!file) continue;
      try {
        const auto mesh = io::read_mesh(*file);
        for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
          const Eigen::Vector3d local = mesh.vertices.row(v).transpose().cwiseProduct(g.scale_factors);
          const double y = x[b].apply(g.offset.apply(local)).y();
          lo = std::min(lo, y);
          hi = std::max(hi, y);
          any = true;
        }
      } catch (const InputError&) {
        // A broken bone mesh does not stop the fit; it is missing from this measure.
      }
    }
  }
  if (!any) return std::nullopt;
  return hi - lo;
}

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
  for (Eigen::Index v = 0; v < t.vertices.rows(); ++v) t.vertices.row(v) = x.apply(t.vertices.row(v).transpose()).transpose();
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
  std::sort(limb.begin(), limb.end(), [&](const auto& l, const auto& r) { return depth[cs[l.first].body] < depth[cs[r.first].body]; });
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
  apply_body_maps(tmpl, map, [&t](int b, const Eigen::Vector3d& p) { return t[b].apply(p); }, wb, wv);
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
      if (in_part[static_cast<std::size_t>(tmpl.weights.bones[k])]) w[static_cast<std::size_t>(v)] += tmpl.weights.weights[k];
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

// Steps 4-5 for a template of a given shape: alignment, per-segment scaling, pose matching and
// the report. `result` comes with the body map and correspondences set.
void pose_fit(const osim::Model& model, const FitOptions& options, body::BodyTemplate tmpl, const json& shape_report,
              FitResult& result, std::chrono::steady_clock::time_point t_start) {
  json report;
  update_template_points(result.correspondences, tmpl);
  // Put the template where the model stands, upright.
  transform_template(tmpl, align_template(model, result.correspondences));
  update_template_points(result.correspondences, tmpl);

  // 4. Per-segment scaling, eq. 1.
  MatrixX4iR wb;
  MatrixX4fR wv;
  merge_weights_per_body(tmpl, result.map, wb, wv);
  const Eigen::VectorXd q_default = osim::default_coordinates(model);
  result.scaling = compute_segment_scaling(model, result.correspondences, q_default);
  if (options.place_hips && result.scaling.origin.size() > 1) {
    // The hip joints to the model's width before the pelvis is scaled (hip_joints.hpp); the
    // root's scale along y is the median limb scale.
    int root = 0;
    for (std::size_t b = 1; b < model.bodies.size() && root == 0; ++b) {
      if (model.joints[model.bodies[b].joint].parent_body == 0) root = static_cast<int>(b);
    }
    result.hip_placement =
        place_hip_joints(tmpl, result.correspondences, model, q_default, result.scaling.scale3[static_cast<std::size_t>(root)].y());
    if (result.hip_placement.applied) {
      update_template_points(result.correspondences, tmpl);
      result.scaling = compute_segment_scaling(model, result.correspondences, q_default);
    }
  }
  apply_segment_scaling(tmpl, result.map, result.scaling, wb, wv);
  update_template_points(result.correspondences, tmpl);
  result.trunk_stretch = stretch_trunk_to_model(tmpl, result.map, result.correspondences, model, q_default);
  update_template_points(result.correspondences, tmpl);

  // 5. Pose matching: joint centres first, then with the markers carried onto the skin.
  std::vector<PointTarget> targets;
  for (const auto& c : result.correspondences) {
    // Lumbar, neck and toe joints are placed differently in every model and template: they
    // steer the pose only lightly.
    const bool soft = c.name.rfind("lumbar", 0) == 0 || c.name.rfind("neck", 0) == 0 || c.name.rfind("mtp", 0) == 0;
    targets.push_back({c.name, c.body, c.body_point, c.template_point, options.joint_weight * (soft ? 0.1 : 1.0)});
  }
  Eigen::VectorXd q1 = solve_pose(model, targets, q_default, &q_default, options.pose_prior_weight);
  bool reposed = false;
  for (int round = 0; round < 3; ++round) {
    if (!repose_unreachable_segments(tmpl, result.map, result.correspondences, model, q1, wb, wv)) break;
    reposed = true;
    for (std::size_t i = 0; i < targets.size(); ++i) targets[i].target = result.correspondences[i].template_point;
    q1 = solve_pose(model, targets, q1, &q_default, options.pose_prior_weight);
  }
  // The markers are carried onto the skin at their closest points, and the pose is solved
  // again; repeated, this is an iterative-closest-point fit of the markers to the skin, which
  // also orients what the joints leave free (a trunk with only a lumbar joint).
  // Joint-centre and other internal markers stay out: they are not on the skin
  // (internal_markers.hpp).
  const std::size_t joint_targets = targets.size();
  result.internal_markers = internal_marker_reasons(model);
  for (std::size_t i = 0; i < model.markers.size(); ++i) {
    const auto& mk = model.markers[i];
    const double w = result.internal_markers[i].empty() ? options.marker_weight : 0.0;
    targets.push_back({mk.name, mk.body, mk.location, Eigen::Vector3d::Zero(), w});
    result.virtual_markers.emplace_back(mk.name, Eigen::Vector3d::Zero());
  }
  // The trunk's and head's bones must lie under the skin: hinge targets on their bone meshes
  // (bone_containment.hpp) join the markers in each round.
  std::vector<int> trunk_bodies;
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    const Role r = result.map.roles[b].role;
    if ((r == Role::trunk || r == Role::head) && !result.map.bones_of_body[b].empty()) trunk_bodies.push_back(static_cast<int>(b));
  }
  const BoneCloud bones = options.bone_weight > 0.0 ? load_bone_cloud(model, trunk_bodies, options.data_dir, 400, options.bone_weight)
                                                    : BoneCloud{};
  const std::size_t marker_targets = targets.size();
  auto icp = [&](Eigen::VectorXd q, int max_rounds) {
    const SkinProximity skin(tmpl.vertices, tmpl.triangles);
    const int rounds = model.markers.empty() && bones.empty() ? 0 : max_rounds;
    for (int round = 0; round < rounds; ++round) {
      const auto x = osim::body_transforms(model, q);
      double moved = 0.0;
      for (std::size_t i = 0; i < model.markers.size(); ++i) {
        const auto& mk = model.markers[i];
        if (!result.internal_markers[i].empty()) continue;
        const Eigen::Vector3d p = skin.closest_point(x[mk.body].apply(mk.location)).point;
        moved = std::max(moved, (p - result.virtual_markers[i].second).norm());
        result.virtual_markers[i].second = p;
        targets[joint_targets + i].target = p;
      }
      targets.resize(marker_targets);
      for (const auto& t : bone_targets(bones, skin, x)) {
        targets.push_back({"bone", bones.body[t.sample], bones.local[t.sample], t.target, bones.weight[t.sample]});
      }
      const Eigen::VectorXd before = q;
      q = solve_pose(model, targets, q);
      if (moved < 1e-4 && (q - before).norm() < 1e-4) break;
    }
    return q;
  };
  Eigen::VectorXd q0 = icp(q1, 6);
  // A part of the template moved as one against the model's bones under it and the markers on
  // it (fit_part_to_bones), blended into the rest by the part's skin weight; then the pose is
  // matched again. Returns the correction, or nullopt when the part is empty or has no root.
  // move_rig: the part's bones and joints move with its skin (the head, whose neck joints are
  // soft); else only the skin moves about them (the feet: the ankle is a hard correspondence).
  auto correct_part = [&](const std::vector<int>& part, const BoneCloud& cloud, bool repose = true,
                          bool move_rig = true) -> std::optional<PartCorrection> {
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
    const auto x = osim::body_transforms(model, q0);
    std::vector<Eigen::Vector3d> marker_points;
    for (std::size_t i = 0; i < model.markers.size(); ++i) {
      const auto& mk = model.markers[i];
      if (result.internal_markers[i].empty()) marker_points.push_back(x[mk.body].apply(mk.location));
    }
    const PartCorrection c = fit_part_to_bones(tmpl.vertices, tmpl.triangles, w, pivot, cloud, x, marker_points);
    for (Eigen::Index v = 0; v < tmpl.vertices.rows(); ++v) {
      const double wv_ = w[static_cast<std::size_t>(v)];
      if (wv_ <= 0.0) continue;
      const Eigen::Vector3d p = tmpl.vertices.row(v).transpose();
      tmpl.vertices.row(v) = (p + wv_ * (c.apply(p) - p)).transpose();
    }
    if (!move_rig) {
      if (repose) q0 = icp(q0, 3);
      return c;
    }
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
    update_template_points(result.correspondences, tmpl);
    for (std::size_t i = 0; i < result.correspondences.size(); ++i) targets[i].target = result.correspondences[i].template_point;
    if (repose) q0 = icp(q0, 3);
    return c;
  };
  auto correction_json = [](const PartCorrection& c) {
    return json{{"rotation_deg", Eigen::AngleAxisd(c.rotation).angle() * 180.0 / 3.14159265358979},
                {"translation_m", json::array({c.translation.x(), c.translation.y(), c.translation.z()})},
                {"scale", 1.0 + c.scale}};
  };
  // The template's head and neck against the skull and jaw: the template carries its head
  // differently on the trunk than each model does (forward, lower, bigger), which no pose of
  // the model's joints can make up for where the head rides on the trunk's body.
  if (!bones.empty() && options.correct_head) {
    if (const auto c = correct_part(head_bones(tmpl), bones)) report["head_correction"] = correction_json(*c);
  }
  // Each foot against its bones (calcaneus, talus, toes) and the markers on it: the template's
  // foot is placed on the ankle and the soft toe joint only, and its heel and toes missed the
  // model's by 2-3 cm.
  if (options.bone_weight > 0.0 && options.correct_feet) {
    // One bone cloud for both feet (each part takes only the samples under its own skin), one
    // pose match after both.
    std::vector<int> foot_bodies;
    std::vector<std::vector<int>> parts(2);
    for (std::size_t b = 1; b < model.bodies.size(); ++b) {
      const Role r = result.map.roles[b].role;
      const Side side = result.map.roles[b].side;
      if ((r == Role::talus || r == Role::calcn || r == Role::toes) && side != Side::middle) {
        foot_bodies.push_back(static_cast<int>(b));
        auto& part = parts[side == Side::right ? 0 : 1];
        part.insert(part.end(), result.map.bones_of_body[b].begin(), result.map.bones_of_body[b].end());
      }
    }
    const BoneCloud foot = foot_bodies.empty() ? BoneCloud{} : load_bone_cloud(model, foot_bodies, options.data_dir, 400, options.bone_weight);
    json feet = json::object();
    bool moved = false;
    for (int k = 0; k < 2 && !foot.empty(); ++k) {
      if (parts[static_cast<std::size_t>(k)].empty()) continue;
      std::sort(parts[static_cast<std::size_t>(k)].begin(), parts[static_cast<std::size_t>(k)].end());
      if (const auto c = correct_part(parts[static_cast<std::size_t>(k)], foot, false, false)) {
        feet[k == 0 ? "r" : "l"] = correction_json(*c);
        moved = true;
      }
    }
    if (moved) q0 = icp(q0, 3);
    report["foot_correction"] = feet;
  }
  // The skin itself, moved smoothly onto the markers and over the bones (skin_refinement.hpp).
  if (options.refine_skin && (!model.markers.empty() || options.bone_weight > 0.0)) {
    std::vector<int> bodies;
    for (std::size_t b = 1; b < model.bodies.size(); ++b) {
      // The hands are left out: the template's hand rests in its own pose (fingers spread), not
      // in the model's.
      if (result.map.roles[b].role != Role::hand) bodies.push_back(static_cast<int>(b));
    }
    // 2000 samples a body: with 400 the thoracic spine's processes and the upper ribs stood out
    // between the samples (gait2392: 86 of the spine's 5434 vertices outside at rest).
    BoneCloud all = options.bone_weight > 0.0 ? load_bone_cloud(model, bodies, options.data_dir, 2000, 1.0) : BoneCloud{};
    const auto x = osim::body_transforms(model, q0);
    // Nor the skull and jaw: the head's part was fitted to them as a whole (above), and the face's
    // thin, touching features (lips, eyelids) fold into each other under a displacement that
    // differs across them.
    {
      const std::vector<double> head_weight = part_weight_per_vertex(tmpl, head_bones(tmpl));
      const SkinProximity near(tmpl.vertices, tmpl.triangles);
      BoneCloud kept;
      for (std::size_t i = 0; i < all.body.size(); ++i) {
        // Only the trunk's and the head's bones lie under the head's skin (the neck).
        const Role role = result.map.roles[static_cast<std::size_t>(all.body[i])].role;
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
    // touch at rest, and the foot's skin was fitted to its bones above).
    SkinRefinementOptions refinement = options.skin_refinement;
    {
      std::vector<int> vertex_group(static_cast<std::size_t>(tmpl.vertices.rows()), -1);
      for (std::size_t b = 1; b < model.bodies.size(); ++b) {
        const Role r = result.map.roles[b].role;
        if (r != Role::hand && r != Role::toes && r != Role::calcn && r != Role::talus) continue;
        const int group = r == Role::hand ? 0 : (result.map.roles[b].side == Side::left ? 2 : 1);
        const std::vector<double> w = part_weight_per_vertex(tmpl, result.map.bones_of_body[b]);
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
    std::vector<Eigen::Vector3d> marker_points;
    for (std::size_t i = 0; i < model.markers.size(); ++i) {
      const auto& mk = model.markers[i];
      if (result.internal_markers[i].empty()) marker_points.push_back(x[mk.body].apply(mk.location));
    }
    // Held out: the skin refined without every k-th marker, and where those markers end up.
    json holdout = nullptr;
    if (options.holdout_folds > 1 && marker_points.size() >= static_cast<std::size_t>(options.holdout_folds)) {
      double sum2 = 0.0, lo = 1e300, hi = -1e300;
      for (int k = 0; k < options.holdout_folds; ++k) {
        std::vector<Eigen::Vector3d> train, test;
        for (std::size_t i = 0; i < marker_points.size(); ++i) {
          (static_cast<int>(i % static_cast<std::size_t>(options.holdout_folds)) == k ? test : train).push_back(marker_points[i]);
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
      holdout = {{"folds", options.holdout_folds}, {"rmse_m", std::sqrt(sum2 / static_cast<double>(marker_points.size()))},
                 {"skin_distance_min_m", lo}, {"skin_distance_max_m", hi}};
    }
    const auto t_refine = std::chrono::steady_clock::now();
    const SkinRefinementResult r = refine_skin(tmpl.vertices, tmpl.triangles, marker_points, all, x, refinement);
    report["skin_refinement"] = {{"max_displacement_m", r.max_displacement}, {"rms_displacement_m", r.rms_displacement},
                                 {"rounds", r.rounds}, {"marker_constraints", r.marker_constraints},
                                 {"bone_constraints", r.bone_constraints}, {"bone_samples", all.body.size()},
                                 {"bones_inside_before", r.bones_inside_before}, {"bones_inside_after", r.bones_inside_after},
                                 {"intersecting_pairs_made", r.intersecting_pairs_made}, {"intersecting_pairs_left", r.intersecting_pairs_left},
                                 {"untangle_passes", r.untangle_passes},
                                 {"crossing_pairs_drawn_apart", r.crossing_pairs_before}, {"crossing_pairs_left", r.crossing_pairs_after},
                                 {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t_refine).count()}};
    if (!holdout.is_null()) report["skin_refinement"]["holdout"] = holdout;
  }
  const SkinProximity skin(tmpl.vertices, tmpl.triangles);
  report["bone_samples"] = bones.body.size();
  const auto x0 = osim::body_transforms(model, q0);
  // The virtual markers on the final skin.
  for (std::size_t i = 0; i < model.markers.size(); ++i) {
    if (!result.internal_markers[i].empty()) continue;
    const auto& mk = model.markers[i];
    result.virtual_markers[i].second = skin.closest_point(x0[mk.body].apply(mk.location)).point;
  }

  // The fitted body.
  FittedBody& fb = result.body;
  fb.template_name = tmpl.name;
  fb.model_name = model.name;
  for (const auto& b : model.bodies) fb.body_names.push_back(b.name);
  fb.rest_vertices = tmpl.vertices;
  fb.triangles = tmpl.triangles;
  fb.weight_bodies = wb;
  fb.weight_values = wv;
  fb.q0 = q0;
  fb.bind = x0;

  // Report.
  json markers = json::array(), internal = json::array();
  double sum2 = 0.0, max_err = 0.0, dmin = 1e300, dmax = -1e300;
  std::size_t nm = 0;
  for (std::size_t i = 0; i < model.markers.size(); ++i) {
    const auto& mk = model.markers[i];
    const Eigen::Vector3d p = x0[mk.body].apply(mk.location);
    const double sd = skin.signed_surface_distance(p);
    if (!result.internal_markers[i].empty()) {
      internal.push_back({{"name", mk.name}, {"why", result.internal_markers[i]}, {"skin_distance_m", sd}});
      continue;
    }
    ++nm;
    const double err = (p - result.virtual_markers[i].second).norm();
    sum2 += err * err;
    max_err = std::max(max_err, err);
    dmin = std::min(dmin, sd);
    dmax = std::max(dmax, sd);
    markers.push_back({{"name", mk.name}, {"error_m", err}, {"skin_distance_m", sd}});
  }
  json joints = json::array();
  for (const auto& c : result.correspondences) {
    const Eigen::Vector3d mp = x0[c.body].apply(c.body_point);
    joints.push_back({{"name", c.name}, {"joint", model.joints[c.joint].name}, {"distance_m", (mp - c.template_point).norm()},
                      {"model_m", json::array({mp.x(), mp.y(), mp.z()})},
                      {"template_m", json::array({c.template_point.x(), c.template_point.y(), c.template_point.z()})}});
  }
  json scales = json::object();
  for (std::size_t b = 1; b < model.bodies.size(); ++b) scales[model.bodies[b].name] = result.scaling.scale[b];
  json scales_xyz = json::object();
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    const Eigen::Vector3d& s3 = result.scaling.scale3[b];
    if (s3.x() != s3.z()) scales_xyz[model.bodies[b].name] = json::array({s3.x(), s3.y(), s3.z()});
  }
  json body_map = json::object();
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    json template_bones = json::array();
    for (int i : result.map.bones_of_body[b]) template_bones.push_back(tmpl.bones[i].name);
    body_map[model.bodies[b].name] = {{"role", role_name(result.map.roles[b].role)}, {"found_by", result.map.roles[b].reason},
                                      {"bones", template_bones}};
  }
  const auto box = body::bounds(tmpl);
  const auto skel = skeleton_height(model, q0, options.data_dir);
  report["template"] = tmpl.name;
  report["trunk_bone_inside_share"] = bone_inside_share(bones, skin, x0);
  report["reposed_segments"] = reposed;
  report["hip_placement"] = {{"applied", result.hip_placement.applied},
                             {"template_width_m", result.hip_placement.template_width},
                             {"target_width_m", result.hip_placement.target_width},
                             {"moved_m", result.hip_placement.moved}};
  report["trunk_stretch"] = {{"applied", result.trunk_stretch.applied}, {"ratio", result.trunk_stretch.ratio},
                             {"template_hips_to_shoulders_m", result.trunk_stretch.template_length},
                             {"model_hips_to_shoulders_m", result.trunk_stretch.model_length}};
  report["model"] = model.name;
  report["markers"] = {{"count", nm},
                       {"rmse_m", nm ? std::sqrt(sum2 / static_cast<double>(nm)) : 0.0},
                       {"max_m", max_err},
                       {"skin_distance_min_m", nm ? dmin : 0.0},
                       {"skin_distance_max_m", nm ? dmax : 0.0},
                       {"per_marker", markers},
                       {"internal", internal}};
  report["joint_centers"] = joints;
  report["height_m"] = box.sizes().y();
  report["skeleton_height_m"] = skel ? json(*skel) : json(nullptr);
  report["shape"] = shape_report;
  report["scales"] = scales;
  report["scales_xyz"] = scales_xyz;  // bodies scaled apart in width (the root)
  report["body_map"] = body_map;
  report["body_map_notes"] = result.map.notes;
  report["template_mass_kg"] = body::mesh_volume(tmpl) * 1000.0;
  report["model_mass_kg"] = model.total_mass();
  json q0j = json::object();
  for (std::size_t c = 0; c < model.dof(); ++c) q0j[model.coordinates[c].name] = q0[static_cast<Eigen::Index>(c)];
  report["q0"] = q0j;
  report["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  result.report = report;
  result.fitted_template = std::move(tmpl);
}

}  // namespace

body::BodyTemplate load_template(const FitOptions& options) {
  if (options.template_name == "makehuman") {
    const auto cache = options.cache_dir.empty() ? body::default_cache_dir() : options.cache_dir;
    return body::instantiate(body::load_makehuman_cached(makehuman_dir(options), cache), body::ShapeParameters{});
  }
  if (options.template_name == "bash") return body::load_bash_template(bash_dir(options));
  throw InputError("", "", "unknown template \"" + options.template_name + "\" (expected makehuman or bash)");
}

const char* fit_code_stamp() { return OSIMSKIN_FIT_SOURCES_HASH; }

FitResult fit_body(const osim::Model& model, const FitOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  FitResult result;
  std::optional<body::MakeHumanAssets> assets;
  body::BodyTemplate tmpl;
  if (options.template_name == "makehuman") {
    const auto cache = options.cache_dir.empty() ? body::default_cache_dir() : options.cache_dir;
    assets = body::load_makehuman_cached(makehuman_dir(options), cache);
    tmpl = body::instantiate(*assets, body::ShapeParameters{});
  } else {
    tmpl = load_template(options);
  }
  // 1-2. Mapping and correspondences.
  result.map = map_bodies(model, tmpl);
  if (options.body_map_file) apply_body_map_overrides(result.map, model, tmpl, *options.body_map_file);
  result.correspondences = find_joint_correspondences(model, result.map, tmpl);
  if (result.correspondences.size() < 3) {
    throw InputError(model.file.string(), "", fmt::format("only {} joint correspondences between the model and the {} template "
                                                          "(hip, knee, ankle, lumbar, shoulder...): cannot fit",
                                                          result.correspondences.size(), tmpl.name));
  }
  // 3. Shape.
  json shape_report = json::object();
  if (assets && options.fit_shape) {
    const ShapeFitOutcome s = fit_shape(*assets, model, result.correspondences);
    tmpl = body::instantiate(*assets, s.shape);
    shape_report = {{"parameters", shape_json(s.shape)}, {"fitted", s.fitted},
                    {"segment_length_rms_before_m", s.rms_before}, {"segment_length_rms_after_m", s.rms_after}};
    // Segment lengths say little of the sex of a body; the markers on the skin say more (the
    // thighs' and shoulders' girths): with enough skin markers, the female and male ends are
    // fitted too and the body whose skin the markers fit best is kept (Hamner: marker RMSE
    // 17.6 mm as fitted by lengths, 15.1 mm male; Rajagopal 16.1 / 13.7 mm).
    const std::vector<std::string> internal = internal_marker_reasons(model);
    const auto skin_markers = static_cast<std::size_t>(std::count(internal.begin(), internal.end(), std::string()));
    // The candidates are compared before the head's and feet's corrections (which move few
    // markers), and only the chosen one gets them: a third of the time.
    if (skin_markers >= 8) {
      FitOptions quick = options;
      quick.correct_head = quick.correct_feet = false;
      quick.refine_skin = false;
      quick.bone_weight = 0.0;
      auto rmse_of = [&](const body::BodyTemplate& t, const json& shape_json_report) {
        FitResult candidate = result;
        pose_fit(model, quick, t, shape_json_report, candidate, t_start);
        return candidate.report["markers"]["rmse_m"].get<double>();
      };
      double best_rmse = rmse_of(tmpl, shape_report);
      json tried = json::array({{{"gender", s.shape.gender}, {"markers_rmse_m", best_rmse}}});
      for (const double g : {0.0, 1.0}) {
        if (std::abs(g - s.shape.gender) < 0.1) continue;
        const ShapeFitOutcome sg = fit_shape(*assets, model, result.correspondences, g);
        const json report_g = {{"parameters", shape_json(sg.shape)}, {"fitted", sg.fitted},
                               {"segment_length_rms_before_m", sg.rms_before}, {"segment_length_rms_after_m", sg.rms_after}};
        const body::BodyTemplate tg = body::instantiate(*assets, sg.shape);
        const double rmse = rmse_of(tg, report_g);
        tried.push_back({{"gender", g}, {"markers_rmse_m", rmse}});
        if (rmse < best_rmse) {
          best_rmse = rmse;
          tmpl = tg;
          shape_report = report_g;
        }
      }
      shape_report["gender_tried"] = tried;
    }
  } else if (assets) {
    shape_report = {{"parameters", shape_json(body::ShapeParameters{})}, {"fitted", json::array()}};
  }
  pose_fit(model, options, tmpl, shape_report, result, t_start);
  result.report["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace osimskin::fit
