// Triangle meshes as the rest of osimskin sees them, and the one entry point that reads a
// mesh file of any supported format.
//
// Shapes and units:
//   vertices   V x 3 double, in the file's units (OpenSim geometry: metres; MakeHuman: decimetres)
//   triangles  F x 3 int, 0-based indices into vertices, in the file's winding order
//   normals    V x 3 double, one per vertex as the file gives them (not renormalised), or
//              0 x 3 when the file has none; nothing is computed here
//
// Formats: .vtp (VTK XML PolyData, vtp.hpp), .stl (ASCII or binary, stl.hpp), .obj (Wavefront,
// obj.hpp). Polygons are fan-triangulated by every reader, so downstream code sees triangles only.
#pragma once

#include <filesystem>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::io {

struct TriangleMesh {
  MatrixX3dR vertices;   // V x 3
  MatrixX3iR triangles;  // F x 3, 0-based
  MatrixX3dR normals;    // V x 3 per vertex, or 0 x 3 if the file has none
};

// Axis-aligned bounds of the vertices (of all of them, referenced by a triangle or not).
// An empty mesh gives an empty box (box.isEmpty() is true).
Eigen::AlignedBox3d bounding_box(const MatrixX3dR& vertices);
Eigen::AlignedBox3d bounding_box(const TriangleMesh& mesh);

// Reads a mesh file, choosing the reader by the extension (.vtp, .stl, .obj, in any letter
// case). InputError for an unsupported extension (naming it and the supported ones), for a
// file that cannot be read, and for malformed content (see each reader).
TriangleMesh read_mesh(const std::filesystem::path& file);

// The whole file as bytes; InputError naming the file if it cannot be opened or read.
std::string read_file_bytes(const std::filesystem::path& file);

}  // namespace osimskin::io
