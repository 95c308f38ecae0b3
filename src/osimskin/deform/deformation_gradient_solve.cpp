#include "osimskin/deform/deformation_gradient_solve.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <cholmod.h>
#include <umfpack.h>

#include <fmt/format.h>

namespace osimskin::deform {

const char* sparse_solver_name(SparseSolver solver) {
  switch (solver) {
    case SparseSolver::cholmod: return "CHOLMOD";
    case SparseSolver::umfpack: return "UMFPACK";
  }
  return "?";
}

namespace {

void check_triangles(Eigen::Ref<const MatrixX3iR> triangles, Eigen::Index vertex_count, const char* who) {
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (triangles(f, c) < 0 || triangles(f, c) >= vertex_count)
        throw std::invalid_argument(fmt::format("{}: triangle {} names vertex {}, but there are {} vertices", who, f,
                                                triangles(f, c), vertex_count));
}

int find_root(std::vector<int>& parent, int v) {
  while (parent[static_cast<std::size_t>(v)] != v) {
    int& p = parent[static_cast<std::size_t>(v)];
    p = parent[static_cast<std::size_t>(p)];  // path halving
    v = p;
  }
  return v;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Eigen::SparseMatrix<double> deformation_gradient_normal_matrix(Eigen::Ref<const MatrixX3iR> triangles,
                                                               Eigen::Index vertex_count) {
  check_triangles(triangles, vertex_count, "deformation_gradient_normal_matrix");
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(static_cast<std::size_t>(triangles.rows()) * 7);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const int a = triangles(f, 0), b = triangles(f, 1), c = triangles(f, 2);
    entries.emplace_back(a, a, 2.0);
    entries.emplace_back(b, b, 1.0);
    entries.emplace_back(c, c, 1.0);
    entries.emplace_back(a, b, -1.0);
    entries.emplace_back(b, a, -1.0);
    entries.emplace_back(a, c, -1.0);
    entries.emplace_back(c, a, -1.0);
  }
  Eigen::SparseMatrix<double> l(vertex_count, vertex_count);
  l.setFromTriplets(entries.begin(), entries.end());
  l.makeCompressed();
  return l;
}

std::vector<int> connected_components(Eigen::Ref<const MatrixX3iR> triangles, Eigen::Index vertex_count) {
  check_triangles(triangles, vertex_count, "connected_components");
  std::vector<int> parent(static_cast<std::size_t>(vertex_count));
  std::iota(parent.begin(), parent.end(), 0);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f)
    for (int c = 1; c < 3; ++c) {
      int ra = find_root(parent, triangles(f, 0)), rb = find_root(parent, triangles(f, c));
      if (ra == rb) continue;
      if (rb < ra) std::swap(ra, rb);
      parent[static_cast<std::size_t>(rb)] = ra;  // the root is the component's lowest vertex
    }
  std::vector<int> label(static_cast<std::size_t>(vertex_count), -1);
  int next = 0;
  for (int v = 0; v < vertex_count; ++v) {
    const int r = find_root(parent, v);
    if (label[static_cast<std::size_t>(r)] < 0) label[static_cast<std::size_t>(r)] = next++;
    label[static_cast<std::size_t>(v)] = label[static_cast<std::size_t>(r)];
  }
  return label;
}

std::vector<int> component_anchors(Eigen::Ref<const MatrixX3iR> triangles, Eigen::Index vertex_count) {
  const std::vector<int> label = connected_components(triangles, vertex_count);
  std::vector<int> anchors;
  for (int v = 0; v < vertex_count; ++v)
    if (label[static_cast<std::size_t>(v)] == static_cast<int>(anchors.size())) anchors.push_back(v);
  return anchors;
}

struct DeformationGradientSolver::Impl {
  SparseSolver solver = SparseSolver::cholmod;
  Eigen::Index n_vertices = 0, n_free = 0;
  MatrixX3iR triangles;
  std::vector<Eigen::Vector3d> edge1, edge2;  // rest edges v1 - v0, v2 - v0 per triangle
  std::vector<int> anchors;
  std::vector<int> reduced;  // vertex -> unknown index, -1 for anchors
  MatrixX3dR rest_anchor_positions;
  MatrixX3dR rest;                       // the soft positions' default targets
  std::vector<double> position_weight;   // per vertex; empty without soft positions
  Eigen::SparseMatrix<double> a;         // reduced L, full symmetric storage, CSC
  Eigen::SparseMatrix<double> coupling;  // n_free x A: L(free, anchor)
  std::vector<double> rhs;               // n_free x 3, column-major
  std::vector<double> x;                 // n_free x 3, column-major (UMFPACK output)
  double lnz = 0.0, factor_time = 0.0;

  // CHOLMOD
  cholmod_common common{};
  bool common_started = false;
  cholmod_factor* factor = nullptr;
  cholmod_dense* x_dense = nullptr;
  cholmod_dense* y_work = nullptr;
  cholmod_dense* e_work = nullptr;

  // UMFPACK
  void* numeric = nullptr;
  double control[UMFPACK_CONTROL]{};
  double info[UMFPACK_INFO]{};
  std::vector<int> wi;
  std::vector<double> w;

  Impl() {
    cholmod_start(&common);
    common_started = true;
    common.print = 0;  // errors are reported by status, below
    // Simplicial LDL': with only 3 right-hand sides its sparse triangular solves beat the
    // supernodal (BLAS-3) path by about 3x per frame on a 13 500-vertex skin with Debian's
    // reference BLAS (bench/deform_bench.cpp); the one-time factorisation is as fast or faster.
    common.supernodal = CHOLMOD_SIMPLICIAL;
    umfpack_di_defaults(control);
  }
  ~Impl() {
    release();
    if (common_started) cholmod_finish(&common);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void release() {
    if (factor) cholmod_free_factor(&factor, &common);
    if (x_dense) cholmod_free_dense(&x_dense, &common);
    if (y_work) cholmod_free_dense(&y_work, &common);
    if (e_work) cholmod_free_dense(&e_work, &common);
    if (numeric) umfpack_di_free_numeric(&numeric);
  }

  cholmod_sparse view_a() {
    cholmod_sparse s{};
    s.nrow = static_cast<std::size_t>(a.rows());
    s.ncol = static_cast<std::size_t>(a.cols());
    s.nzmax = static_cast<std::size_t>(a.nonZeros());
    s.p = a.outerIndexPtr();
    s.i = a.innerIndexPtr();
    s.x = a.valuePtr();
    s.stype = -1;  // symmetric: CHOLMOD reads the lower triangle
    s.itype = CHOLMOD_INT;
    s.xtype = CHOLMOD_REAL;
    s.dtype = CHOLMOD_DOUBLE;
    s.sorted = 1;
    s.packed = 1;
    return s;
  }

  cholmod_dense view_rhs() {
    cholmod_dense d{};
    d.nrow = static_cast<std::size_t>(n_free);
    d.ncol = 3;
    d.nzmax = 3 * static_cast<std::size_t>(n_free);
    d.d = static_cast<std::size_t>(n_free);
    d.x = rhs.data();
    d.xtype = CHOLMOD_REAL;
    d.dtype = CHOLMOD_DOUBLE;
    return d;
  }

  void factorize() {
    const auto t0 = std::chrono::steady_clock::now();
    if (n_free == 0) {
      factor_time = 0.0;
      return;
    }
    if (solver == SparseSolver::cholmod) {
      cholmod_sparse s = view_a();
      factor = cholmod_analyze(&s, &common);
      if (!factor || common.status < CHOLMOD_OK)
        throw std::runtime_error(fmt::format("CHOLMOD analysis of the eq. 4 matrix failed (status {})", common.status));
      if (!cholmod_factorize(&s, factor, &common) || common.status != CHOLMOD_OK || factor->minor < factor->n)
        throw std::runtime_error(fmt::format(
            "CHOLMOD factorisation of the eq. 4 matrix failed (status {}, not positive definite at column {} of {})",
            common.status, factor->minor, factor->n));
      lnz = common.lnz;
      // One solve now, so that the solution and workspace buffers exist before the first frame.
      std::fill(rhs.begin(), rhs.end(), 0.0);
      back_substitute();
    } else {
      void* symbolic = nullptr;
      const int n = static_cast<int>(n_free);
      int status =
          umfpack_di_symbolic(n, n, a.outerIndexPtr(), a.innerIndexPtr(), a.valuePtr(), &symbolic, control, info);
      if (status != UMFPACK_OK) {
        if (symbolic) umfpack_di_free_symbolic(&symbolic);
        throw std::runtime_error(
            fmt::format("UMFPACK symbolic analysis of the eq. 4 matrix failed (status {})", status));
      }
      status =
          umfpack_di_numeric(a.outerIndexPtr(), a.innerIndexPtr(), a.valuePtr(), symbolic, &numeric, control, info);
      umfpack_di_free_symbolic(&symbolic);
      if (status != UMFPACK_OK)
        throw std::runtime_error(fmt::format("UMFPACK factorisation of the eq. 4 matrix failed (status {})", status));
      lnz = info[UMFPACK_LNZ] + info[UMFPACK_UNZ];
      wi.assign(static_cast<std::size_t>(n_free), 0);
      w.assign(5 * static_cast<std::size_t>(n_free), 0.0);  // 5n: room for iterative refinement
      x.assign(3 * static_cast<std::size_t>(n_free), 0.0);
    }
    factor_time = seconds_since(t0);
  }

  void back_substitute() {
    if (n_free == 0) return;
    if (solver == SparseSolver::cholmod) {
      // cholmod_solve2 reuses X, Y and E when their shapes match what it asks for. On a simplicial
      // factor it asks for Y as max(4, nrhs) x n (leading dimension the same) but leaves it
      // reshaped to nrhs x n (CHOLMOD 3.0.x), which would cost a free and an allocation per frame;
      // restoring the requested shape (the storage is already that large) keeps the solve
      // allocation-free. Harmless where a version does not reshape.
      const std::size_t nr = 4;
      if (y_work && !factor->is_super && y_work->ncol == factor->n && y_work->nzmax >= nr * factor->n) {
        y_work->nrow = nr;
        y_work->d = nr;
      }
      cholmod_dense b = view_rhs();
      if (!cholmod_solve2(CHOLMOD_A, factor, &b, nullptr, &x_dense, nullptr, &y_work, &e_work, &common))
        throw std::runtime_error(fmt::format("CHOLMOD solve failed (status {})", common.status));
    } else {
      const std::size_t n = static_cast<std::size_t>(n_free);
      for (std::size_t c = 0; c < 3; ++c) {
        const int status =
            umfpack_di_wsolve(UMFPACK_A, a.outerIndexPtr(), a.innerIndexPtr(), a.valuePtr(), x.data() + c * n,
                              rhs.data() + c * n, numeric, control, info, wi.data(), w.data());
        if (status != UMFPACK_OK) throw std::runtime_error(fmt::format("UMFPACK solve failed (status {})", status));
      }
    }
  }

  const double* solution() const {
    return solver == SparseSolver::cholmod ? static_cast<const double*>(x_dense->x) : x.data();
  }
};

DeformationGradientSolver::DeformationGradientSolver() = default;
DeformationGradientSolver::~DeformationGradientSolver() = default;
DeformationGradientSolver::DeformationGradientSolver(DeformationGradientSolver&&) noexcept = default;
DeformationGradientSolver& DeformationGradientSolver::operator=(DeformationGradientSolver&&) noexcept = default;

void DeformationGradientSolver::precompute(Eigen::Ref<const MatrixX3dR> rest, Eigen::Ref<const MatrixX3iR> triangles,
                                           SparseSolver solver, std::span<const int> anchors,
                                           std::span<const double> position_weights) {
  auto impl = std::make_unique<Impl>();
  const Eigen::Index nv = rest.rows();
  check_triangles(triangles, nv, "DeformationGradientSolver::precompute");
  impl->solver = solver;
  impl->n_vertices = nv;
  impl->triangles = triangles;
  if (!position_weights.empty()) {
    if (static_cast<Eigen::Index>(position_weights.size()) != nv)
      throw std::invalid_argument(
          fmt::format("DeformationGradientSolver: {} position weights for {} vertices", position_weights.size(), nv));
    for (const double w : position_weights)
      if (!(w >= 0.0) || !std::isfinite(w))
        throw std::invalid_argument("DeformationGradientSolver: position weights must be finite and >= 0");
    impl->position_weight.assign(position_weights.begin(), position_weights.end());
    impl->rest = rest;
  }

  // Anchors: given (checked to cover every component) or one per component (with soft
  // positions: per component that has no positive weight).
  const std::vector<int> label = connected_components(triangles, nv);
  if (anchors.empty() && !impl->position_weight.empty()) {
    const int components = label.empty() ? 0 : *std::max_element(label.begin(), label.end()) + 1;
    std::vector<char> held(static_cast<std::size_t>(components), 0);
    for (Eigen::Index v = 0; v < nv; ++v)
      if (impl->position_weight[static_cast<std::size_t>(v)] > 0.0)
        held[static_cast<std::size_t>(label[static_cast<std::size_t>(v)])] = 1;
    for (int v : component_anchors(triangles, nv))
      if (!held[static_cast<std::size_t>(label[static_cast<std::size_t>(v)])]) impl->anchors.push_back(v);
  } else if (anchors.empty()) {
    impl->anchors = component_anchors(triangles, nv);
  } else {
    impl->anchors.assign(anchors.begin(), anchors.end());
    const int components = label.empty() ? 0 : *std::max_element(label.begin(), label.end()) + 1;
    std::vector<char> covered(static_cast<std::size_t>(components), 0), seen(static_cast<std::size_t>(nv), 0);
    for (int v : impl->anchors) {
      if (v < 0 || v >= nv)
        throw std::invalid_argument(fmt::format("DeformationGradientSolver: anchor {} outside [0, {})", v, nv));
      if (seen[static_cast<std::size_t>(v)]++)
        throw std::invalid_argument(fmt::format("DeformationGradientSolver: anchor {} given twice", v));
      covered[static_cast<std::size_t>(label[static_cast<std::size_t>(v)])] = 1;
    }
    if (!impl->position_weight.empty())
      for (Eigen::Index v = 0; v < nv; ++v)
        if (impl->position_weight[static_cast<std::size_t>(v)] > 0.0)
          covered[static_cast<std::size_t>(label[static_cast<std::size_t>(v)])] = 1;
    for (int c = 0; c < components; ++c)
      if (!covered[static_cast<std::size_t>(c)]) {
        const auto it = std::find(label.begin(), label.end(), c);
        throw std::invalid_argument(fmt::format(
            "DeformationGradientSolver: the component containing vertex {} has no anchor (eq. 4 fixes a mesh only "
            "up to one translation per connected component)",
            it - label.begin()));
      }
  }
  impl->reduced.assign(static_cast<std::size_t>(nv), 0);
  for (int v : impl->anchors) impl->reduced[static_cast<std::size_t>(v)] = -1;
  Eigen::Index next = 0;
  for (auto& r : impl->reduced)
    if (r == 0) r = static_cast<int>(next++);
  impl->n_free = next;
  std::vector<int> anchor_slot(static_cast<std::size_t>(nv), -1);
  for (std::size_t k = 0; k < impl->anchors.size(); ++k)
    anchor_slot[static_cast<std::size_t>(impl->anchors[k])] = static_cast<int>(k);

  impl->rest_anchor_positions.resize(static_cast<Eigen::Index>(impl->anchors.size()), 3);
  for (std::size_t k = 0; k < impl->anchors.size(); ++k)
    impl->rest_anchor_positions.row(static_cast<Eigen::Index>(k)) = rest.row(impl->anchors[k]);

  impl->edge1.resize(static_cast<std::size_t>(triangles.rows()));
  impl->edge2.resize(static_cast<std::size_t>(triangles.rows()));
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d p0 = rest.row(triangles(f, 0)).transpose();
    impl->edge1[static_cast<std::size_t>(f)] = rest.row(triangles(f, 1)).transpose() - p0;
    impl->edge2[static_cast<std::size_t>(f)] = rest.row(triangles(f, 2)).transpose() - p0;
  }

  // Split L into the unknowns' block and its coupling to the anchors.
  const Eigen::SparseMatrix<double> l = deformation_gradient_normal_matrix(triangles, nv);
  std::vector<Eigen::Triplet<double>> inner, outer;
  inner.reserve(static_cast<std::size_t>(l.nonZeros()));
  for (int col = 0; col < l.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(l, col); it; ++it) {
      const int ri = impl->reduced[static_cast<std::size_t>(it.row())];
      if (ri < 0) continue;  // an anchor's own equation is dropped
      const int rc = impl->reduced[static_cast<std::size_t>(col)];
      if (rc >= 0) inner.emplace_back(ri, rc, it.value());
      else outer.emplace_back(ri, anchor_slot[static_cast<std::size_t>(col)], it.value());
    }
  if (!impl->position_weight.empty())
    for (Eigen::Index v = 0; v < nv; ++v) {
      const int r = impl->reduced[static_cast<std::size_t>(v)];
      const double w = impl->position_weight[static_cast<std::size_t>(v)];
      if (r >= 0 && w > 0.0) inner.emplace_back(r, r, w);
    }
  impl->a.resize(impl->n_free, impl->n_free);
  impl->a.setFromTriplets(inner.begin(), inner.end());
  impl->a.makeCompressed();
  impl->coupling.resize(impl->n_free, static_cast<Eigen::Index>(impl->anchors.size()));
  impl->coupling.setFromTriplets(outer.begin(), outer.end());
  impl->coupling.makeCompressed();
  impl->rhs.assign(3 * static_cast<std::size_t>(impl->n_free), 0.0);

  impl->factorize();
  impl_ = std::move(impl);
}

void DeformationGradientSolver::solve(std::span<const Eigen::Matrix3d> gradients,
                                      Eigen::Ref<const MatrixX3dR> anchor_positions, Eigen::Ref<MatrixX3dR> out) {
  if (!impl_) throw std::logic_error("DeformationGradientSolver::solve before precompute");
  solve(gradients, anchor_positions, impl_->rest, out);  // rest is empty (and unread) without soft positions
}

void DeformationGradientSolver::solve(std::span<const Eigen::Matrix3d> gradients,
                                      Eigen::Ref<const MatrixX3dR> anchor_positions,
                                      Eigen::Ref<const MatrixX3dR> targets, Eigen::Ref<MatrixX3dR> out) {
  if (!impl_) throw std::logic_error("DeformationGradientSolver::solve before precompute");
  Impl& s = *impl_;
  if (!s.position_weight.empty() && targets.rows() != s.n_vertices)
    throw std::invalid_argument(fmt::format(
        "DeformationGradientSolver::solve: {} soft-position targets for {} vertices", targets.rows(), s.n_vertices));
  if (gradients.size() != static_cast<std::size_t>(s.triangles.rows()) ||
      anchor_positions.rows() != static_cast<Eigen::Index>(s.anchors.size()) || out.rows() != s.n_vertices)
    throw std::invalid_argument(fmt::format(
        "DeformationGradientSolver::solve: {} gradients for {} triangles, {} anchor positions for {} anchors, {} "
        "output rows for {} vertices",
        gradients.size(), s.triangles.rows(), anchor_positions.rows(), s.anchors.size(), out.rows(), s.n_vertices));
  const std::size_t n = static_cast<std::size_t>(s.n_free);
  std::fill(s.rhs.begin(), s.rhs.end(), 0.0);
  double* bx = s.rhs.data();
  double* by = bx + n;
  double* bz = by + n;
  // G^T d: each transformed rest edge pulls its head vertex forward and its tail vertex back.
  for (Eigen::Index f = 0; f < s.triangles.rows(); ++f) {
    const std::size_t fi = static_cast<std::size_t>(f);
    const Eigen::Matrix3d& t = gradients[fi];
    const Eigen::Vector3d d1 = t * s.edge1[fi];
    const Eigen::Vector3d d2 = t * s.edge2[fi];
    const int r0 = s.reduced[static_cast<std::size_t>(s.triangles(f, 0))];
    const int r1 = s.reduced[static_cast<std::size_t>(s.triangles(f, 1))];
    const int r2 = s.reduced[static_cast<std::size_t>(s.triangles(f, 2))];
    if (r0 >= 0) {
      const Eigen::Vector3d sum = d1 + d2;
      bx[r0] -= sum.x();
      by[r0] -= sum.y();
      bz[r0] -= sum.z();
    }
    if (r1 >= 0) {
      bx[r1] += d1.x();
      by[r1] += d1.y();
      bz[r1] += d1.z();
    }
    if (r2 >= 0) {
      bx[r2] += d2.x();
      by[r2] += d2.y();
      bz[r2] += d2.z();
    }
  }
  // Move the anchors' known columns to the right-hand side: b -= L(free, anchors) p_anchors.
  for (int k = 0; k < s.coupling.outerSize(); ++k) {
    const Eigen::Vector3d p = anchor_positions.row(k).transpose();
    for (Eigen::SparseMatrix<double>::InnerIterator it(s.coupling, k); it; ++it) {
      const auto r = static_cast<std::size_t>(it.row());
      bx[r] -= it.value() * p.x();
      by[r] -= it.value() * p.y();
      bz[r] -= it.value() * p.z();
    }
  }
  // Soft positions: + lambda_v p_v.
  if (!s.position_weight.empty())
    for (Eigen::Index v = 0; v < s.n_vertices; ++v) {
      const int r = s.reduced[static_cast<std::size_t>(v)];
      const double w = s.position_weight[static_cast<std::size_t>(v)];
      if (r < 0 || w <= 0.0) continue;
      bx[r] += w * targets(v, 0);
      by[r] += w * targets(v, 1);
      bz[r] += w * targets(v, 2);
    }
  s.back_substitute();
  const double* x = s.solution();
  for (Eigen::Index v = 0; v < s.n_vertices; ++v) {
    const int r = s.reduced[static_cast<std::size_t>(v)];
    if (r >= 0) out.row(v) << x[r], x[static_cast<std::size_t>(r) + n], x[static_cast<std::size_t>(r) + 2 * n];
  }
  for (std::size_t k = 0; k < s.anchors.size(); ++k)
    out.row(s.anchors[k]) = anchor_positions.row(static_cast<Eigen::Index>(k));
}

void DeformationGradientSolver::solve(std::span<const Eigen::Matrix3d> gradients, Eigen::Ref<MatrixX3dR> out) {
  if (!impl_) throw std::logic_error("DeformationGradientSolver::solve before precompute");
  solve(gradients, impl_->rest_anchor_positions, out);
}

bool DeformationGradientSolver::ready() const { return impl_ != nullptr; }
SparseSolver DeformationGradientSolver::solver() const { return impl_ ? impl_->solver : SparseSolver::cholmod; }
const std::vector<int>& DeformationGradientSolver::anchors() const {
  static const std::vector<int> none;
  return impl_ ? impl_->anchors : none;
}
Eigen::Index DeformationGradientSolver::vertex_count() const { return impl_ ? impl_->n_vertices : 0; }
Eigen::Index DeformationGradientSolver::triangle_count() const { return impl_ ? impl_->triangles.rows() : 0; }
Eigen::Index DeformationGradientSolver::unknowns() const { return impl_ ? impl_->n_free : 0; }
double DeformationGradientSolver::factor_nonzeros() const { return impl_ ? impl_->lnz : 0.0; }
double DeformationGradientSolver::factor_seconds() const { return impl_ ? impl_->factor_time : 0.0; }
bool DeformationGradientSolver::supernodal() const { return impl_ && impl_->factor && impl_->factor->is_super; }

}  // namespace osimskin::deform
