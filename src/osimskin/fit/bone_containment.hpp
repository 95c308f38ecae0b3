// The model's own bone geometry as a fit objective: the skin must cover the bones.
//
// Markers say where the skin is at a few points; the bone meshes (OpenSim's .vtp skeleton) say
// where it must not be. For the trunk and head, where the joints say little (one lumbar joint,
// a neck the model may lack) and the markers are few, the bones fix what is left: which way the
// trunk leans against the template, how far back the spine lies, where the skull sits.
//
// A BoneCloud is a subsample of the bone-mesh vertices of chosen bodies, in each body's frame.
// bone_targets() turns the samples that lie outside the skin, or closer under it than a margin,
// into point targets for the pose solve: each pulled inward along the skin's normal at its
// nearest skin vertex to `margin` under the surface (a hinge: samples deep enough pull nothing).
// The skin's inside is decided exactly by ray crossing (geometry::InsideMeshTester); the depth is
// the point-to-plane distance to the nearest skin vertex, found in a uniform grid.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/geometry/inside_mesh.hpp"
#include "osimskin/geometry/surface_distance.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::fit {

struct BoneCloud {
  std::vector<int> body;               // per sample: model body
  std::vector<Eigen::Vector3d> local;  // per sample: in the body's frame, m
  std::vector<double> margin;          // per sample: how far under the skin it should lie, m
  std::vector<double> weight;          // per sample: its pull's weight (a body's samples share one)
  bool empty() const { return body.empty(); }
};

// The bone-mesh vertices of every body (or of `bodies`), in the body's frame (scale factors and
// the mesh frame's offset applied), each with its mesh's margin (below): mesh files looked up
// as the renderer does; hidden geometry (a phantom scapula block) is no bone and is not loaded,
// missing or unreadable meshes are skipped. Read once, before a fit's steps.
struct BoneVertices {
  std::vector<std::vector<Eigen::Vector3d>> points;  // per body (Model::bodies order), m
  std::vector<std::vector<double>> margin;           // per body, per point, m
};
BoneVertices load_bone_vertices(const osim::Model& model, const std::filesystem::path& data_dir,
                                const std::vector<int>* bodies = nullptr);

// The samples of `bodies` (ground and indices out of range skipped): at most `per_body` a body,
// every k-th of its vertices (its meshes in order). Margins: 4 mm under the skin for the bones
// close under it (skull and jaw, where face and scalp are thin; shin, kneecap, ankle and foot;
// forearm; collarbone; the sacrum's back, where the skin of the buttocks' cleft lies on it), 1 cm
// elsewhere (spinous processes, ribs, vertebrae under the back's muscles, pelvis, femur,
// humerus). `body_weight` is shared by each body's samples.
BoneCloud sample_bone_cloud(const BoneVertices& vertices, const std::vector<int>& bodies, std::size_t per_body,
                            double body_weight);

// load_bone_vertices of `bodies`, then sample_bone_cloud.
BoneCloud load_bone_cloud(const osim::Model& model, const std::vector<int>& bodies,
                          const std::filesystem::path& data_dir, std::size_t per_body, double body_weight);

// The skin the bones are tested against: inside test, vertex normals, nearest-vertex grid.
class SkinProximity {
 public:
  SkinProximity(const MatrixX3dR& vertices, const MatrixX3iR& triangles);
  // Signed distance estimate (negative inside) and the outward normal at the nearest vertex.
  double signed_distance(const Eigen::Vector3d& p, Eigen::Vector3d* normal) const;
  bool inside(const Eigen::Vector3d& p) const { return tester_.inside(p); }
  int nearest_vertex(const Eigen::Vector3d& p) const;  // -1 for an empty skin
  // The closest point among the triangles around the nearest vertex (its two rings): the
  // surface's closest point wherever the nearest vertex is near it (away from thin folds).
  geometry::SurfacePoint closest_point(const Eigen::Vector3d& p) const;
  // That closest point's distance, negative inside: surface_distance.hpp's signed_distance
  // without its two passes over every triangle (for points near the skin, such as markers).
  double signed_surface_distance(const Eigen::Vector3d& p) const {
    const double d = closest_point(p).distance;
    return inside(p) ? -d : d;
  }

 private:
  const MatrixX3dR& v_;
  const MatrixX3iR& f_;
  MatrixX3dR n_;
  std::vector<int> vt_start_, vt_items_;  // vertex -> incident triangles
  geometry::InsideMeshTester tester_;
  Eigen::Vector3d lo_ = Eigen::Vector3d::Zero();
  double cell_ = 0.04;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Ones();
  std::vector<int> start_, items_;
};

struct BoneTarget {
  int sample = 0;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // ground
};

// The hinge targets at the body transforms x (ground from body).
std::vector<BoneTarget> bone_targets(const BoneCloud& cloud, const SkinProximity& skin,
                                     const std::vector<RigidTransform>& x);

// Share of the cloud's samples inside the skin at x.
double bone_inside_share(const BoneCloud& cloud, const SkinProximity& skin, const std::vector<RigidTransform>& x);

// A correction of one part of the template (its head and neck): x -> c + (1 + scale) R (x - c) + t
// blended per vertex by the part's skin weight w(v) (v' = v + w (T v - v)), fitted so that the
// bone samples under that part lie `margin` under its skin and the markers on it (model points,
// ground) lie on it, close to the identity. The bones, at x_bodies, and the markers stay put.
struct PartCorrection {
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 0.0;  // relative: 0 keeps the size
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const {
    return pivot + (1.0 + scale) * (rotation * (x - pivot)) + translation;
  }
};

PartCorrection fit_part_to_bones(const MatrixX3dR& vertices, const MatrixX3iR& triangles,
                                 const std::vector<double>& part_weight, const Eigen::Vector3d& pivot,
                                 const BoneCloud& cloud, const std::vector<RigidTransform>& x_bodies,
                                 const std::vector<Eigen::Vector3d>& markers);

}  // namespace osimskin::fit
