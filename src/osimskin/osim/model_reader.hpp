// The .osim reader's parts, shared by its files: one Reader reads one parsed document into an
// osim::Model. Not part of the public API (that is read_model, parse_model and add_marker_set
// in model.hpp). Where each part is:
//  - model_reader.cpp: the order of the steps (Reader::read), component paths and frames
//    (4.x sockets, offset frames), attachments, and the public entry points;
//  - model_reader_bodies.cpp: bodies and their mesh geometry (4.x attached_geometry, 3.x
//    VisibleObject);
//  - model_reader_joints.cpp: joints and coordinates (both layouts), CustomJoint's
//    SpatialTransform, and putting joints and coordinates in tree order;
//  - model_reader_constraints.cpp: coordinate couplers and the other constraints, markers;
//  - model_reader_forces.cpp: wrap objects, and muscles with their path points and path wraps.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <pugixml.hpp>

#include "osimskin/io/xml.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::osim::model_reader {

using xml::Document;

// The non-empty '/'-separated parts of a component path.
std::vector<std::string> split_path(std::string_view path);

// Resolves `path` (absolute, or relative to the component at `owner`) to a normalized absolute
// path; "" if it climbs above the root.
std::string resolve_path(const std::string& owner, std::string_view path);

// The last part of a component path ("" for none).
std::string last_segment(std::string_view path);

// A frame declared in the file, before it is resolved to (body, offset).
struct FrameDecl {
  pugi::xml_node node;
  int body = -1;            // set for bodies and ground
  std::string parent_path;  // offset frames: absolute path of the parent frame
  RigidTransform offset;    // offset frames: X_parent_frame
};

struct ResolvedFrame {
  int body = 0;
  RigidTransform in_body;
};

class Reader {
 public:
  Reader(const Document& doc, Model& model) : doc_(doc), m_(model) {}

  // Reads the whole model; InputError naming the element for anything malformed or unsupported.
  void read();

 private:
  const Document& doc_;
  Model& m_;
  pugi::xml_node model_node_;

  std::map<std::string, FrameDecl> frames_;               // absolute path -> declaration
  std::map<std::string, std::string> unsupported_wraps_;  // wrap objects skipped: name -> type
  std::map<std::string, ResolvedFrame> resolved_;         // cache
  struct PendingGeometry {
    pugi::xml_node node;
    std::string owner_path;  // the frame that lists it in attached_geometry (3.x: body path)
    bool legacy = false;     // 3.x VisibleObject: offset and scale already known
    MeshGeometry geometry;
    int body = -1;
  };
  std::vector<PendingGeometry> pending_geometry_;
  struct PendingJoint {
    pugi::xml_node node;
    std::string path;
    std::string parent_frame, child_frame;  // absolute paths (4.x)
  };
  std::vector<PendingJoint> pending_joints_;
  // Per CustomJoint coordinate, its motion type as OpenSim derives it from the axes
  // (read_spatial_transform); absent or nullopt: Undefined in OpenSim (no axis follows it).
  std::map<int, std::optional<MotionType>> custom_motion_;
  std::set<int> rotation_driving_;  // CustomJoint coordinates that turn a rotation axis

  [[noreturn]] void fail(pugi::xml_node node, const std::string& message) const { xml::fail(doc_, node, message); }

  // A set's <objects> element (null when the set or its objects are absent).
  static pugi::xml_node objects(pugi::xml_node set) {
    if (!set) return {};
    if (const auto o = set.child("objects")) return o;
    return {};
  }

  // Frames and sockets (model_reader.cpp)
  void declare_body_frame(const std::string& path, pugi::xml_node node, int body);
  void declare_offset_frame(const std::string& owner_path, pugi::xml_node frame);
  const std::string* find_frame(const std::string& path, std::string_view as_written, pugi::xml_node context);
  ResolvedFrame resolve_frame(const std::string& path, std::string_view as_written, pugi::xml_node context,
                              int depth = 0);
  ResolvedFrame socket_frame(pugi::xml_node node, const char* socket, const std::string& owner_path);
  ResolvedFrame attachment(pugi::xml_node node, const std::string& owner_path);
  int coordinate_from_socket(pugi::xml_node node, const std::string& path_or_name);
  void note_unused();

  // Bodies and geometry (model_reader_bodies.cpp)
  Body read_body_common(pugi::xml_node b);
  void collect_attached_geometry(pugi::xml_node frame, const std::string& frame_path);
  void collect_visible_object(pugi::xml_node body_node, int body);
  void read_bodies_4x();
  bool geometry_visible(pugi::xml_node g) const;
  void resolve_geometry();

  // Joints and coordinates (model_reader_joints.cpp)
  static bool known_joint(std::string_view type);
  void check_joint_type(pugi::xml_node j);
  Coordinate read_coordinate(pugi::xml_node c, int joint_index);
  void read_joint(pugi::xml_node j, const ResolvedFrame& parent, const ResolvedFrame& child,
                  pugi::xml_node coord_parent);
  void read_spatial_transform(pugi::xml_node j, Joint& joint);
  static void fix_independent_axes(std::array<TransformAxis, 3>& t);
  int find_joint_coordinate(const Joint& joint, const std::string& name, pugi::xml_node context);
  void read_joints_4x();
  void read_bodies_and_joints_3x();
  void order_joints();

  // Constraints and markers (model_reader_constraints.cpp)
  void read_constraints();
  void read_markers();

  // Wrap objects and muscles (model_reader_forces.cpp)
  void read_wrap_set(pugi::xml_node owner, int body, const std::string& owner_path);
  int wrap_body(pugi::xml_node b) const;
  void read_wrap_objects();
  PathPoint read_path_point(pugi::xml_node p, const std::string& owner_path);
  PathWrap read_path_wrap(pugi::xml_node w, const Muscle& m) const;
  void read_forces();
};

}  // namespace osimskin::osim::model_reader
