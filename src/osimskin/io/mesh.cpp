#include "osimskin/io/mesh.hpp"

#include <algorithm>
#include <fstream>
#include <system_error>

#include "osimskin/core/error.hpp"
#include "osimskin/core/input_file.hpp"
#include "osimskin/io/obj.hpp"
#include "osimskin/io/stl.hpp"
#include "osimskin/io/vtp.hpp"

namespace osimskin::io {

Eigen::AlignedBox3d bounding_box(const MatrixX3dR& vertices) {
  Eigen::AlignedBox3d box;  // default-constructed boxes are empty
  for (Eigen::Index i = 0; i < vertices.rows(); ++i) box.extend(vertices.row(i).transpose());
  return box;
}

Eigen::AlignedBox3d bounding_box(const TriangleMesh& mesh) { return bounding_box(mesh.vertices); }

std::string read_file_bytes(const std::filesystem::path& file) {
  return read_input_file(file, "a mesh file (.vtp, .stl or .obj)");
}

TriangleMesh read_mesh(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c); });
  if (ext == ".vtp") return read_vtp(file);
  if (ext == ".stl") return read_stl(file);
  if (ext == ".obj") return to_triangle_mesh(read_obj(file));
  throw_in_file(file, "unsupported mesh format \"" +
                          (ext.empty() ? std::string("(no extension)") : file.extension().string()) +
                          "\": expected .vtp (VTK XML PolyData), .stl or .obj");
}

}  // namespace osimskin::io
