#include "osimskin/body/template.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"

namespace osimskin::body {

int SkinWeights::max_influences() const {
  int m = 0;
  for (int v = 0; v < vertex_count(); ++v) m = std::max(m, influence_count(v));
  return m;
}

int bone_index(const BodyTemplate& t, std::string_view name) {
  for (std::size_t i = 0; i < t.bones.size(); ++i) {
    if (t.bones[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

namespace {
std::optional<Eigen::Vector3d> find_named(const std::vector<std::pair<std::string, Eigen::Vector3d>>& list,
                                          std::string_view name) {
  for (const auto& [n, p] : list) {
    if (n == name) return p;
  }
  return std::nullopt;
}
}  // namespace

std::optional<Eigen::Vector3d> joint_position(const BodyTemplate& t, std::string_view name) {
  return find_named(t.joints, name);
}

std::optional<Eigen::Vector3d> marker_position(const BodyTemplate& t, std::string_view name) {
  return find_named(t.markers, name);
}

double mesh_volume(const MatrixX3dR& vertices, const MatrixX3iR& triangles) {
  // Divergence theorem: sum of the signed volumes of the tetrahedra (origin, a, b, c). The
  // centroid is subtracted first so that the result does not lose digits far from the origin.
  if (vertices.rows() == 0) return 0.0;
  const Eigen::RowVector3d c = vertices.colwise().mean();
  double six_v = 0.0;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d a = (vertices.row(triangles(f, 0)) - c).transpose();
    const Eigen::Vector3d b = (vertices.row(triangles(f, 1)) - c).transpose();
    const Eigen::Vector3d d = (vertices.row(triangles(f, 2)) - c).transpose();
    six_v += a.dot(b.cross(d));
  }
  return six_v / 6.0;
}

double mesh_volume(const BodyTemplate& t) { return mesh_volume(t.vertices, t.triangles); }

Eigen::AlignedBox3d bounds(const BodyTemplate& t) { return io::bounding_box(t.vertices); }

SurfaceEdges surface_edges(const MatrixX3iR& triangles) {
  SurfaceEdges out;
  // Directed edges a->b as 64-bit keys (a, b); an undirected edge {a, b} used by two triangles
  // in opposite directions appears once as (a, b) and once as (b, a).
  std::vector<std::uint64_t> directed;
  directed.reserve(static_cast<std::size_t>(triangles.rows()) * 3);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const int a = triangles(f, 0), b = triangles(f, 1), c = triangles(f, 2);
    if (a == b || b == c || a == c) {
      ++out.degenerate_triangles;
      continue;
    }
    const int corners[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      const auto from = static_cast<std::uint32_t>(corners[k]);
      const auto to = static_cast<std::uint32_t>(corners[(k + 1) % 3]);
      directed.push_back((std::uint64_t{from} << 32) | to);
    }
  }
  // Undirected view: (min, max) with counts per direction.
  struct Count {
    std::uint64_t key;
    int forward;   // min -> max
    int backward;  // max -> min
  };
  std::vector<Count> counts;
  counts.reserve(directed.size());
  for (const std::uint64_t e : directed) {
    const auto from = static_cast<std::uint32_t>(e >> 32), to = static_cast<std::uint32_t>(e);
    const std::uint32_t lo = std::min(from, to), hi = std::max(from, to);
    counts.push_back({(std::uint64_t{lo} << 32) | hi, from < to ? 1 : 0, from < to ? 0 : 1});
  }
  std::sort(counts.begin(), counts.end(), [](const Count& x, const Count& y) { return x.key < y.key; });
  for (std::size_t i = 0; i < counts.size();) {
    std::size_t j = i;
    int forward = 0, backward = 0;
    while (j < counts.size() && counts[j].key == counts[i].key) {
      forward += counts[j].forward;
      backward += counts[j].backward;
      ++j;
    }
    ++out.edges;
    const int uses = forward + backward;
    if (uses == 1) {
      ++out.boundary_edges;
    } else if (uses > 2) {
      ++out.nonmanifold_edges;
    } else if (forward != 1) {
      ++out.misoriented_edges;
    }
    i = j;
  }
  return out;
}

void require_closed_outward(const MatrixX3dR& vertices, MatrixX3iR& triangles, const std::filesystem::path& file) {
  const SurfaceEdges e = surface_edges(triangles);
  if (!e.closed_and_consistent()) {
    throw_in_file(
        file, fmt::format("the skin is not a closed, consistently oriented surface ({} edges: {} boundary, "
                          "{} used by more than two triangles, {} misoriented; {} degenerate triangles); "
                          "expected every edge shared by exactly two triangles in opposite directions",
                          e.edges, e.boundary_edges, e.nonmanifold_edges, e.misoriented_edges, e.degenerate_triangles));
  }
  const double volume = mesh_volume(vertices, triangles);
  if (!(std::abs(volume) > 0.0)) throw_in_file(file, "the skin encloses no volume (expected a closed body surface)");
  if (volume < 0.0) triangles.col(1).swap(triangles.col(2));
}

SkinWeights build_skin_weights(int vertex_count, std::vector<Influence> influences) {
  std::erase_if(influences, [&](const Influence& i) {
    return !(std::isfinite(i.weight) && i.weight > 0.0) || i.vertex < 0 || i.vertex >= vertex_count;
  });
  std::sort(influences.begin(), influences.end(), [](const Influence& a, const Influence& b) {
    return a.vertex != b.vertex ? a.vertex < b.vertex : a.bone < b.bone;
  });
  SkinWeights out;
  out.offsets.assign(static_cast<std::size_t>(vertex_count) + 1, 0);
  out.bones.reserve(influences.size());
  out.weights.reserve(influences.size());
  std::vector<std::pair<int, double>> row;
  std::size_t i = 0;
  for (int v = 0; v < vertex_count; ++v) {
    row.clear();
    for (; i < influences.size() && influences[i].vertex == v; ++i) {
      if (!row.empty() && row.back().first == influences[i].bone) {
        row.back().second += influences[i].weight;
      } else {
        row.emplace_back(influences[i].bone, influences[i].weight);
      }
    }
    double sum = 0.0;
    for (const auto& [b, w] : row) sum += w;
    if (sum > 0.0) {
      double kept = 0.0;
      for (auto& [b, w] : row) {
        w /= sum;
        if (w < kMinSkinWeight) w = 0.0;
        kept += w;
      }
      for (const auto& [b, w] : row) {
        if (w <= 0.0) continue;
        out.bones.push_back(b);
        out.weights.push_back(static_cast<float>(w / kept));
      }
    }
    out.offsets[static_cast<std::size_t>(v) + 1] = static_cast<int>(out.bones.size());
  }
  return out;
}

void check_invariants(const BodyTemplate& t) {
  auto fail = [&](const std::string& what) { throw std::logic_error("body template '" + t.name + "': " + what); };
  const auto V = static_cast<int>(t.vertices.rows());
  if (!t.vertices.allFinite()) fail("a vertex position is not finite");
  for (Eigen::Index f = 0; f < t.triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (t.triangles(f, k) < 0 || t.triangles(f, k) >= V)
        fail(fmt::format("triangle {} has an index out of range", f));
    }
  }
  for (std::size_t b = 0; b < t.bones.size(); ++b) {
    const TemplateBone& bone = t.bones[b];
    if (bone.parent < -1 || bone.parent >= static_cast<int>(b)) {
      fail(
          fmt::format("bone '{}' (index {}) has parent {}: expected -1 or an earlier bone", bone.name, b, bone.parent));
    }
    if (!bone.head.allFinite() || !bone.tail.allFinite())
      fail("bone '" + bone.name + "' has a non-finite head or tail");
  }
  const SkinWeights& w = t.weights;
  if (w.vertex_count() != V) fail(fmt::format("weights cover {} vertices, the mesh has {}", w.vertex_count(), V));
  if (w.bones.size() != w.weights.size()) fail("weights: bones and weights differ in length");
  if (w.offsets.front() != 0 || static_cast<std::size_t>(w.offsets.back()) != w.bones.size())
    fail("weights: bad offsets");
  for (int v = 0; v < V; ++v) {
    if (w.offsets[v + 1] < w.offsets[v]) fail("weights: offsets decrease");
    double sum = 0.0;
    for (int k = w.offsets[v]; k < w.offsets[v + 1]; ++k) {
      if (w.bones[k] < 0 || w.bones[k] >= static_cast<int>(t.bones.size()))
        fail(fmt::format("vertex {}: bone index out of range", v));
      if (k > w.offsets[v] && w.bones[k] <= w.bones[k - 1])
        fail(fmt::format("vertex {}: bones not sorted or repeated", v));
      if (!(w.weights[k] >= kMinSkinWeight * 0.999))
        fail(fmt::format("vertex {}: weight {} below the minimum", v, w.weights[k]));
      sum += w.weights[k];
    }
    if (w.influence_count(v) > 0 && std::abs(sum - 1.0) > 1e-5)
      fail(fmt::format("vertex {}: weights sum to {}", v, sum));
  }
  for (const auto& [n, p] : t.joints) {
    if (!p.allFinite()) fail("joint '" + n + "' is not finite");
  }
  for (const auto& [n, p] : t.markers) {
    if (!p.allFinite()) fail("marker '" + n + "' is not finite");
  }
}

}  // namespace osimskin::body
