// STL reader, ASCII and binary.
//
// Format reference: 3D Systems, "StereoLithography Interface Specification" (1989/1988), and
// the common binary layout: an 80-byte header, a little-endian UInt32 triangle count N, then N
// records of 50 bytes (normal and three vertices as 12 little-endian Float32, a UInt16
// attribute count). ASCII: "solid name / facet normal nx ny nz / outer loop / vertex x y z
// (x3) / endloop / endfacet / ... / endsolid name", keywords in any letter case, several
// solids in one file allowed.
//
// A file is binary when its size is exactly 84 + 50 N bytes with N read from bytes 80..83; the
// leading "solid" keyword decides nothing (many binary exporters write it into the header).
//
// Output (mesh.hpp): STL stores every triangle's corners separately; corners with exactly equal
// coordinates are merged into one vertex (first occurrence order), so the mesh is indexed and
// connected. Vertices V x 3 in the file's units (unitless by the standard; OpenSim: metres).
// Facet normals are not kept (they are per face); normals is 0 x 3. ASCII loops with more than
// three vertices are fan-triangulated. Non-finite coordinates are an InputError.
#pragma once

#include <filesystem>
#include <string_view>

#include "osimskin/io/mesh.hpp"

namespace osimskin::io {

TriangleMesh read_stl(const std::filesystem::path& file);

// Parses an STL held in memory; `name` names it in errors.
TriangleMesh parse_stl(std::string_view bytes, const std::filesystem::path& name);

}  // namespace osimskin::io
