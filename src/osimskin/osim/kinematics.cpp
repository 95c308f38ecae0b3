#include "osimskin/osim/kinematics.hpp"

#include <algorithm>
#include <cmath>

#include "osimskin/osim/wrapped_path.hpp"

namespace osimskin::osim {

namespace {
inline double axis_value(const TransformAxis& a, const double* q) {
  if (a.coordinate < 0) return a.constant;
  const double x = q[a.coordinate];
  return a.function ? a.function->value(x) : x;
}
}  // namespace

void apply_couplers(const Model& model, Eigen::Ref<Eigen::VectorXd> q) {
  for (const auto& c : model.couplers) {
    q[c.dependent] = c.scale_factor * c.function->value(q[c.independents[0]]);
  }
}

RigidTransform joint_transform(const Joint& joint, const double* q) {
  RigidTransform x;
  bool first = true;
  for (const auto& a : joint.rotations) {
    const double angle = axis_value(a, q);
    if (angle == 0.0) continue;
    const Eigen::Matrix3d r = axis_angle_rotation(a.axis, angle);
    if (first) {
      x.rotation = r;
      first = false;
    } else {
      x.rotation = x.rotation * r;
    }
  }
  for (const auto& a : joint.translations) {
    const double d = axis_value(a, q);
    if (d != 0.0) x.translation += d * a.axis;
  }
  return x;
}

void body_transforms(const Model& model, const double* q, std::span<RigidTransform> out) {
  out[0] = RigidTransform::identity();
  for (const auto& j : model.joints) {
    // X_GB = X_GP * X_PF * X_FM(q) * X_BM^-1
    const RigidTransform x_gf = out[j.parent_body] * j.parent_offset;
    const RigidTransform x_gm = x_gf * joint_transform(j, q);
    out[j.child_body] = x_gm * j.child_offset.inverse();
  }
}

std::vector<RigidTransform> body_transforms(const Model& model, const Eigen::VectorXd& q) {
  Eigen::VectorXd full = q;
  apply_couplers(model, full);
  std::vector<RigidTransform> out(model.bodies.size());
  body_transforms(model, full.data(), out);
  return out;
}

void marker_positions(const Model& model, std::span<const RigidTransform> x_gb, std::span<Eigen::Vector3d> out) {
  for (std::size_t i = 0; i < model.markers.size(); ++i) {
    const auto& m = model.markers[i];
    out[i] = x_gb[m.body].apply(m.location);
  }
}

void joint_centers(const Model& model, std::span<const RigidTransform> x_gb, std::span<Eigen::Vector3d> out) {
  for (std::size_t i = 0; i < model.joints.size(); ++i) {
    const auto& j = model.joints[i];
    out[i] = x_gb[j.child_body].apply(j.child_offset.translation);
  }
}

bool path_point_active(const PathPoint& p, const double* q) {
  if (p.kind != PathPointKind::conditional) return true;
  const double v = q[p.coordinate];
  return v >= p.range_min && v <= p.range_max;
}

Eigen::Vector3d path_point_in_body(const PathPoint& p, const double* q) {
  Eigen::Vector3d local = p.location;
  if (p.kind == PathPointKind::moving) {
    for (int i = 0; i < 3; ++i) {
      if (p.moving[i])
        local[i] = p.moving[i]->value(std::clamp(q[p.moving_coordinates[i]], p.moving_min[i], p.moving_max[i]));
    }
  }
  return p.frame.apply(local);
}

namespace {
WrappedPath& scratch_path() {
  thread_local WrappedPath path;
  return path;
}
}  // namespace

std::size_t muscle_path_points(const Model& model, const Muscle& muscle, const double* q,
                               std::span<const RigidTransform> x_gb, std::vector<Eigen::Vector3d>& out,
                               std::vector<char>* is_path_point) {
  WrappedPath& path = scratch_path();
  compute_wrapped_path(model, muscle, q, x_gb, path);
  wrapped_path_points(path, out, is_path_point);
  return out.size();
}

double muscle_length(const Model& model, const Muscle& muscle, const double* q, std::span<const RigidTransform> x_gb) {
  if (!muscle.wraps.empty()) {
    WrappedPath& path = scratch_path();
    compute_wrapped_path(model, muscle, q, x_gb, path);
    return path.length;
  }
  double length = 0.0;
  bool have_previous = false;
  Eigen::Vector3d previous;
  for (const auto& p : muscle.points) {
    if (!path_point_active(p, q)) continue;
    const Eigen::Vector3d g = x_gb[p.body].apply(path_point_in_body(p, q));
    if (have_previous) length += (g - previous).norm();
    previous = g;
    have_previous = true;
  }
  return length;
}

}  // namespace osimskin::osim
