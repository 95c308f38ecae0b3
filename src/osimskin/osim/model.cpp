#include "osimskin/osim/model.hpp"

#include "osimskin/osim/kinematics.hpp"

namespace osimskin::osim {

const char* motion_type_name(MotionType t) {
  switch (t) {
    case MotionType::rotational: return "rotational";
    case MotionType::translational: return "translational";
    case MotionType::coupled: return "coupled";
  }
  return "?";
}

const char* joint_type_name(JointType t) {
  switch (t) {
    case JointType::custom: return "CustomJoint";
    case JointType::pin: return "PinJoint";
    case JointType::weld: return "WeldJoint";
    case JointType::slider: return "SliderJoint";
    case JointType::universal: return "UniversalJoint";
    case JointType::ball: return "BallJoint";
    case JointType::free: return "FreeJoint";
    case JointType::planar: return "PlanarJoint";
    case JointType::gimbal: return "GimbalJoint";
  }
  return "?";
}

const char* wrap_type_name(WrapType t) {
  switch (t) {
    case WrapType::cylinder: return "WrapCylinder";
    case WrapType::sphere: return "WrapSphere";
    case WrapType::ellipsoid: return "WrapEllipsoid";
    case WrapType::torus: return "WrapTorus";
  }
  return "?";
}

namespace {
template <typename T>
int find_by_name(const std::vector<T>& items, std::string_view name) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].name == name) return static_cast<int>(i);
  }
  return -1;
}
}  // namespace

int Model::body_index(std::string_view n) const { return find_by_name(bodies, n); }
int Model::coordinate_index(std::string_view n) const { return find_by_name(coordinates, n); }
int Model::joint_index(std::string_view n) const { return find_by_name(joints, n); }
int Model::marker_index(std::string_view n) const { return find_by_name(markers, n); }
int Model::muscle_index(std::string_view n) const { return find_by_name(muscles, n); }

double Model::total_mass() const {
  double m = 0.0;
  for (const auto& b : bodies) m += b.mass;
  return m;
}

Eigen::VectorXd default_coordinates(const Model& model) {
  Eigen::VectorXd q(model.dof());
  for (std::size_t i = 0; i < model.dof(); ++i) q[i] = model.coordinates[i].default_value;
  apply_couplers(model, q);
  return q;
}

}  // namespace osimskin::osim
