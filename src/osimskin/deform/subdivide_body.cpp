#include "osimskin/deform/subdivide_body.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "osimskin/geometry/subdivide.hpp"

namespace osimskin::deform {

fit::FittedBody loop_subdivide(const fit::FittedBody& body) {
  const Eigen::Index nv = body.rest_vertices.rows();
  if (body.weight_bodies.rows() != nv || body.weight_values.rows() != nv)
    throw std::invalid_argument(fmt::format("loop_subdivide: {} vertices but {} / {} weight rows", nv,
                                            body.weight_bodies.rows(), body.weight_values.rows()));
  geometry::LoopSubdivision sub = geometry::loop_subdivide(body.rest_vertices, body.triangles);
  fit::FittedBody out;
  out.template_name = body.template_name;
  out.model_name = body.model_name;
  out.body_names = body.body_names;
  out.q0 = body.q0;
  out.bind = body.bind;
  out.rest_vertices = std::move(sub.vertices);
  out.triangles = std::move(sub.triangles);
  const Eigen::Index ne = sub.edge_vertices.rows();
  out.weight_bodies.resize(nv + ne, 4);
  out.weight_values.resize(nv + ne, 4);
  out.weight_bodies.topRows(nv) = body.weight_bodies;
  out.weight_values.topRows(nv) = body.weight_values;
  for (Eigen::Index e = 0; e < ne; ++e) {
    std::array<std::pair<float, int>, 8> acc{};
    int n = 0;
    for (int end = 0; end < 2; ++end) {
      const int v = sub.edge_vertices(e, end);
      for (int k = 0; k < 4; ++k) {
        const int b = body.weight_bodies(v, k);
        const float w = body.weight_values(v, k);
        if (b < 0 || w <= 0.0f) continue;
        int i = 0;
        while (i < n && acc[static_cast<std::size_t>(i)].second != b) ++i;
        if (i == n) acc[static_cast<std::size_t>(n++)] = {0.0f, b};
        acc[static_cast<std::size_t>(i)].first += 0.5f * w;
      }
    }
    // Largest first; ties by body index, so the result does not depend on slot order.
    for (int i = 1; i < n; ++i)  // insertion sort of at most 8 entries
      for (int j = i; j > 0; --j) {
        auto& x = acc[static_cast<std::size_t>(j)];
        auto& y = acc[static_cast<std::size_t>(j - 1)];
        if (x.first > y.first || (x.first == y.first && x.second < y.second)) std::swap(x, y);
        else break;
      }
    const int keep = std::min(n, 4);
    float total = 0.0f;
    for (int i = 0; i < keep; ++i) total += acc[static_cast<std::size_t>(i)].first;
    for (int k = 0; k < 4; ++k) {
      const bool used = k < keep && total > 0.0f;
      out.weight_bodies(nv + e, k) = used ? acc[static_cast<std::size_t>(k)].second : -1;
      out.weight_values(nv + e, k) = used ? acc[static_cast<std::size_t>(k)].first / total : 0.0f;
    }
  }
  return out;
}

}  // namespace osimskin::deform
