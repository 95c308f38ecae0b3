#include "osimskin/deform/body_regions.hpp"

#include <array>
#include <utility>

namespace osimskin::deform {

std::vector<int> triangle_dominant_body(const fit::FittedBody& body) {
  std::vector<int> out(static_cast<std::size_t>(body.triangles.rows()), -1);
  for (Eigen::Index f = 0; f < body.triangles.rows(); ++f) {
    std::array<std::pair<int, double>, 12> acc{};
    int n = 0;
    for (int c = 0; c < 3; ++c) {
      const int v = body.triangles(f, c);
      for (int k = 0; k < 4; ++k) {
        const int b = body.weight_bodies(v, k);
        if (b < 0 || body.weight_values(v, k) <= 0.0f) continue;
        int i = 0;
        while (i < n && acc[static_cast<std::size_t>(i)].first != b) ++i;
        if (i == n) acc[static_cast<std::size_t>(n++)] = {b, 0.0};
        acc[static_cast<std::size_t>(i)].second += body.weight_values(v, k);
      }
    }
    int best = -1;
    double best_w = -1.0;
    for (int i = 0; i < n; ++i) {
      const auto& [b, w] = acc[static_cast<std::size_t>(i)];
      if (w > best_w || (w == best_w && b < best)) {
        best = b;
        best_w = w;
      }
    }
    out[static_cast<std::size_t>(f)] = best;
  }
  return out;
}

}  // namespace osimskin::deform
