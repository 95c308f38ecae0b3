#include "osimskin/osim/jacobian.hpp"

#include <stdexcept>

#include "osimskin/osim/kinematics.hpp"

namespace osimskin::osim {

namespace {

// The axis value and its derivative with respect to the driving coordinate.
inline void axis_value_and_slope(const TransformAxis& a, const double* q, double& value, double& slope) {
  if (a.coordinate < 0) {
    value = a.constant;
    slope = 0.0;
    return;
  }
  const double x = q[a.coordinate];
  if (!a.function) {
    value = x;
    slope = 1.0;
    return;
  }
  const FunctionJet jet = a.function->jet(x);
  value = jet.value;
  slope = jet.first;
}

}  // namespace

JacobianWorkspace::JacobianWorkspace(const Model& model) : model_(&model) {
  const std::size_t nb = model.bodies.size();
  const std::size_t nj = model.joints.size();
  x_gb_.assign(nb, RigidTransform::identity());
  x_mb_.resize(nj);
  joint_begin_.assign(nj + 1, 0);
  std::vector<int> joint_of_child(nb, -1);
  std::size_t nterms = 0;
  for (std::size_t j = 0; j < nj; ++j) {
    const Joint& joint = model.joints[j];
    if (joint.parent_body < 0 || static_cast<std::size_t>(joint.parent_body) >= nb || joint.child_body < 0 ||
        static_cast<std::size_t>(joint.child_body) >= nb) {
      throw std::invalid_argument("JacobianWorkspace: joint " + joint.name + " names a body out of range");
    }
    x_mb_[j] = joint.child_offset.inverse();
    joint_begin_[j] = nterms;
    for (const auto& a : joint.rotations) nterms += a.coordinate >= 0 ? 1 : 0;
    for (const auto& a : joint.translations) nterms += a.coordinate >= 0 ? 1 : 0;
    joint_of_child[static_cast<std::size_t>(joint.child_body)] = static_cast<int>(j);
  }
  joint_begin_[nj] = nterms;
  terms_.assign(nterms, AxisTerm{});
  path_begin_.assign(nb + 1, 0);
  for (std::size_t b = 0; b < nb; ++b) {
    path_begin_[b] = path_.size();
    int j = joint_of_child[b];
    std::size_t guard = 0;
    while (j >= 0) {
      path_.push_back(j);
      if (++guard > nj) throw std::invalid_argument("JacobianWorkspace: the joints of the model form a loop");
      j = joint_of_child[static_cast<std::size_t>(model.joints[static_cast<std::size_t>(j)].parent_body)];
    }
  }
  path_begin_[nb] = path_.size();
  dependence_.resize(model.coordinates.size());
  for (std::size_t c = 0; c < dependence_.size(); ++c) dependence_[c] = {static_cast<int>(c), 1.0};
}

void JacobianWorkspace::update(const double* q, CouplerMode mode) {
  const Model& model = *model_;
  mode_ = mode;
  for (std::size_t c = 0; c < dependence_.size(); ++c) dependence_[c] = {static_cast<int>(c), 1.0};
  if (mode == CouplerMode::fold) {
    // Couplers are stored in dependency order, so an independent coordinate that is itself
    // coupled has been resolved before it is used.
    for (const auto& cc : model.couplers) {
      const int i = cc.independents[0];
      const double slope = cc.function->derivative(q[i], 1);
      const CoordinateDependence base = dependence_[static_cast<std::size_t>(i)];
      dependence_[static_cast<std::size_t>(cc.dependent)] = {base.independent, base.factor * cc.scale_factor * slope};
    }
  }

  x_gb_[0] = RigidTransform::identity();
  for (std::size_t j = 0; j < model.joints.size(); ++j) {
    const Joint& joint = model.joints[j];
    const RigidTransform x_gf = x_gb_[static_cast<std::size_t>(joint.parent_body)] * joint.parent_offset;
    AxisTerm* term = terms_.data() + joint_begin_[j];

    // Translations act in F; their sum places M's origin, the centre of every rotation.
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    AxisTerm* translation_terms = term;
    for (const auto& a : joint.rotations) translation_terms += a.coordinate >= 0 ? 1 : 0;
    AxisTerm* tt = translation_terms;
    for (const auto& a : joint.translations) {
      double value = 0.0, slope = 0.0;
      axis_value_and_slope(a, q, value, slope);
      if (value != 0.0) t += value * a.axis;
      if (a.coordinate >= 0) {
        const CoordinateDependence d = dependence_[static_cast<std::size_t>(a.coordinate)];
        tt->axis.noalias() = x_gf.rotation * a.axis;
        tt->axis *= slope * d.factor;
        tt->origin.setZero();
        tt->coordinate = d.independent;
        tt->rotation = false;
        ++tt;
      }
    }
    RigidTransform x_gm;
    x_gm.translation = x_gf.translation;
    x_gm.translation.noalias() += x_gf.rotation * t;

    // Rotations compose body-fixed: axis k turns with the rotations before it.
    x_gm.rotation = x_gf.rotation;
    for (const auto& a : joint.rotations) {
      double angle = 0.0, slope = 0.0;
      axis_value_and_slope(a, q, angle, slope);
      if (a.coordinate >= 0) {
        const CoordinateDependence d = dependence_[static_cast<std::size_t>(a.coordinate)];
        term->axis.noalias() = x_gm.rotation * a.axis;
        term->axis *= slope * d.factor;
        term->origin = x_gm.translation;
        term->coordinate = d.independent;
        term->rotation = true;
        ++term;
      }
      if (angle != 0.0) x_gm.rotation = x_gm.rotation * axis_angle_rotation(a.axis, angle);
    }
    x_gb_[static_cast<std::size_t>(joint.child_body)] = x_gm * x_mb_[j];
  }
}

void point_jacobian(const JacobianWorkspace& ws, int body, const Eigen::Vector3d& p, std::span<const int> column_of,
                    Eigen::Ref<Eigen::MatrixXd> out) {
  out.setZero();
  for (const int j : ws.path_joints(body)) {
    for (const auto& term : ws.joint_terms(j)) {
      const int col = column_of[static_cast<std::size_t>(term.coordinate)];
      if (col < 0) continue;
      if (term.rotation) {
        out.col(col) += term.axis.cross(p - term.origin);
      } else {
        out.col(col) += term.axis;
      }
    }
  }
}

void point_jacobian(const JacobianWorkspace& ws, int body, const Eigen::Vector3d& p, Eigen::Ref<Eigen::MatrixXd> out) {
  out.setZero();
  for (const int j : ws.path_joints(body)) {
    for (const auto& term : ws.joint_terms(j)) {
      if (term.rotation) {
        out.col(term.coordinate) += term.axis.cross(p - term.origin);
      } else {
        out.col(term.coordinate) += term.axis;
      }
    }
  }
}

Eigen::MatrixXd point_jacobian(const Model& model, const Eigen::VectorXd& q, int body,
                               const Eigen::Vector3d& point_in_body, CouplerMode mode) {
  if (static_cast<std::size_t>(q.size()) != model.dof()) {
    throw std::invalid_argument("point_jacobian: q has " + std::to_string(q.size()) + " values, the model " +
                                std::to_string(model.dof()) + " coordinates");
  }
  if (body < 0 || static_cast<std::size_t>(body) >= model.bodies.size()) {
    throw std::invalid_argument("point_jacobian: body index " + std::to_string(body) + " out of range");
  }
  Eigen::VectorXd full = q;
  apply_couplers(model, full);
  JacobianWorkspace ws(model);
  ws.update(full.data(), mode);
  const Eigen::Vector3d p = ws.body_transforms()[static_cast<std::size_t>(body)].apply(point_in_body);
  Eigen::MatrixXd out(3, static_cast<Eigen::Index>(model.dof()));
  point_jacobian(ws, body, p, out);
  return out;
}

}  // namespace osimskin::osim
