// GCVSpline: Woltring's generalized cross-validatory smoothing spline, fitted at construction
// and evaluated as OpenSim evaluates it (opensim-core OpenSim/Common/GCVSpline.cpp, Simbody
// SimTKmath Spline/SplineFitter/gcvspl):
//
//  - GCVSpline.cpp: createSimTKFunction() refits from x and y with SimTK::SplineFitter
//    (unit weights; error_variance < 0: fitFromGCV, else fitFromErrorVariance), ignoring the
//    file's <weights> and <coefficients>, and evaluates SimTK::Spline, i.e. Woltring's SPLDER,
//    which outside the data continues the natural spline's degree half_order-1 polynomial.
//
// The arithmetic below is done in the same order as in those sources so that results agree
// to the last bit; the code is written from the methods, not taken from them.
#include "osimskin/osim/function.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/osim/function_checks.hpp"

namespace osimskin::osim {

using function_checks::check_order;
using function_checks::check_points;
using function_checks::require_finite;

// Woltring (1986). With knots x_1..x_n (1-based below, as in the paper) and half order m, the
// natural spline of degree 2m-1 is s(t) = sum_j c_j N_j(t) in a B-spline basis whose values
// at the knots form the band matrix B (half width m-1), and whose penalty
// integral (s^(m))^2 is c^T E c with E of half width m (built from m-th divided differences).
// For a smoothing parameter p the coefficients solve (B + p E) c = y; the fit's quality is
// judged from the residual and from trace(p E (B + p E)^-1), the residual degrees of freedom,
// which needs only the central band of the inverse (Hutchinson & de Hoog). p is searched by
// doubling/halving from 1/el (el = the scale of E relative to B) and then by golden sections.

namespace {

// Band matrix, rows 1..n, diagonals -w..w; (i, l) is the element in row i, column i+l.
class Band {
 public:
  Band(int rows, int half_width)
      : w_(half_width), a_(static_cast<std::size_t>(rows) * static_cast<std::size_t>(2 * half_width + 1), 0.0) {}
  double& operator()(int i, int l) { return a_[index(i, l)]; }
  double operator()(int i, int l) const { return a_[index(i, l)]; }
  // Sum of absolute values, row by row, diagonals left to right.
  double abs_sum() const {
    double s = 0.0;
    for (double v : a_) s += std::abs(v);
    return s;
  }

 private:
  std::size_t index(int i, int l) const {
    return static_cast<std::size_t>(i - 1) * static_cast<std::size_t>(2 * w_ + 1) + static_cast<std::size_t>(l + w_);
  }
  int w_;
  std::vector<double> a_;
};

// The knot values of the basis (matrix B) built by the recurrence over orders 3..2m, with the
// natural-end modifications; returns the mean absolute row sum.
double knot_basis(int m, const std::vector<double>& xs, Band& basis) {
  const int n = static_cast<int>(xs.size());
  auto x = [&](int j) { return xs[static_cast<std::size_t>(j - 1)]; };
  if (m == 1) {
    for (int i = 1; i <= n; ++i) basis(i, 0) = 1.0;
    return 1.0;
  }
  std::vector<double> qs(static_cast<std::size_t>(2 * m));
  auto q = [&](int j) -> double& { return qs[static_cast<std::size_t>(j + m - 1)]; };  // j in 1-m..m
  for (int l = 1; l <= n; ++l) {
    std::fill(qs.begin(), qs.end(), 0.0);
    q(m - 1) = (l == 1 || l == n) ? 1.0 : 1 / (x(l + 1) - x(l - 1));
    const double arg = x(l);
    for (int i = 3; i <= 2 * m; ++i) {
      int ir = m + 1 - i;
      double v = q(ir);
      for (int j = l + 1; j <= i; ++j) {  // left end
        const double u = v;
        v = q(ir + 1);
        q(ir) = u + (x(j) - arg) * v;
        ++ir;
      }
      const int j1 = std::max(l - i + 1, 1);
      const int j2 = std::min(l - 1, n - i);
      for (int j = j1; j <= j2; ++j) {  // interior
        const double u = v;
        v = q(ir + 1);
        if (i < 2 * m) {
          const double xr = x(i + j);
          q(ir) = u + (v - u) * (xr - arg) / (xr - x(j));
        } else {
          q(ir) = (arg - x(j)) * u + (x(i + j) - arg) * v;
        }
        ++ir;
      }
      for (int j = n - i + 1; j <= l - 1; ++j) {  // right end
        const double u = v;
        v = q(ir + 1);
        q(ir) = (arg - x(j)) * u + v;
        ++ir;
      }
    }
    for (int j = 1 - m; j <= m - 1; ++j) {
      if (l + j >= 1 && l + j <= n) basis(l, j) = q(j);
    }
  }
  return basis.abs_sum() / n;
}

// The penalty matrix E: column j holds f_j times the divided-difference weights
// 1/prod_{s != r}(x_r - x_s) over the rows r of its window [max(1, j-m), min(n, j+m)], with
// f_j = (-1)^m (2m-1)! (times x_{j+m} - x_{j-m} in the interior, alternating in sign near the
// right end). Returns the mean absolute row sum.
double knot_penalty(int m, const std::vector<double>& xs, Band& penalty) {
  const int n = static_cast<int>(xs.size());
  auto x = [&](int j) { return xs[static_cast<std::size_t>(j - 1)]; };
  double f1 = -1.0;
  if (m != 1) {
    for (int i = 2; i <= m; ++i) f1 = -f1 * i;
    for (int i = m + 1; i <= 2 * m - 1; ++i) f1 *= i;
  }
  int first = 1;
  int past = m;
  for (int j = 1; j <= n; ++j) {
    double f;
    if (j > n - m) {
      f1 = -f1;
      f = f1;
    } else if (j < m + 1) {
      f = f1;
    } else {
      f = f1 * (x(j + m) - x(j - m));
    }
    if (j > m + 1) ++first;
    if (past < n) ++past;
    for (int r = first; r <= past; ++r) {
      double ff = f;
      const double xr = x(r);
      for (int s = first; s <= past; ++s) {
        if (s != r) ff /= xr - x(s);
      }
      penalty(r, j - r) = ff;
    }
  }
  return penalty.abs_sum() / n;
}

// In-place LU factorization of a band matrix (half width m) without pivoting: the unit lower
// factor's multipliers replace the lower band, U the diagonal and upper band.
void band_factor(Band& e, int m, int n) {
  for (int i = 1; i <= n; ++i) {
    double di = e(i, 0);
    const int mi = std::min(m, i - 1);
    if (mi >= 1) {
      for (int k = 1; k <= mi; ++k) di -= e(i, -k) * e(i - k, k);
      e(i, 0) = di;
    }
    const int lm = std::min(m, n - i);
    for (int l = 1; l <= lm; ++l) {
      double dl = e(i + l, -l);
      const int km = std::min(m - l, i - 1);
      if (km >= 1) {
        double du = e(i, l);
        for (int k = 1; k <= km; ++k) {
          du -= e(i, -k) * e(i - k, l + k);
          dl -= e(i + l, -l - k) * e(i - k, k);
        }
        e(i, l) = du;
      }
      e(i + l, -l) = dl / di;
    }
  }
}

// Solves L U c = y with the factors from band_factor (c, y: 0-based storage of 1-based rows).
void band_solve(const Band& e, const std::vector<double>& y, std::vector<double>& c, int m, int n) {
  auto C = [&](int i) -> double& { return c[static_cast<std::size_t>(i - 1)]; };
  C(1) = y[0];
  for (int i = 2; i <= n; ++i) {
    const int mi = std::min(m, i - 1);
    double d = y[static_cast<std::size_t>(i - 1)];
    for (int l = 1; l <= mi; ++l) d -= e(i, -l) * C(i - l);
    C(i) = d;
  }
  C(n) /= e(n, 0);
  for (int i = n - 1; i >= 1; --i) {
    const int mi = std::min(m, n - i);
    double d = C(i);
    for (int l = 1; l <= mi; ++l) d -= e(i, l) * C(i + l);
    C(i) = d / e(i, 0);
  }
}

// Replaces the factors in e by the central 2m+1 bands of the inverse matrix (backward
// recurrence of Hutchinson & de Hoog) and returns trace(P * inverse) for the band matrix P.
double band_inverse_trace(const Band& p, Band& e, int m, int n) {
  std::vector<double> up(static_cast<std::size_t>(m) + 1);
  std::vector<double> lo(static_cast<std::size_t>(m) + 1);
  e(n, 0) = 1 / e(n, 0);
  for (int i = n - 1; i >= 1; --i) {
    const int mi = std::min(m, n - i);
    double dd = 1 / e(i, 0);
    for (int k = 1; k <= mi; ++k) {
      up[static_cast<std::size_t>(k)] = e(i, k) * dd;
      lo[static_cast<std::size_t>(k)] = e(k + i, -k);
    }
    dd += dd;
    for (int j = mi; j >= 1; --j) {
      double du = 0.0;
      double dl = 0.0;
      for (int k = 1; k <= mi; ++k) {
        du -= up[static_cast<std::size_t>(k)] * e(i + k, j - k);
        dl -= lo[static_cast<std::size_t>(k)] * e(i + j, k - j);
      }
      e(i, j) = du;
      e(j + i, -j) = dl;
      dd -= up[static_cast<std::size_t>(j)] * dl + lo[static_cast<std::size_t>(j)] * du;
    }
    e(i, 0) = dd / 2;
  }
  double trace = 0.0;
  for (int i = 1; i <= n; ++i) {
    for (int k = -std::min(m, i - 1); k <= std::min(m, n - i); ++k) trace += p(i, k) * e(k + i, -k);
  }
  return trace;
}

struct GcvFit {
  std::vector<double> c;
  double p;
};

// mode 2: minimise the generalized cross-validation criterion; mode 3: minimise the
// mean-squared-error estimate for a known error variance `variance`.
GcvFit gcv_fit(int m, const std::vector<double>& xs, const std::vector<double>& ys, int mode, double variance) {
  const int n = static_cast<int>(xs.size());
  constexpr double eps = 1e-15;
  constexpr double golden = 1.618033983;
  Band basis(n, m - 1);
  Band penalty(n, m);
  const double basis_scale = knot_basis(m, xs, basis);
  const double el = knot_penalty(m, xs, penalty) / basis_scale;

  Band system(n, m);
  std::vector<double> c(static_cast<std::size_t>(n));
  double used_p = 0.0;  // the smoothing parameter of the latest fit; 0 at the interpolating clamp
  auto criterion = [&](double p) {
    double dp = p;
    used_p = p;
    const double pel = p * el;
    if (pel < eps) {
      dp = eps / el;
      used_p = 0.0;
    }
    if (pel * eps > 1) {
      dp = 1 / (el * eps);
      used_p = dp;
    }
    for (int i = 1; i <= n; ++i) {
      for (int l = -std::min(m, i - 1); l <= std::min(m, n - i); ++l) {
        system(i, l) = (std::abs(l) == m) ? dp * penalty(i, l) : basis(i, l) + dp * penalty(i, l);
      }
    }
    band_factor(system, m, n);
    band_solve(system, ys, c, m, n);
    const double trn = band_inverse_trace(penalty, system, m, n) * dp / n;
    double esn = 0.0;
    for (int i = 1; i <= n; ++i) {
      double dt = -ys[static_cast<std::size_t>(i - 1)];
      for (int l = -std::min(m - 1, i - 1); l <= std::min(m - 1, n - i); ++l) {
        dt += basis(i, l) * c[static_cast<std::size_t>(i + l - 1)];
      }
      esn += dt * dt;
    }
    esn /= n;
    if (mode == 2) return esn / trn / trn;
    return esn - variance * (trn * 2 - 1);
  };

  double r1 = 1 / el;
  double r2 = r1 * 2;
  double gf2 = criterion(r2);
  bool bracketed = true;
  for (;;) {  // halve p while the criterion does not grow
    const double gf1 = criterion(r1);
    if (gf1 > gf2) break;
    if (used_p <= 0) {
      bracketed = false;
      break;
    }
    r2 = r1;
    gf2 = gf1;
    r1 /= 2.;
  }
  if (bracketed) {
    double r3 = r2 * 2;
    double gf3 = 0.0;
    bool rising = false;
    for (;;) {  // double p while the criterion does not grow
      gf3 = criterion(r3);
      if (gf3 > gf2) {
        rising = true;
        break;
      }
      if (used_p >= 999999999999999.88) break;
      // Simbody keeps doubling forever when the upper clamp 1/(el*eps) lies below 1e15 and
      // the criterion stays flat; stop once p has overflowed instead.
      if (!std::isfinite(r3)) break;
      r2 = r3;
      gf2 = gf3;
      r3 *= 2.;
    }
    if (rising) {  // golden-section search in [r1, r3]
      r2 = r3;
      gf2 = gf3;
      double alpha = (r2 - r1) / golden;
      double r4 = r1 + alpha;
      r3 = r2 - alpha;
      gf3 = criterion(r3);
      double gf4 = criterion(r4);
      for (;;) {
        if (gf3 <= gf4) {
          r2 = r4;
          gf2 = gf4;
          const double err = (r2 - r1) / (r1 + r2);
          if (err * err + 1 == 1 || err <= 1e-6) break;
          r4 = r3;
          gf4 = gf3;
          alpha /= golden;
          r3 = r2 - alpha;
          gf3 = criterion(r3);
        } else {
          r1 = r3;
          const double err = (r2 - r1) / (r1 + r2);
          if (err * err + 1 == 1 || err <= 1e-6) break;
          r3 = r4;
          gf3 = gf4;
          alpha /= golden;
          r4 = r1 + alpha;
          gf4 = criterion(r4);
        }
      }
      r1 = (r1 + r2) / 2;
    }
  }
  criterion(r1);
  return {std::move(c), used_p};
}

}  // namespace

GCVSpline::GCVSpline(int half_order, double error_variance, std::vector<double> x, std::vector<double> y)
    : m_(half_order), error_variance_(error_variance), x_(std::move(x)), y_(std::move(y)) {
  if (half_order < 1 || half_order > max_half_order) {
    throw std::invalid_argument(
        fmt::format("<half_order> must be 1..{} (degree 2*half_order-1), got {}", max_half_order, half_order));
  }
  require_finite("<error_variance>", error_variance);
  check_points(x_, y_, static_cast<std::size_t>(2 * half_order));
  auto fit = gcv_fit(m_, x_, y_, error_variance < 0.0 ? 2 : 3, error_variance);
  c_ = std::move(fit.c);
  p_ = fit.p;
}

std::size_t GCVSpline::interval_of(double t) const {
  // The l with x_l <= t < x_{l+1} (1-based; 0 below the data, n from the last knot on).
  return static_cast<std::size_t>(std::upper_bound(x_.begin(), x_.end(), t) - x_.begin());
}

// Woltring's SPLDER: the order-th derivative at t from the 2m B-spline coefficients that act on
// interval l (zero beyond the natural ends), by differencing the coefficients `order` times and
// then running the de Boor-Cox recurrence; outside the data the recurrence degenerates into the
// end polynomial of degree m-1.
double GCVSpline::splder(int order, double t, std::size_t interval) const {
  const int m = m_;
  const int n = static_cast<int>(x_.size());
  const int m2 = 2 * m;
  const int k = m2 - order;
  if (k < 1) return 0.0;
  const int l = static_cast<int>(interval);
  auto x = [&](int j) { return x_[static_cast<std::size_t>(j - 1)]; };
  std::array<double, 2 * max_half_order + 1> q{};  // q[1..2m]
  for (int r = 1; r <= m2; ++r) {
    const int j = l + r;
    q[static_cast<std::size_t>(r)] = (j >= m + 1 && j <= n + m) ? c_[static_cast<std::size_t>(j - m - 1)] : 0.0;
  }
  auto Q = [&](int j) -> double& { return q[static_cast<std::size_t>(j)]; };
  if (order > 0) {
    int jl = l + 1 - m2;
    const int ml = m2 - l;
    int ii = n - m2;
    for (int i = 1; i <= order; ++i) {
      ++jl;
      ++ii;
      const int j1 = std::max(1, jl);
      const int j2 = std::min(l, ii);
      const int mi = m2 - i;
      for (int j = j2; j >= j1; --j) {
        const int jm = ml + j;
        Q(jm) = (Q(jm) - Q(jm - 1)) / (x(j + mi) - x(j));
      }
      if (jl < 1) {
        for (int j = ml; j >= i + 1; --j) Q(j) = -Q(j - 1);
      }
    }
    for (int j = 1; j <= k; ++j) Q(j) = Q(j + order);
  }
  for (int i = 1; i <= k - 1; ++i) {
    const int nki = n - k + i;
    const int ki = k - i;
    int ir = k;
    int jj = l;
    for (int j = nki + 1; j <= l; ++j) {  // beyond the right end
      Q(ir) = Q(ir - 1) + (t - x(jj)) * Q(ir);
      --jj;
      --ir;
    }
    const int lk1i = l - k + 1 + i;
    const int j1 = std::max(1, lk1i);
    const int j2 = std::min(l, nki);
    for (int j = j1; j <= j2; ++j) {
      const double xjki = x(jj + ki);
      const double z = Q(ir);
      Q(ir) = z + (xjki - t) * (Q(ir - 1) - z) / (xjki - x(jj));
      --ir;
      --jj;
    }
    if (lk1i <= 0) {  // beyond the left end
      jj = ki;
      for (int j = 1; j <= 1 - lk1i; ++j) {
        Q(ir) += (x(jj) - t) * Q(ir - 1);
        --jj;
        --ir;
      }
    }
  }
  double z = Q(k);
  if (order > 0) {
    for (int j = k; j <= m2 - 1; ++j) z *= j;
  }
  return z;
}

double GCVSpline::value(double t) const {
  if (std::isnan(t)) return t;
  return splder(0, t, interval_of(t));
}

double GCVSpline::derivative(double t, int order) const {
  check_order(order);
  if (std::isnan(t)) return t;
  return splder(order, t, interval_of(t));
}

FunctionJet GCVSpline::jet(double t) const {
  if (std::isnan(t)) return {t, t, t};
  const std::size_t l = interval_of(t);
  return {splder(0, t, l), splder(1, t, l), splder(2, t, l)};
}

std::unique_ptr<Function> GCVSpline::clone() const { return std::make_unique<GCVSpline>(*this); }

}  // namespace osimskin::osim
