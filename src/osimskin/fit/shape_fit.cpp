#include "osimskin/fit/shape_fit.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "osimskin/body/template.hpp"
#include "osimskin/io/mesh.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::fit {

using nlohmann::json;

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

ShapeFitOutcome fit_shape(const body::MakeHumanAssets& assets, const osim::Model& model,
                          std::vector<JointCorrespondence>& cs, std::optional<double> fixed_gender) {
  ShapeFitOutcome out;
  const auto names = body::shape_parameter_names(assets);
  const std::vector<std::string> chosen = {"height",           "proportions",     "gender",          "upperleg-height",
                                           "lowerleg-height",  "upperarm-length", "lowerarm-length", "neck-height",
                                           "napetowaist-dist", "waisttohip-dist", "shoulder-dist",   "hips-circ"};
  std::vector<int> param;
  for (const auto& c : chosen) {
    const auto it = std::find(names.begin(), names.end(), c);
    if (it != names.end()) param.push_back(static_cast<int>(it - names.begin()));
  }
  if (fixed_gender) {
    param.erase(std::remove_if(param.begin(), param.end(), [&](int q) { return names[q] == "gender"; }), param.end());
  }
  for (int p : param) out.fitted.push_back(names[p]);
  const Eigen::VectorXd lo = body::shape_parameter_lower_bounds(assets),
                        hi = body::shape_parameter_upper_bounds(assets);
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
  auto point = [&](const MatrixX3dR& joints, const std::vector<int>& group) {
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
  auto rms = [&](const MatrixX3dR& joints) {
    double sum = 0.0;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const double d = (point(joints, pairs[k].first) - point(joints, pairs[k].second)).norm() - model_len[k];
      sum += d * d;
    }
    return std::sqrt(sum / static_cast<double>(pairs.size()));
  };
  auto true_rms = [&](const Eigen::VectorXd& params) {
    const body::BodyTemplate t = body::instantiate(assets, body::shape_parameters_from_vector(assets, params));
    MatrixX3dR joints(static_cast<Eigen::Index>(t.joints.size()), 3);
    for (std::size_t j = 0; j < t.joints.size(); ++j)
      joints.row(static_cast<Eigen::Index>(j)) = t.joints[j].second.transpose();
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
        jac(static_cast<Eigen::Index>(k), c) = u.dot(derivative(lin.d_joints, pairs[k].first, param[c]) -
                                                     derivative(lin.d_joints, pairs[k].second, param[c]));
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
      for (Eigen::Index c = 0; c < np; ++c)
        trial[param[c]] = std::clamp(p[param[c]] + alpha * step[c], lo[param[c]], hi[param[c]]);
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
  json j{{"gender", s.gender},   {"age", s.age},       {"muscle", s.muscle},
         {"weight", s.weight},   {"height", s.height}, {"proportions", s.proportions},
         {"african", s.african}, {"asian", s.asian},   {"caucasian", s.caucasian}};
  json m = json::object();
  for (const auto& [k, v] : s.measures) m[k] = v;
  j["measures"] = m;
  return j;
}

}  // namespace osimskin::fit
