// libFuzzer target for the Wavefront OBJ reader (parse_obj and to_triangle_mesh): any input
// must parse or raise InputError, and whatever parses must be consistent. Regression inputs:
// fuzz/corpus/obj/.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "osimskin/core/error.hpp"
#include "osimskin/io/obj.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const auto obj = osimskin::io::parse_obj(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.obj");
    const auto faces = static_cast<std::size_t>(obj.face_count());
    if (obj.face_groups.size() != faces || obj.face_objects.size() != faces ||
        obj.vertex_objects.size() != static_cast<std::size_t>(obj.positions.rows()) ||
        static_cast<std::size_t>(obj.face_offsets.back()) != obj.face_vertices.size()) {
      std::abort();
    }
    for (const int v : obj.face_vertices) {
      if (v < 0 || v >= obj.positions.rows()) std::abort();
    }
    for (const int t : obj.face_texcoords) {
      if (t < -1 || t >= obj.texcoords.rows()) std::abort();
    }
    for (const int n : obj.face_normals) {
      if (n < -1 || n >= obj.normals.rows()) std::abort();
    }
    const auto mesh = osimskin::io::to_triangle_mesh(obj);
    if (mesh.triangles.size() && (mesh.triangles.minCoeff() < 0 || mesh.triangles.maxCoeff() >= mesh.vertices.rows())) {
      std::abort();
    }
  } catch (const osimskin::InputError&) {
  }
  return 0;
}
