// The body template as the rest of the pipeline sees it: a closed skin surface with an
// articulated skeleton, skinning weights, named joint positions and (for BASH's baseline
// model) virtual markers. Everything here is in OpenSim units and axes: metres, X forward,
// Y up, Z to the subject's right.
//
// Two templates produce one (see makehuman.hpp and bash_template.hpp):
//   "makehuman"  the CC0 MakeHuman hm08 body (13 380 vertices, 26 756 triangles, 163 bones,
//                326 joints), shaped by its macro and measure targets;
//   "bash"       BASH's own baseline model (12 500 vertices, 24 996 triangles, 20 bones named
//                after the OpenSim bodies of the Hamner running model, 46 markers).
#pragma once

#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "osimskin/io/mesh.hpp"

namespace osimskin::body {

struct TemplateBone {
  std::string name;
  // Index into BodyTemplate::bones, -1 for a root. Parents always come before their children
  // (parent < own index), so one pass in index order visits a parent before its children.
  int parent = -1;
  Eigen::Vector3d head = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d tail = Eigen::Vector3d::Zero();  // m
  // A point P in the bone's rotation plane (the plane through head, tail and P), or NaN where
  // the template defines none. The bone's rest frame is then
  //   y = normalize(tail - head),  x = normalize(y x (P - head)),  z = x x y,
  // which is MakeHuman's (and Blender's) bone convention: y along the bone, x the normal of
  // the rotation plane.
  Eigen::Vector3d roll_reference = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
};

// Per-vertex skinning weights in compressed rows: vertex v's influences are
// bones[offsets[v] .. offsets[v+1]) with weights[...] (parallel arrays), sorted by bone index.
// Each vertex's weights are normalised to sum 1; weights below 1e-4 (after normalising) are
// dropped and the rest normalised again.
struct SkinWeights {
  std::vector<int> offsets{0};  // V + 1 entries
  std::vector<int> bones;       // indices into BodyTemplate::bones
  std::vector<float> weights;

  int vertex_count() const { return static_cast<int>(offsets.size()) - 1; }
  int influence_count(int v) const { return offsets[v + 1] - offsets[v]; }
  int max_influences() const;
};

// Weights below this (after normalising per vertex) are dropped.
inline constexpr double kMinSkinWeight = 1e-4;

struct BodyTemplate {
  std::string name;     // "makehuman" or "bash"
  MatrixX3dR vertices;  // V x 3, m
  // F x 3, 0-based: the closed skin only (every edge shared by exactly two triangles),
  // consistently oriented with outward normals (counter-clockwise seen from outside).
  MatrixX3iR triangles;
  std::vector<TemplateBone> bones;
  SkinWeights weights;  // over `vertices` and `bones`
  // Named joint positions, m: MakeHuman's 326 skeleton joints ("upperleg01.L____head", ...),
  // BASH's 20 joint centres (named after the bones).
  std::vector<std::pair<std::string, Eigen::Vector3d>> joints;
  // Virtual markers on the skin, m (BASH: 46, named as in the OpenSim model); empty for MakeHuman.
  std::vector<std::pair<std::string, Eigen::Vector3d>> markers;
  // Where the template came from, in words (for BASH: its info.txt, which names the OpenSim
  // model the markers were placed for).
  std::string notes;
};

// Index of the bone named `name`, -1 if there is none.
int bone_index(const BodyTemplate& t, std::string_view name);

// Position of the joint / marker named `name`, nullopt if there is none.
std::optional<Eigen::Vector3d> joint_position(const BodyTemplate& t, std::string_view name);
std::optional<Eigen::Vector3d> marker_position(const BodyTemplate& t, std::string_view name);

// Signed volume enclosed by the triangles (m^3 for a template): positive when the surface is
// closed and outward oriented.
double mesh_volume(const BodyTemplate& t);
double mesh_volume(const MatrixX3dR& vertices, const MatrixX3iR& triangles);

// Axis-aligned bounds of the vertices; empty for an empty template.
Eigen::AlignedBox3d bounds(const BodyTemplate& t);

// Edge structure of a triangle surface.
struct SurfaceEdges {
  int edges = 0;                 // distinct undirected edges
  int boundary_edges = 0;        // used by one triangle
  int nonmanifold_edges = 0;     // used by three or more triangles
  int misoriented_edges = 0;     // used by two triangles that traverse it in the same direction
  int degenerate_triangles = 0;  // a triangle with a repeated corner
  // Every edge shared by exactly two triangles, traversed in opposite directions.
  bool closed_and_consistent() const {
    return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0 && degenerate_triangles == 0;
  }
};
SurfaceEdges surface_edges(const MatrixX3iR& triangles);

// For the template loaders: checks that `triangles` form a closed, consistently oriented
// surface (InputError naming `file` and the counts otherwise) and flips every triangle when the
// enclosed volume is negative, so that the result is outward oriented.
void require_closed_outward(const MatrixX3dR& vertices, MatrixX3iR& triangles, const std::filesystem::path& file);

// One (vertex, bone, weight) influence, as the template files list them.
struct Influence {
  int vertex;
  int bone;
  double weight;
};

// Compressed per-vertex weights from raw influences (any order; repeated (vertex, bone) pairs
// add up): normalised per vertex by the sum, weights below kMinSkinWeight dropped, normalised
// again, sorted by bone. Non-positive and non-finite weights are ignored. A vertex without
// positive weight gets no influences (the loaders treat that as an error).
SkinWeights build_skin_weights(int vertex_count, std::vector<Influence> influences);

// Throws std::logic_error describing the first broken invariant of `t` (sizes, indices in
// range, parents before children, weights normalised, finite positions). For tests and for
// code that builds templates.
void check_invariants(const BodyTemplate& t);

}  // namespace osimskin::body
