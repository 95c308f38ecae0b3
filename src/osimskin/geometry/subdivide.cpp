#include "osimskin/geometry/subdivide.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fmt/format.h>

namespace osimskin::geometry {

LoopSubdivision loop_subdivide(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles) {
  const Eigen::Index nv = vertices.rows(), nf = triangles.rows();
  for (Eigen::Index f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c)
      if (triangles(f, c) < 0 || triangles(f, c) >= nv)
        throw std::invalid_argument(fmt::format(
            "loop_subdivide: triangle {} names vertex {}, but there are {} vertices", f, triangles(f, c), nv));
    if (triangles(f, 0) == triangles(f, 1) || triangles(f, 1) == triangles(f, 2) || triangles(f, 0) == triangles(f, 2))
      throw std::invalid_argument(fmt::format("loop_subdivide: triangle {} repeats a vertex", f));
  }

  // Edges: sort the 3F half-edges by their (min, max) key; runs of one key are one edge.
  struct HalfEdge {
    std::uint64_t key;
    int face;
    int corner;  // the half-edge runs from corner to corner + 1; its opposite vertex is corner + 2
  };
  std::vector<HalfEdge> half(static_cast<std::size_t>(nf) * 3);
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const auto a = static_cast<std::uint64_t>(triangles(f, c)),
                 b = static_cast<std::uint64_t>(triangles(f, (c + 1) % 3));
      half[static_cast<std::size_t>(f * 3 + c)] = {std::min(a, b) << 32 | std::max(a, b), static_cast<int>(f), c};
    }
  std::sort(half.begin(), half.end(), [](const HalfEdge& x, const HalfEdge& y) { return x.key < y.key; });

  std::vector<int> face_edge(static_cast<std::size_t>(nf) * 3, -1);  // (f, corner) -> edge
  std::vector<std::array<int, 2>> edges;
  std::vector<char> crease;  // not exactly two triangles
  std::vector<Eigen::Vector3d> odd;
  for (std::size_t i = 0; i < half.size();) {
    std::size_t j = i;
    while (j < half.size() && half[j].key == half[i].key) ++j;
    const int e = static_cast<int>(edges.size());
    const int a = static_cast<int>(half[i].key >> 32), b = static_cast<int>(half[i].key & 0xffffffffu);
    edges.push_back({a, b});
    const Eigen::Vector3d pa = vertices.row(a).transpose(), pb = vertices.row(b).transpose();
    if (j - i == 2) {
      const int c = triangles(half[i].face, (half[i].corner + 2) % 3);
      const int d = triangles(half[i + 1].face, (half[i + 1].corner + 2) % 3);
      odd.push_back(0.375 * (pa + pb) + 0.125 * (vertices.row(c).transpose() + vertices.row(d).transpose()));
      crease.push_back(0);
    } else {
      odd.push_back(0.5 * (pa + pb));
      crease.push_back(1);
    }
    for (std::size_t k = i; k < j; ++k)
      face_edge[static_cast<std::size_t>(half[k].face) * 3 + static_cast<std::size_t>(half[k].corner)] = e;
    i = j;
  }
  const Eigen::Index ne = static_cast<Eigen::Index>(edges.size());

  // Even vertices: sums over neighbours and over crease neighbours.
  std::vector<Eigen::Vector3d> sum(static_cast<std::size_t>(nv), Eigen::Vector3d::Zero()),
      crease_sum(static_cast<std::size_t>(nv), Eigen::Vector3d::Zero());
  std::vector<int> valence(static_cast<std::size_t>(nv), 0), crease_count(static_cast<std::size_t>(nv), 0);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const int a = edges[e][0], b = edges[e][1];
    const Eigen::Vector3d pa = vertices.row(a).transpose(), pb = vertices.row(b).transpose();
    sum[static_cast<std::size_t>(a)] += pb;
    sum[static_cast<std::size_t>(b)] += pa;
    ++valence[static_cast<std::size_t>(a)];
    ++valence[static_cast<std::size_t>(b)];
    if (crease[e]) {
      crease_sum[static_cast<std::size_t>(a)] += pb;
      crease_sum[static_cast<std::size_t>(b)] += pa;
      ++crease_count[static_cast<std::size_t>(a)];
      ++crease_count[static_cast<std::size_t>(b)];
    }
  }

  LoopSubdivision out;
  out.vertices.resize(nv + ne, 3);
  for (Eigen::Index v = 0; v < nv; ++v) {
    const std::size_t vi = static_cast<std::size_t>(v);
    const Eigen::Vector3d p = vertices.row(v).transpose();
    Eigen::Vector3d q = p;
    if (valence[vi] > 0 && crease_count[vi] == 0) {
      const double n = valence[vi];
      const double c = 0.375 + 0.25 * std::cos(2.0 * std::numbers::pi / n);
      const double beta = (0.625 - c * c) / n;
      q = (1.0 - n * beta) * p + beta * sum[vi];
    } else if (crease_count[vi] == 2) {
      q = 0.75 * p + 0.125 * crease_sum[vi];
    }
    out.vertices.row(v) = q.transpose();
  }
  out.edge_vertices.resize(ne, 2);
  for (Eigen::Index e = 0; e < ne; ++e) {
    out.vertices.row(nv + e) = odd[static_cast<std::size_t>(e)].transpose();
    out.edge_vertices(e, 0) = edges[static_cast<std::size_t>(e)][0];
    out.edge_vertices(e, 1) = edges[static_cast<std::size_t>(e)][1];
  }

  out.triangles.resize(nf * 4, 3);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const int a = triangles(f, 0), b = triangles(f, 1), c = triangles(f, 2);
    const int mab = static_cast<int>(nv) + face_edge[static_cast<std::size_t>(f) * 3 + 0];
    const int mbc = static_cast<int>(nv) + face_edge[static_cast<std::size_t>(f) * 3 + 1];
    const int mca = static_cast<int>(nv) + face_edge[static_cast<std::size_t>(f) * 3 + 2];
    out.triangles.row(4 * f + 0) << a, mab, mca;
    out.triangles.row(4 * f + 1) << mab, b, mbc;
    out.triangles.row(4 * f + 2) << mca, mbc, c;
    out.triangles.row(4 * f + 3) << mab, mbc, mca;
  }
  return out;
}

}  // namespace osimskin::geometry
