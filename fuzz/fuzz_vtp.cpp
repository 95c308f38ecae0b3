// libFuzzer target for the VTK XML PolyData reader: any input must parse or raise InputError,
// and whatever parses must be a consistent mesh. Regression inputs: fuzz/corpus/vtp/.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "osimskin/core/error.hpp"
#include "osimskin/io/vtp.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const auto mesh = osimskin::io::parse_vtp(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.vtp");
    // Invariants a caller relies on: indices in range, normals absent or one per vertex.
    if (mesh.triangles.size() && (mesh.triangles.minCoeff() < 0 || mesh.triangles.maxCoeff() >= mesh.vertices.rows())) {
      std::abort();
    }
    if (mesh.normals.rows() != 0 && mesh.normals.rows() != mesh.vertices.rows()) std::abort();
    if (!mesh.vertices.allFinite()) std::abort();
  } catch (const osimskin::InputError&) {
  }
  return 0;
}
