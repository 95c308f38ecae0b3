// libFuzzer target for the fit file reader (fit/fit_file.hpp's parse_fit): any input must be
// read or raise InputError, and whatever is read must be consistent (indices in range, one
// bind transform per body, finite numbers), as the skinning that follows assumes.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "osimskin/core/error.hpp"
#include "osimskin/fit/fit_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const auto body = osimskin::fit::parse_fit(std::string(reinterpret_cast<const char*>(data), size), "fuzz.fit");
    const auto v = body.rest_vertices.rows();
    if (body.weight_bodies.rows() != v || body.weight_values.rows() != v) std::abort();
    if (body.triangles.size() && (body.triangles.minCoeff() < 0 || body.triangles.maxCoeff() >= v)) std::abort();
    if (body.weight_bodies.size() && (body.weight_bodies.minCoeff() < -1 ||
                                      body.weight_bodies.maxCoeff() >= static_cast<int>(body.body_names.size())))
      std::abort();
    if (body.bind.size() != body.body_names.size()) std::abort();
    if (!body.rest_vertices.allFinite() || !body.weight_values.allFinite() || !body.q0.allFinite()) std::abort();
  } catch (const osimskin::InputError&) {
  }
  return 0;
}
