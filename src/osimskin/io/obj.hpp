// Wavefront OBJ reader that keeps polygons, texture coordinates, groups and objects, as the
// body template (MakeHuman base.obj, BASH's fix_mesh.obj and markers.obj) needs them.
//
// Format reference: Wavefront Technologies, "Object Files (.obj)", Advanced Visualizer manual,
// appendix B1 (version 3.0). Statements read: v x y z [w] (extra numbers such as vertex
// colours ignored), vt u [v [w]], vn x y z, f (and fo) with corners v, v/vt, v//vn, v/vt/vn,
// 1-based or negative (relative to the elements defined so far), g names..., o name.
// Ignored: comments (#), s, usemtl, mtllib, l, p, vp, curves and surfaces, and any statement
// not listed. LF or CRLF line ends. Line continuation ('\' at the end of a line) is an
// InputError rather than misread.
//
// Indices may refer forward (to elements defined later in the file), as most readers allow;
// every index is checked against the final counts, and an index that is 0 or out of range is
// an InputError with its line.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "osimskin/geometry/mesh_arrays.hpp"
#include "osimskin/io/mesh.hpp"

namespace osimskin::io {

struct ObjMesh {
  MatrixX3dR positions;  // N x 3, the file's units (MakeHuman: decimetres)
  MatrixX2dR texcoords;  // T x 2 (u, v); a third component is dropped
  MatrixX3dR normals;    // M x 3, as written (vn)

  // Polygons: face f's corners are face_vertices[face_offsets[f] .. face_offsets[f+1]),
  // 0-based indices into positions. face_offsets has F+1 entries (just {0} when F = 0).
  // Faces keep their size: markers.obj has one-corner faces.
  std::vector<int> face_offsets{0};
  std::vector<int> face_vertices;
  // Per corner, parallel to face_vertices: 0-based indices into texcoords / normals, -1 for a
  // corner without one. Empty if no corner in the file has one.
  std::vector<int> face_texcoords;
  std::vector<int> face_normals;

  // Per face: index into group_names. `g a b` names the group "a b" (the statement's names
  // joined by one space); a repeated `g` with the same name continues that group. Faces before
  // any `g` belong to the group "default", as the format defines.
  std::vector<int> face_groups;
  std::vector<std::string> group_names;

  // Per face and per position: index into object_names of the `o` statement in force where
  // the face or vertex was written, -1 before the first `o`. A repeated name continues the
  // object.
  std::vector<int> face_objects;
  std::vector<int> vertex_objects;
  std::vector<std::string> object_names;

  int face_count() const { return static_cast<int>(face_offsets.size()) - 1; }
  int face_size(int f) const { return face_offsets[f + 1] - face_offsets[f]; }
};

ObjMesh read_obj(const std::filesystem::path& file);

// Parses OBJ text held in memory; `name` names it in errors.
ObjMesh parse_obj(std::string_view text, const std::filesystem::path& name);

// All positions as vertices (unreferenced ones included, so indices stay those of the file),
// faces of 3 or more corners fan-triangulated as (0, i, i+1); faces of 1 or 2 corners dropped.
// Normals: per vertex when every vertex is a corner of some triangulated face and every such
// corner has a vn (the normalised sum of the vn its corners use), else 0 x 3.
TriangleMesh to_triangle_mesh(const ObjMesh& obj);

}  // namespace osimskin::io
