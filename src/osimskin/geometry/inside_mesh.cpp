#include "osimskin/geometry/inside_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace osimskin::geometry {

namespace {

int cell_index(double x, double min, double inv_h, int n) {
  const double c = std::floor((x - min) * inv_h);
  if (c < 0.0) return 0;
  if (c >= n - 1) return n - 1;
  return static_cast<int>(c);
}

}  // namespace

void InsideMeshTester::build(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles) {
  const Eigen::Index nv = vertices.rows(), nf = triangles.rows();
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c)
      if (triangles(f, c) < 0 || triangles(f, c) >= nv)
        throw std::invalid_argument(fmt::format(
            "InsideMeshTester: triangle {} names vertex {}, but there are {} vertices", f, triangles(f, c), nv));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (Eigen::Index v = 0; v < nv; ++v) {
    lo = lo.cwiseMin(vertices.row(v).transpose());
    hi = hi.cwiseMax(vertices.row(v).transpose());
  }
  const Eigen::Vector3d extent = nv > 0 ? Eigen::Vector3d(hi - lo) : Eigen::Vector3d::Ones();
  extent.minCoeff(&axis_);
  const int iu = (axis_ + 1) % 3, iw = (axis_ + 2) % 3;
  u_.resize(static_cast<std::size_t>(nv));
  w_.resize(static_cast<std::size_t>(nv));
  z_.resize(static_cast<std::size_t>(nv));
  for (Eigen::Index v = 0; v < nv; ++v) {
    u_[static_cast<std::size_t>(v)] = vertices(v, iu);
    w_[static_cast<std::size_t>(v)] = vertices(v, iw);
    z_[static_cast<std::size_t>(v)] = vertices(v, axis_);
  }
  triangles_ = triangles;

  // About two cells per triangle, shaped like the projected box.
  const double eu = std::max(extent[iu], 1e-300), ew = std::max(extent[iw], 1e-300);
  const double cells = std::max<double>(1.0, 2.0 * static_cast<double>(nf));
  nu_ = std::clamp(static_cast<int>(std::ceil(std::sqrt(cells * eu / ew))), 1, 4096);
  nw_ = std::clamp(static_cast<int>(std::ceil(cells / nu_)), 1, 4096);
  min_u_ = nv > 0 ? lo[iu] : 0.0;
  min_w_ = nv > 0 ? lo[iw] : 0.0;
  inv_hu_ = nu_ / eu;
  inv_hw_ = nw_ / ew;

  // Two passes (count, fill) into one flat array.
  cell_start_.assign(static_cast<std::size_t>(nu_) * static_cast<std::size_t>(nw_) + 1, 0);
  auto for_cells = [&](Eigen::Index f, auto&& visit) {
    const int a = triangles(f, 0), b = triangles(f, 1), c = triangles(f, 2);
    const auto sa = static_cast<std::size_t>(a), sb = static_cast<std::size_t>(b), sc = static_cast<std::size_t>(c);
    const int u0 = cell_index(std::min({u_[sa], u_[sb], u_[sc]}), min_u_, inv_hu_, nu_);
    const int u1 = cell_index(std::max({u_[sa], u_[sb], u_[sc]}), min_u_, inv_hu_, nu_);
    const int w0 = cell_index(std::min({w_[sa], w_[sb], w_[sc]}), min_w_, inv_hw_, nw_);
    const int w1 = cell_index(std::max({w_[sa], w_[sb], w_[sc]}), min_w_, inv_hw_, nw_);
    for (int i = u0; i <= u1; ++i)
      for (int j = w0; j <= w1; ++j)
        visit(static_cast<std::size_t>(i) * static_cast<std::size_t>(nw_) + static_cast<std::size_t>(j));
  };
  for (Eigen::Index f = 0; f < nf; ++f) for_cells(f, [&](std::size_t cell) { ++cell_start_[cell + 1]; });
  for (std::size_t i = 1; i < cell_start_.size(); ++i) cell_start_[i] += cell_start_[i - 1];
  cell_triangles_.resize(static_cast<std::size_t>(cell_start_.back()));
  std::vector<int>& cursor = cell_start_;  // filled front to back, then shifted back
  for (Eigen::Index f = 0; f < nf; ++f)
    for_cells(
        f, [&](std::size_t cell) { cell_triangles_[static_cast<std::size_t>(cursor[cell]++)] = static_cast<int>(f); });
  for (std::size_t i = cell_start_.size() - 1; i > 0; --i) cell_start_[i] = cell_start_[i - 1];
  cell_start_[0] = 0;
}

// Sign of the orientation of (P_i, P_j, p') in the projection, p' = p + (eps, eps^2); computed
// with the lower vertex index first so that (i, j) and (j, i) are exact negatives.
int InsideMeshTester::orientation(int i, int j, double pu, double pw) const {
  int flip = 1;
  if (i > j) {
    std::swap(i, j);
    flip = -1;
  }
  const auto si = static_cast<std::size_t>(i), sj = static_cast<std::size_t>(j);
  const double du = u_[sj] - u_[si], dw = w_[sj] - w_[si];
  const double o = du * (pw - w_[si]) - dw * (pu - u_[si]);
  int s = 0;
  if (o > 0.0) s = 1;
  else if (o < 0.0) s = -1;
  else if (dw != 0.0) s = dw < 0.0 ? 1 : -1;  // the eps term: -dw
  else if (du != 0.0) s = du > 0.0 ? 1 : -1;  // the eps^2 term: +du
  return flip * s;
}

int InsideMeshTester::winding_number(const Eigen::Vector3d& p) const {
  if (nu_ == 0 || cell_triangles_.empty()) return 0;
  const int iu = (axis_ + 1) % 3, iw = (axis_ + 2) % 3;
  const double pu = p[iu], pw = p[iw], pz = p[axis_];
  const double fu = (pu - min_u_) * inv_hu_, fw = (pw - min_w_) * inv_hw_;
  if (!(fu >= 0.0 && fw >= 0.0 && fu <= nu_ && fw <= nw_)) return 0;  // outside the projection (or NaN)
  const int cu = cell_index(pu, min_u_, inv_hu_, nu_), cw = cell_index(pw, min_w_, inv_hw_, nw_);
  const std::size_t cell = static_cast<std::size_t>(cu) * static_cast<std::size_t>(nw_) + static_cast<std::size_t>(cw);
  int winding = 0;
  for (int k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
    const Eigen::Index f = cell_triangles_[static_cast<std::size_t>(k)];
    const int a = triangles_(f, 0), b = triangles_(f, 1), c = triangles_(f, 2);
    const int sab = orientation(a, b, pu, pw);
    if (sab == 0) continue;
    if (orientation(b, c, pu, pw) != sab || orientation(c, a, pu, pw) != sab) continue;
    // Where the ray meets the triangle's plane: barycentric weights from the sub-triangle areas.
    const auto sa = static_cast<std::size_t>(a), sb = static_cast<std::size_t>(b), sc = static_cast<std::size_t>(c);
    const double la = (u_[sc] - u_[sb]) * (pw - w_[sb]) - (w_[sc] - w_[sb]) * (pu - u_[sb]);
    const double lb = (u_[sa] - u_[sc]) * (pw - w_[sc]) - (w_[sa] - w_[sc]) * (pu - u_[sc]);
    const double lc = (u_[sb] - u_[sa]) * (pw - w_[sa]) - (w_[sb] - w_[sa]) * (pu - u_[sa]);
    const double sum = la + lb + lc;
    if (sum == 0.0) continue;
    const double z = (la * z_[sa] + lb * z_[sb] + lc * z_[sc]) / sum;
    if (z > pz) winding += sab;
  }
  return winding;
}

std::size_t InsideMeshTester::classify(Eigen::Ref<const MatrixX3dR> points, std::span<std::uint8_t> out) const {
  if (out.size() != static_cast<std::size_t>(points.rows()))
    throw std::invalid_argument(
        fmt::format("InsideMeshTester::classify: {} outputs for {} points", out.size(), points.rows()));
  std::size_t n = 0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const bool in = inside(points.row(i).transpose());
    out[static_cast<std::size_t>(i)] = in ? 1 : 0;
    n += in ? 1 : 0;
  }
  return n;
}

std::size_t InsideMeshTester::count_inside(Eigen::Ref<const MatrixX3dR> points) const {
  std::size_t n = 0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) n += inside(points.row(i).transpose()) ? 1 : 0;
  return n;
}

}  // namespace osimskin::geometry
