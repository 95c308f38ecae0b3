#include "osimskin/fit/skin_refinement.hpp"

#include "osimskin/geometry/self_intersection.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/CholmodSupport>
#include <Eigen/Geometry>

#include "osimskin/geometry/cotangent_laplacian.hpp"
#include "osimskin/geometry/vertex_normals.hpp"

namespace osimskin::fit {

struct SkinRefiner::Impl {
  Eigen::SparseMatrix<double> fixed;  // mu (l^4 L^T M^-1 L + M)
  MatrixX3dR rest;
  MatrixX3iR triangles;
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> llt;
  bool analysed = false;
};

SkinRefiner::SkinRefiner(const MatrixX3dR& rest, const MatrixX3iR& triangles, double reach, double stiffness)
    : impl_(std::make_unique<Impl>()) {
  impl_->rest = rest;
  impl_->triangles = triangles;
  const Eigen::SparseMatrix<double> l = geometry::cotangent_laplacian(rest, triangles);
  const Eigen::VectorXd m = geometry::barycentric_vertex_areas(rest, triangles);
  const double mean_area = m.size() > 0 ? std::max(m.mean(), 1e-12) : 1.0;
  Eigen::VectorXd m_inv(m.size());
  for (Eigen::Index i = 0; i < m.size(); ++i) m_inv[i] = 1.0 / std::max(m[i], 1e-3 * mean_area);
  const Eigen::SparseMatrix<double> bilaplacian = l.transpose() * m_inv.asDiagonal() * l;
  Eigen::SparseMatrix<double> mass(m.size(), m.size());
  mass.reserve(Eigen::VectorXi::Constant(m.size(), 1));
  for (Eigen::Index i = 0; i < m.size(); ++i) mass.insert(i, i) = std::max(m[i], 1e-3 * mean_area);
  const double l4 = reach * reach * reach * reach;
  impl_->fixed = stiffness * (l4 * bilaplacian + mass);
  impl_->fixed.makeCompressed();
}

SkinRefiner::~SkinRefiner() = default;

MatrixX3dR SkinRefiner::solve(const std::vector<SkinConstraint>& constraints) {
  const Eigen::Index n = impl_->rest.rows();
  MatrixX3dR d = MatrixX3dR::Zero(n, 3);
  if (constraints.empty() || n == 0) return d;
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(constraints.size() * 9);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
  for (const auto& c : constraints) {
    if (c.triangle < 0 || c.triangle >= impl_->triangles.rows()) continue;
    Eigen::Vector3d at = Eigen::Vector3d::Zero();
    for (int a = 0; a < 3; ++a) at += c.barycentric[a] * impl_->rest.row(impl_->triangles(c.triangle, a)).transpose();
    const Eigen::Vector3d r = c.target - at;  // what the displacement must add there
    for (int a = 0; a < 3; ++a) {
      const int i = impl_->triangles(c.triangle, a);
      rhs.row(i) += c.weight * c.barycentric[a] * r.transpose();
      for (int b = 0; b < 3; ++b) {
        entries.emplace_back(i, impl_->triangles(c.triangle, b), c.weight * c.barycentric[a] * c.barycentric[b]);
      }
    }
  }
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(entries.begin(), entries.end());
  a += impl_->fixed;
  // The constraints touch only pairs of a triangle's corners, which the bi-Laplacian already
  // couples: the pattern is that of `fixed`, analysed once.
  if (!impl_->analysed) {
    impl_->llt.analyzePattern(a);
    impl_->analysed = true;
  }
  impl_->llt.factorize(a);
  if (impl_->llt.info() != Eigen::Success)
    throw std::runtime_error("skin refinement: the sparse Cholesky factorization failed");
  const Eigen::MatrixXd x = impl_->llt.solve(rhs);
  d = x;
  return d;
}

namespace {

// Each vertex's neighbours along the triangles' edges (repeats kept; they do no harm to a ring).
std::vector<std::vector<int>> vertex_neighbours(const MatrixX3iR& triangles, std::size_t vertex_count) {
  std::vector<std::vector<int>> next(vertex_count);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      next[static_cast<std::size_t>(triangles(f, k))].push_back(triangles(f, (k + 1) % 3));
      next[static_cast<std::size_t>(triangles(f, (k + 1) % 3))].push_back(triangles(f, k));
    }
  }
  return next;
}

// Whether both triangles of a pair lie in one group of digits (SkinRefinementOptions).
bool within_one_group(const std::vector<int>& digits, const std::pair<int, int>& pair) {
  if (static_cast<std::size_t>(std::max(pair.first, pair.second)) >= digits.size()) return false;
  const int a = digits[static_cast<std::size_t>(pair.first)], b = digits[static_cast<std::size_t>(pair.second)];
  return a >= 0 && a == b;
}

// Where the displaced skin passes through itself and the rest skin did not, the displacement is
// faded out around the pairs (halved on their triangles, less over the next rings) until no new
// pair is left: the rest skin there is free of them, so this ends, at worst on the rest skin.
void untangle_displacement(const MatrixX3dR& rest, const MatrixX3iR& triangles,
                           const std::vector<std::vector<int>>& next, const std::vector<int>& digits, MatrixX3dR& d,
                           MatrixX3dR& vertices, SkinRefinementResult& out) {
  const auto within_digits = [&](const std::pair<int, int>& pr) { return within_one_group(digits, pr); };
  constexpr int kRings = 2, kMaxPasses = 12;
  std::vector<std::pair<int, int>> pairs;
  // A pair is new when its two triangles do not intersect on the rest skin (tested pair by pair:
  // cheaper than all of the rest skin's pairs).
  const auto at_rest = [&](const std::pair<int, int>& pr) {
    auto corner = [&](int f, int k) { return Eigen::Vector3d(rest.row(triangles(f, k)).transpose()); };
    return geometry::triangles_intersect(corner(pr.first, 0), corner(pr.first, 1), corner(pr.first, 2),
                                         corner(pr.second, 0), corner(pr.second, 1), corner(pr.second, 2));
  };
  const auto nv = static_cast<std::size_t>(rest.rows());
  std::vector<int> ring(nv);
  for (int pass = 0; pass <= kMaxPasses; ++pass) {
    geometry::count_self_intersections(vertices, triangles, &pairs);
    std::vector<int> seeds;
    std::size_t fresh = 0;
    for (const auto& pr : pairs) {
      if (within_digits(pr) || at_rest(pr)) continue;
      ++fresh;
      for (int f : {pr.first, pr.second}) {
        for (int k = 0; k < 3; ++k) seeds.push_back(triangles(f, k));
      }
    }
    if (pass == 0) out.intersecting_pairs_made = fresh;
    out.intersecting_pairs_left = fresh;
    out.untangle_passes = pass;
    if (fresh == 0 || pass == kMaxPasses) break;
    std::fill(ring.begin(), ring.end(), -1);
    std::vector<int> frontier;
    for (int v : seeds) {
      if (ring[static_cast<std::size_t>(v)] < 0) {
        ring[static_cast<std::size_t>(v)] = 0;
        frontier.push_back(v);
      }
    }
    for (int r = 1; r <= kRings; ++r) {
      std::vector<int> grown;
      for (int v : frontier) {
        for (int u : next[static_cast<std::size_t>(v)]) {
          if (ring[static_cast<std::size_t>(u)] < 0) {
            ring[static_cast<std::size_t>(u)] = r;
            grown.push_back(u);
          }
        }
      }
      frontier = std::move(grown);
    }
    for (std::size_t v = 0; v < nv; ++v) {
      if (ring[v] < 0) continue;
      const double keep = 0.5 + 0.5 * static_cast<double>(ring[v]) / static_cast<double>(kRings + 1);
      d.row(static_cast<Eigen::Index>(v)) *= keep;
    }
    vertices = rest + d;
  }
}

// Sheets of the skin that already crossed before the refinement (the chin into the front of the
// neck, as the template is posed) are drawn apart: the corners of the crossing triangles move
// inward along their normals by half a millimetre a pass (their first ring by half that), which
// separates two sheets facing each other, until none crosses (at most 20 passes, 1 cm).
void separate_crossing_sheets(const MatrixX3iR& triangles, const std::vector<std::vector<int>>& next,
                              const std::vector<int>& digits, MatrixX3dR& vertices, SkinRefinementResult& out) {
  constexpr int kMaxPasses = 20;
  constexpr double kStep = 0.0005;
  const auto nv = static_cast<std::size_t>(vertices.rows());
  std::vector<std::pair<int, int>> pairs;
  std::vector<double> amount(nv);
  MatrixX3dR normals(vertices.rows(), 3);
  for (int pass = 0; pass <= kMaxPasses; ++pass) {
    geometry::count_self_intersections(vertices, triangles, &pairs);
    std::size_t crossing = 0;
    std::fill(amount.begin(), amount.end(), 0.0);
    for (const auto& pr : pairs) {
      if (within_one_group(digits, pr)) continue;
      ++crossing;
      for (int f : {pr.first, pr.second}) {
        for (int k = 0; k < 3; ++k) {
          const int v = triangles(f, k);
          amount[static_cast<std::size_t>(v)] = 1.0;
          for (int u : next[static_cast<std::size_t>(v)])
            amount[static_cast<std::size_t>(u)] = std::max(amount[static_cast<std::size_t>(u)], 0.5);
        }
      }
    }
    if (pass == 0) out.crossing_pairs_before = crossing;
    out.crossing_pairs_after = crossing;
    if (crossing == 0 || pass == kMaxPasses) break;
    geometry::area_weighted_normal_sums(vertices, triangles, normals);
    for (std::size_t v = 0; v < nv; ++v) {
      const double len = normals.row(static_cast<Eigen::Index>(v)).norm();
      if (amount[v] > 0.0 && len > 0.0) {
        vertices.row(static_cast<Eigen::Index>(v)) -=
            (kStep * amount[v] / len) * normals.row(static_cast<Eigen::Index>(v));
      }
    }
  }
}

}  // namespace

SkinRefinementResult refine_skin(MatrixX3dR& vertices, const MatrixX3iR& triangles,
                                 const std::vector<Eigen::Vector3d>& markers, const BoneCloud& bones,
                                 const std::vector<RigidTransform>& x, const SkinRefinementOptions& options) {
  SkinRefinementResult out;
  if (vertices.rows() == 0 || (markers.empty() && bones.empty())) return out;
  const MatrixX3dR rest = vertices;
  std::vector<Eigen::Vector3d> bone_points(bones.body.size());
  for (std::size_t i = 0; i < bones.body.size(); ++i)
    bone_points[i] = x[static_cast<std::size_t>(bones.body[i])].apply(bones.local[i]);
  SkinRefiner refiner(rest, triangles, options.reach, options.stiffness);
  std::vector<bool> marker_active(markers.size(), false), bone_active(bone_points.size(), false);
  MatrixX3dR d = MatrixX3dR::Zero(rest.rows(), 3);
  for (int round = 0; round < options.rounds; ++round) {
    const SkinProximity skin(vertices, triangles);
    std::vector<SkinConstraint> cs;
    bool violated = false;
    auto face_normal = [&](int f) {
      const Eigen::Vector3d a = vertices.row(triangles(f, 0)), b = vertices.row(triangles(f, 1)),
                            c = vertices.row(triangles(f, 2));
      return Eigen::Vector3d((b - a).cross(c - a).normalized());
    };
    for (std::size_t i = 0; i < markers.size(); ++i) {
      const geometry::SurfacePoint sp = skin.closest_point(markers[i]);
      if (sp.triangle < 0) continue;
      const double s = skin.inside(markers[i]) ? -sp.distance : sp.distance;
      const double band = std::clamp(s, options.inside_band, options.outside_band);
      const bool off = std::abs(s - band) > 1e-4;
      if (!off && !marker_active[i]) continue;
      violated |= std::abs(s - band) > 1e-3;
      marker_active[i] = true;
      cs.push_back(
          {sp.triangle, sp.barycentric, sp.point + (s - band) * face_normal(sp.triangle), options.marker_weight});
    }
    std::size_t inside = 0;  // round 0 measures every sample on the unrefined skin
    for (std::size_t i = 0; i < bone_points.size(); ++i) {
      Eigen::Vector3d n;
      const double s = skin.signed_distance(bone_points[i], &n);
      inside += std::signbit(s);  // negative, -0 included, exactly when inside
      const double need = -bones.margin[i];
      if (s <= need && !bone_active[i]) continue;
      const geometry::SurfacePoint sp = skin.closest_point(bone_points[i]);
      if (sp.triangle < 0) continue;
      violated |= s > need + 1e-3;
      bone_active[i] = true;
      cs.push_back({sp.triangle, sp.barycentric, sp.point + std::max(0.0, s - need) * n, options.bone_weight});
    }
    if (round == 0 && !bone_points.empty())
      out.bones_inside_before = static_cast<double>(inside) / static_cast<double>(bone_points.size());
    out.rounds = round + 1;
    if (!violated && round > 0) break;
    // The targets are on the displaced skin; the solve is for the whole displacement from rest.
    d = refiner.solve(cs);
    vertices = rest + d;
    out.marker_constraints = static_cast<std::size_t>(std::count(marker_active.begin(), marker_active.end(), true));
    out.bone_constraints = static_cast<std::size_t>(std::count(bone_active.begin(), bone_active.end(), true));
  }
  if (options.untangle) {
    const std::vector<std::vector<int>> next = vertex_neighbours(triangles, static_cast<std::size_t>(rest.rows()));
    untangle_displacement(rest, triangles, next, options.triangle_digits, d, vertices, out);
    separate_crossing_sheets(triangles, next, options.triangle_digits, vertices, out);
    d = vertices - rest;
  }
  const Eigen::VectorXd len = d.rowwise().norm();
  out.max_displacement = len.size() ? len.maxCoeff() : 0.0;
  out.rms_displacement = len.size() ? std::sqrt(len.squaredNorm() / static_cast<double>(len.size())) : 0.0;
  {
    const SkinProximity skin(vertices, triangles);
    std::size_t in = 0;
    for (const auto& p : bone_points) in += skin.inside(p);
    out.bones_inside_after =
        bone_points.empty() ? 1.0 : static_cast<double>(in) / static_cast<double>(bone_points.size());
  }
  return out;
}

}  // namespace osimskin::fit
