#include "osimskin/geometry/cross_section.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>
#include <Eigen/Geometry>

namespace osimskin::geometry {

namespace {

// An orthonormal basis (e1, e2) of the plane with this normal.
void plane_basis(const Eigen::Vector3d& n, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  const Eigen::Vector3d helper = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  e1 = n.cross(helper).normalized();
  e2 = n.cross(e1);
}

// Whether q lies inside the polygon, both projected onto the plane (crossing rule).
bool encloses(const std::vector<Eigen::Vector3d>& loop, const Eigen::Vector3d& q, const Eigen::Vector3d& e1,
              const Eigen::Vector3d& e2) {
  const double qx = q.dot(e1), qy = q.dot(e2);
  bool in = false;
  for (std::size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
    const double xi = loop[i].dot(e1), yi = loop[i].dot(e2), xj = loop[j].dot(e1), yj = loop[j].dot(e2);
    if ((yi > qy) != (yj > qy) && qx < (xj - xi) * (qy - yi) / (yj - yi) + xi) in = !in;
  }
  return in;
}

}  // namespace

double polygon_area(const std::vector<Eigen::Vector3d>& loop, const Eigen::Vector3d& unit_normal) {
  if (loop.size() < 3) return 0.0;
  Eigen::Vector3d twice = Eigen::Vector3d::Zero();
  const Eigen::Vector3d& o = loop.front();
  for (std::size_t i = 1; i + 1 < loop.size(); ++i) twice += (loop[i] - o).cross(loop[i + 1] - o);
  return 0.5 * std::abs(twice.dot(unit_normal));
}

std::vector<std::vector<Eigen::Vector3d>> plane_section_loops(Eigen::Ref<const MatrixX3dR> vertices,
                                                              Eigen::Ref<const MatrixX3iR> triangles,
                                                              const Eigen::Vector3d& point,
                                                              const Eigen::Vector3d& unit_normal) {
  const Eigen::Index nv = vertices.rows();
  std::vector<double> d(static_cast<std::size_t>(nv));
  for (Eigen::Index v = 0; v < nv; ++v)
    d[static_cast<std::size_t>(v)] = (vertices.row(v).transpose() - point).dot(unit_normal);
  auto above = [&](int v) { return d[static_cast<std::size_t>(v)] >= 0.0; };

  // One crossing point per cut edge; each cut triangle links its two crossings.
  std::unordered_map<std::uint64_t, int> edge_point;
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<int, 2>> links;  // per crossing point, up to two neighbours
  auto crossing = [&](int a, int b) {
    if (a > b) std::swap(a, b);
    const std::uint64_t key = static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint64_t>(b);
    const auto [it, fresh] = edge_point.emplace(key, static_cast<int>(points.size()));
    if (fresh) {
      const double da = d[static_cast<std::size_t>(a)], db = d[static_cast<std::size_t>(b)];
      const double t = da / (da - db);
      points.push_back(vertices.row(a).transpose() + t * (vertices.row(b) - vertices.row(a)).transpose());
      links.push_back({-1, -1});
    }
    return it->second;
  };
  auto link = [&](int p, int q) {
    auto& lp = links[static_cast<std::size_t>(p)];
    (lp[0] < 0 ? lp[0] : lp[1]) = q;
  };
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const int v[3] = {triangles(f, 0), triangles(f, 1), triangles(f, 2)};
    int ends[2], n = 0;
    for (int c = 0; c < 3; ++c) {
      const int a = v[c], b = v[(c + 1) % 3];
      if (above(a) != above(b) && n < 2) ends[n++] = crossing(a, b);
    }
    if (n == 2) {
      link(ends[0], ends[1]);
      link(ends[1], ends[0]);
    }
  }

  // Walk the chains; keep those that close.
  std::vector<std::vector<Eigen::Vector3d>> loops;
  std::vector<char> used(points.size(), 0);
  for (std::size_t start = 0; start < points.size(); ++start) {
    if (used[start]) continue;
    std::vector<Eigen::Vector3d> loop;
    int prev = -1, cur = static_cast<int>(start);
    bool closed = false;
    while (true) {
      used[static_cast<std::size_t>(cur)] = 1;
      loop.push_back(points[static_cast<std::size_t>(cur)]);
      const auto& l = links[static_cast<std::size_t>(cur)];
      const int next = l[0] != prev ? l[0] : l[1];
      if (next < 0) break;
      if (next == static_cast<int>(start)) {
        closed = true;
        break;
      }
      if (used[static_cast<std::size_t>(next)]) break;
      prev = cur;
      cur = next;
    }
    if (closed && loop.size() >= 3) loops.push_back(std::move(loop));
  }
  return loops;
}

CrossSection limb_cross_section(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                                const Eigen::Vector3d& point, const Eigen::Vector3d& unit_normal) {
  const auto loops = plane_section_loops(vertices, triangles, point, unit_normal);
  CrossSection out;
  out.loop_count = static_cast<int>(loops.size());
  if (loops.empty()) return out;
  Eigen::Vector3d e1, e2;
  plane_basis(unit_normal, e1, e2);
  int best = -1;
  double best_area = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < loops.size(); ++i) {
    if (!encloses(loops[i], point, e1, e2)) continue;
    const double a = polygon_area(loops[i], unit_normal);
    if (a < best_area) {
      best_area = a;
      best = static_cast<int>(i);
    }
  }
  out.encloses_axis = best >= 0;
  if (best < 0) {
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < loops.size(); ++i) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (const auto& p : loops[i]) c += p;
      c /= static_cast<double>(loops[i].size());
      if ((c - point).norm() < best_d) {
        best_d = (c - point).norm();
        best = static_cast<int>(i);
      }
    }
    best_area = polygon_area(loops[static_cast<std::size_t>(best)], unit_normal);
  }
  const auto& loop = loops[static_cast<std::size_t>(best)];
  for (const auto& p : loop) out.centroid += p;
  out.centroid /= static_cast<double>(loop.size());
  out.area = best_area;
  return out;
}

CrossSection min_cross_section(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                               const Eigen::Vector3d& centre, const Eigen::Vector3d& axis, double half_length,
                               int samples, bool enclosing_only) {
  if (samples < 1) throw std::invalid_argument("min_cross_section: samples must be at least 1");
  if (!(axis.norm() > 0.0)) throw std::invalid_argument("min_cross_section: zero axis");
  const Eigen::Vector3d n = axis.normalized();
  CrossSection best;
  best.area = std::numeric_limits<double>::infinity();
  for (int k = 0; k < samples; ++k) {
    const double s = samples == 1 ? 0.0 : -half_length + 2.0 * half_length * k / (samples - 1);
    CrossSection c = limb_cross_section(vertices, triangles, centre + s * n, n);
    c.offset = s;
    if (c.loop_count > 0 && (c.encloses_axis || !enclosing_only) && c.area < best.area) best = c;
  }
  if (best.loop_count == 0) best.area = 0.0;
  return best;
}

CandyWrapper candy_wrapper(Eigen::Ref<const MatrixX3dR> rest_vertices, Eigen::Ref<const MatrixX3dR> posed_vertices,
                           Eigen::Ref<const MatrixX3iR> triangles, const Eigen::Vector3d& rest_start,
                           const Eigen::Vector3d& rest_end, const Eigen::Vector3d& posed_start,
                           const Eigen::Vector3d& posed_end, int samples, double margin, bool enclosing_only) {
  if (samples < 1) throw std::invalid_argument("candy_wrapper: samples must be at least 1");
  if (rest_vertices.rows() != posed_vertices.rows())
    throw std::invalid_argument(
        fmt::format("candy_wrapper: {} rest and {} posed vertices", rest_vertices.rows(), posed_vertices.rows()));
  const Eigen::Vector3d rest_axis = rest_end - rest_start, posed_axis = posed_end - posed_start;
  if (!(rest_axis.norm() > 0.0) || !(posed_axis.norm() > 0.0))
    throw std::invalid_argument("candy_wrapper: zero-length bone");
  const Eigen::Vector3d rn = rest_axis.normalized(), pn = posed_axis.normalized();
  CandyWrapper out;
  out.min_ratio = std::numeric_limits<double>::infinity();
  for (int k = 0; k < samples; ++k) {
    const double s = samples == 1 ? 0.5 : margin + (1.0 - 2.0 * margin) * k / (samples - 1);
    const CrossSection r = limb_cross_section(rest_vertices, triangles, rest_start + s * rest_axis, rn);
    if (r.loop_count == 0 || r.area <= 0.0 || (enclosing_only && !r.encloses_axis)) continue;
    const CrossSection p = limb_cross_section(posed_vertices, triangles, posed_start + s * posed_axis, pn);
    if (enclosing_only && !p.encloses_axis) continue;
    const double ratio = p.area / r.area;
    if (ratio < out.min_ratio) {
      out.min_ratio = ratio;
      out.at_fraction = s;
      out.rest_area = r.area;
      out.posed_area = p.area;
    }
  }
  if (!std::isfinite(out.min_ratio)) out.min_ratio = std::numeric_limits<double>::quiet_NaN();
  return out;
}

}  // namespace osimskin::geometry
