#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::fit {

std::vector<int> dominant_body(const FittedBody& body) {
  std::vector<int> out(body.vertex_count(), -1);
  for (Eigen::Index v = 0; v < body.weight_values.rows(); ++v) {
    float best = -1.0f;
    for (int k = 0; k < 4; ++k) {
      if (body.weight_bodies(v, k) >= 0 && body.weight_values(v, k) > best) {
        best = body.weight_values(v, k);
        out[static_cast<std::size_t>(v)] = body.weight_bodies(v, k);
      }
    }
  }
  return out;
}

}  // namespace osimskin::fit
