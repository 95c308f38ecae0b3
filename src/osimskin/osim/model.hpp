// An OpenSim model as value types: what osimskin needs of a .osim file, in one layout-free
// form whether it came from a 4.x file (Ground, JointSet, PhysicalOffsetFrames) or a 3.x/2.x
// file (joints inside bodies). Units are OpenSim's internal ones: metres, radians, newtons.
//
// Indices, not pointers, link the parts: body 0 is ground; joints are stored parents first, so
// one pass over `joints` in order computes every body's transform.
#pragma once

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/osim/function.hpp"
#include "osimskin/osim/wrap_geometry.hpp"

namespace osimskin::osim {

using FunctionPtr = std::shared_ptr<const Function>;

// As OpenSim 4.x derives it from the joint (Coordinate::MotionType): a CustomJoint coordinate
// that no axis follows one to one is coupled (the patella's, driven through splines). Only
// rotational coordinates are written in degrees and converted when a file is in degrees.
enum class MotionType { rotational, translational, coupled };
const char* motion_type_name(MotionType);

struct Coordinate {
  std::string name;
  int joint = -1;  // index into Model::joints
  MotionType motion_type = MotionType::rotational;
  // Drives a rotation axis: an angle for the fit's priors and steps, whatever motion_type says
  // of its units in files (a coupled knee translation spline's coordinate is still an angle).
  bool angular = true;
  double default_value = 0.0;
  double range_min = -1e300, range_max = 1e300;
  bool clamped = false;
  bool locked = false;
  int coupler = -1;  // index into Model::couplers when this coordinate is dependent
};

enum class JointType { custom, pin, weld, slider, universal, ball, free, planar, gimbal };
const char* joint_type_name(JointType);

// One of a CustomJoint's six axes (rotation1..3, translation1..3), or the equivalent axis that
// a Pin/Slider/... joint implies. Value = function(coordinate) (function == nullptr: identity).
struct TransformAxis {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // unit, in the joint's parent (F) frame
  int coordinate = -1;                              // -1: constant
  FunctionPtr function;                             // nullptr with a coordinate: value = q
  double constant = 0.0;                            // value when coordinate == -1 and no function
};

struct Joint {
  std::string name;
  JointType type = JointType::custom;
  int parent_body = 0;
  int child_body = 0;
  RigidTransform parent_offset;  // X_PF: the joint's parent frame F in the parent body
  RigidTransform child_offset;   // X_BM: the joint's child frame M in the child body
  std::vector<int> coordinates;  // into Model::coordinates, in the joint's order
  // X_FM = R(rot[0]) R(rot[1]) R(rot[2]) with translation sum(trans[i]) (CustomJoint semantics,
  // which every supported joint type is expressed in). Axes with no coordinate and zero value are
  // skipped at evaluation.
  std::array<TransformAxis, 3> rotations;
  std::array<TransformAxis, 3> translations;
  bool reversed = false;  // 4.x "reverse" flag (refused on read if set; kept for info)
};

struct MeshGeometry {
  std::string mesh_file;
  Eigen::Vector3d scale_factors = Eigen::Vector3d::Ones();
  RigidTransform offset;  // the mesh's frame in its body
  // false for geometry the model hides (<Appearance><visible>false</visible>, or a 3.x
  // display_preference of 0), e.g. OpenCap's phantom scapula blocks: OpenSim does not draw it,
  // so neither the renderer, the fit, contact nor the quality measures use it.
  bool visible = true;
};

struct Body {
  std::string name;
  double mass = 0.0;
  Eigen::Vector3d mass_center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  std::vector<MeshGeometry> geometry;
  int joint = -1;  // the joint whose child this body is (-1 for ground)
};

struct Marker {
  std::string name;
  int body = 0;
  Eigen::Vector3d location = Eigen::Vector3d::Zero();  // in the body frame
  bool fixed = false;
};

enum class PathPointKind { fixed, conditional, moving };

struct PathPoint {
  std::string name;
  PathPointKind kind = PathPointKind::fixed;
  int body = 0;
  RigidTransform frame;  // the point's parent frame in its body (identity for body-attached points)
  Eigen::Vector3d location = Eigen::Vector3d::Zero();  // in `frame` (fixed and conditional points)
  // Conditional: active when range_min <= q[coordinate] <= range_max.
  int coordinate = -1;
  double range_min = 0.0, range_max = 0.0;
  // Moving: location[i] = moving[i](q[moving_coordinates[i]]), or location[i] when moving[i] is null.
  std::array<FunctionPtr, 3> moving;
  std::array<int, 3> moving_coordinates{-1, -1, -1};
  std::array<double, 3> moving_min{-1e300, -1e300, -1e300};  // the coordinate is clamped to its
  std::array<double, 3> moving_max{1e300, 1e300, 1e300};     // range first, as OpenSim does
};

struct PathWrap {
  std::string wrap_object;
  int wrap_index = -1;                          // into Model::wrap_objects (-1 if the name did not resolve)
  std::string method;                           // hybrid, midpoint, axial
  WrapMethod method_kind = WrapMethod::hybrid;  // `method`, parsed
  int range_begin = -1, range_end = -1;         // 1-based path point range, -1 = all
};

struct Muscle {
  std::string name;
  std::string class_name;  // Thelen2003Muscle, Millard2012EquilibriumMuscle, ...
  double max_isometric_force = 0.0;
  double optimal_fiber_length = 0.0;
  double tendon_slack_length = 0.0;
  double pennation_angle = 0.0;
  bool applies_force = true;
  std::vector<PathPoint> points;
  std::vector<PathWrap> wraps;
};

enum class WrapType { cylinder, sphere, ellipsoid, torus };
const char* wrap_type_name(WrapType);

struct WrapObject {
  std::string name;
  WrapType type = WrapType::cylinder;
  int body = 0;
  RigidTransform frame;                                  // xyz_body_rotation + translation, in the body
  double radius = 0.0;                                   // cylinder, sphere
  double length = 0.0;                                   // cylinder
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();  // ellipsoid radii
  double inner_radius = 0.0, outer_radius = 0.0;         // torus
  std::string quadrant = "all";
  Quadrant side;  // `quadrant`, parsed (sign 0: all)
  bool active = true;
};

// q[dependent] = scale_factor * function(q[independent]).
struct CouplerConstraint {
  std::string name;
  int dependent = -1;
  std::vector<int> independents;
  FunctionPtr function;
  double scale_factor = 1.0;
  bool enforced = true;
};

struct Model {
  std::filesystem::path file;
  std::string name;
  int version = 0;        // the OpenSimDocument Version attribute
  bool layout_4x = true;  // Ground/JointSet layout (false: joints inside bodies)
  std::string credits;
  Eigen::Vector3d gravity{0, -9.80665, 0};
  std::vector<Body> bodies;   // [0] is ground
  std::vector<Joint> joints;  // parents before children
  std::vector<Coordinate> coordinates;
  std::vector<CouplerConstraint> couplers;  // in dependency order
  std::vector<Marker> markers;
  std::vector<Muscle> muscles;
  std::vector<WrapObject> wrap_objects;
  std::vector<std::string> warnings;  // read but not used, or repaired

  int body_index(std::string_view name) const;
  int coordinate_index(std::string_view name) const;
  int joint_index(std::string_view name) const;
  int marker_index(std::string_view name) const;
  int muscle_index(std::string_view name) const;
  std::size_t dof() const { return coordinates.size(); }
  double total_mass() const;
};

// Reads a .osim file (4.x, 3.x or 2.x layout). InputError naming the file, line and element for
// anything malformed or unsupported.
Model read_model(const std::filesystem::path& file);
// Same, from memory (fuzzers, tests).
Model parse_model(std::string xml_text, const std::filesystem::path& name_for_errors);

// Adds the markers of an OpenSim MarkerSet file (e.g. the Scale tool's marker_set_file) to a
// model; markers with the same name are replaced, as OpenSim's Model::updateMarkerSet does.
void add_marker_set(Model& model, const std::filesystem::path& file);

// Default coordinate values (internal units), couplers applied.
Eigen::VectorXd default_coordinates(const Model& model);

}  // namespace osimskin::osim
