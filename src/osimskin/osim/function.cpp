// OpenSim's one-argument functions. What OpenSim does, and where it says so (opensim-core
// OpenSim/Common/, Simbody SimTKcommon Function.h and SimTKmath Spline/SplineFitter/gcvspl):
//
//  - SimmSpline.cpp: Forsythe, Malcolm & Moler (1977) SPLINE/SEVAL. Interval widths are
//    max(1e-7, x[i+1]-x[i]). Below x[0]: y[0] + (x-x[0]) b[0]; above x[n-1]: y[n-1] +
//    (x-x[n-1]) b[n-1] (b = the spline's slope at that knot); first derivative there b, second
//    0. Within 2e-13 of an end knot (inside the range): value y, slope b, second derivative
//    2c (the end cubic's). Two points: the line. One point: OpenSim computes no coefficients and
//    returns NaN, so it is refused here. Three points: the end conditions are sigma0 = sigma1 =
//    sigma2, i.e. the parabola through the three points.
//  - PiecewiseLinearFunction.cpp: slopes over max(1e-7, dx), the last slope repeated;
//    extrapolates with the end slopes; second derivative 0. One point: constant.
//  - PiecewiseConstantFunction.cpp: y[0] up to (and within 2e-13 of) x[0], y[n-1] from x[n-1];
//    inside, the bisection's interval k gives y[k].
//  - The three use the same bisection (lo=0, hi=n; mid=(lo+hi)/2; t<x[mid]: hi=mid;
//    t>x[mid+1]: lo=mid; else stop). It is replicated here because at an interior knot it
//    stops at the left or the right interval depending on the path, which changes the value of
//    a PiecewiseConstantFunction and the last bits of the others.
//  - LinearFunction, Constant, PolynomialFunction, StepFunction hand over to
//    SimTK::Function::{Linear, Constant, Polynomial, Step}; Sine.h and MultiplierFunction.cpp
//    evaluate themselves (MultiplierFunction: inner * scale, also for derivatives).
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
#include <numbers>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "osimskin/io/xml.hpp"

namespace osimskin::osim {

namespace {

constexpr double kTinyInterval = 0.0000001;       // OpenSim's TINY_NUMBER
constexpr double kKnotRoundoff = 0.0000000000002;  // OpenSim's ROUNDOFF_ERROR

void check_order(int order) {
  if (order != 1 && order != 2) {
    throw std::invalid_argument(fmt::format("derivative order must be 1 or 2, got {}", order));
  }
}

void require_finite(const char* what, double v) {
  if (!std::isfinite(v)) throw std::invalid_argument(fmt::format("{} must be a finite number, got {}", what, v));
}

// x and y of equal length, at least min_points, all finite, x strictly increasing.
void check_points(const std::vector<double>& x, const std::vector<double>& y, std::size_t min_points) {
  if (x.size() != y.size()) {
    throw std::invalid_argument(
        fmt::format("<x> has {} values but <y> has {}: they must have the same length", x.size(), y.size()));
  }
  if (x.size() < min_points) {
    throw std::invalid_argument(fmt::format("needs at least {} points, got {}", min_points, x.size()));
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) throw std::invalid_argument(fmt::format("x[{}] = {} is not a finite number", i, x[i]));
    if (!std::isfinite(y[i])) throw std::invalid_argument(fmt::format("y[{}] = {} is not a finite number", i, y[i]));
    if (i > 0 && !(x[i - 1] < x[i])) {
      throw std::invalid_argument(fmt::format(
          "<x> must be strictly increasing, but x[{}] = {} is followed by x[{}] = {}", i - 1, x[i - 1], i, x[i]));
    }
  }
}

// OpenSim's bisection; requires n >= 3 and, for a meaningful answer, x[0] < t < x[n-1]
// (for NaN it stops at once at n/2, as OpenSim's does). Returns k with x[k] <= t <= x[k+1].
std::size_t bisect(const std::vector<double>& x, double t) {
  std::size_t lo = 0;
  std::size_t hi = x.size();
  for (;;) {
    const std::size_t mid = (lo + hi) / 2;
    if (t < x[mid]) {
      hi = mid;
    } else if (t > x[mid + 1]) {
      lo = mid;
    } else {
      return mid;
    }
  }
}

// The interval for a point strictly inside (x[0], x[n-1]) that is not within the roundoff of
// an end: with two points there is only interval 0.
std::size_t interior_interval(const std::vector<double>& x, double t) { return x.size() < 3 ? 0 : bisect(x, t); }

bool near(double a, double b) { return std::abs(a - b) <= kKnotRoundoff; }

}  // namespace

// --- Function -------------------------------------------------------------------------------

Function::~Function() = default;

FunctionJet Function::jet(double x) const { return {value(x), derivative(x, 1), derivative(x, 2)}; }

// --- Constant -------------------------------------------------------------------------------

Constant::Constant(double value) : value_(value) { require_finite("<value>", value); }
double Constant::value(double) const { return value_; }
double Constant::derivative(double, int order) const {
  check_order(order);
  return 0.0;
}
FunctionJet Constant::jet(double) const { return {value_, 0.0, 0.0}; }
std::unique_ptr<Function> Constant::clone() const { return std::make_unique<Constant>(*this); }

// --- LinearFunction -------------------------------------------------------------------------

LinearFunction::LinearFunction(double slope, double intercept) : slope_(slope), intercept_(intercept) {
  require_finite("the slope", slope);
  require_finite("the intercept", intercept);
}
double LinearFunction::value(double x) const {
  // SimTK::Function::Linear: 0 + x*slope, then + intercept.
  double v = 0.0;
  v += x * slope_;
  v += intercept_;
  return v;
}
double LinearFunction::derivative(double, int order) const {
  check_order(order);
  return order == 1 ? slope_ : 0.0;
}
FunctionJet LinearFunction::jet(double x) const { return {value(x), slope_, 0.0}; }
std::unique_ptr<Function> LinearFunction::clone() const { return std::make_unique<LinearFunction>(*this); }

// --- PolynomialFunction ---------------------------------------------------------------------

PolynomialFunction::PolynomialFunction(std::vector<double> coefficients) : c_(std::move(coefficients)) {
  if (c_.empty()) throw std::invalid_argument("needs at least one coefficient");
  for (double v : c_) require_finite("every coefficient", v);
}
double PolynomialFunction::value(double x) const {
  double v = 0.0;  // Horner, highest order first
  for (double c : c_) v = v * x + c;
  return v;
}
double PolynomialFunction::derivative(double x, int order) const {
  check_order(order);
  // Differentiate term by term while running Horner's scheme: the coefficient of x^(p-i)
  // picks up (p-i)(p-i-1)...(p-i-order+1).
  const int degree = static_cast<int>(c_.size()) - 1;
  double v = 0.0;
  for (int i = 0; i <= degree - order; ++i) {
    double c = c_[static_cast<std::size_t>(i)];
    for (int j = 0; j < order; ++j) c *= degree - i - j;
    v = v * x + c;
  }
  return v;
}
std::unique_ptr<Function> PolynomialFunction::clone() const { return std::make_unique<PolynomialFunction>(*this); }

// --- SimmSpline -----------------------------------------------------------------------------

SimmSpline::SimmSpline(std::vector<double> x, std::vector<double> y) : x_(std::move(x)), y_(std::move(y)) {
  check_points(x_, y_, 2);
  const std::size_t n = x_.size();
  b_.assign(n, 0.0);
  c_.assign(n, 0.0);
  d_.assign(n, 0.0);
  auto& b = b_;
  auto& c = c_;
  auto& d = d_;
  const auto& xs = x_;
  const auto& ys = y_;
  if (n == 2) {
    const double h = std::max(kTinyInterval, xs[1] - xs[0]);
    b[0] = b[1] = (ys[1] - ys[0]) / h;
    return;
  }
  // FMM: unknowns sigma_i = s''(x_i)/6 from the tridiagonal system
  //   h_{i-1} sigma_{i-1} + 2(h_{i-1}+h_i) sigma_i + h_i sigma_{i+1} = slope_i - slope_{i-1},
  // closed by -h_0 sigma_0 + h_0 sigma_1 = h_0^2 f[x0..x3] (and its mirror at the far end),
  // i.e. the spline's third derivative at each end equals that of the cubic through the four
  // end points. While setting up, d holds the widths h, b the diagonal, c the right side.
  const std::size_t last = n - 1;
  d[0] = std::max(kTinyInterval, xs[1] - xs[0]);
  c[1] = (ys[1] - ys[0]) / d[0];
  for (std::size_t i = 1; i < last; ++i) {
    d[i] = std::max(kTinyInterval, xs[i + 1] - xs[i]);
    b[i] = 2.0 * (d[i - 1] + d[i]);
    c[i + 1] = (ys[i + 1] - ys[i]) / d[i];
    c[i] = c[i + 1] - c[i];
  }
  b[0] = -d[0];
  b[last] = -d[last - 1];
  c[0] = 0.0;
  c[last] = 0.0;
  if (n > 3) {
    const double w31 = std::max(kTinyInterval, xs[3] - xs[1]);
    const double w20 = std::max(kTinyInterval, xs[2] - xs[0]);
    const double wl2 = std::max(kTinyInterval, xs[last] - xs[n - 3]);
    const double wl3 = std::max(kTinyInterval, xs[last - 1] - xs[n - 4]);
    const double w30 = std::max(kTinyInterval, xs[3] - xs[0]);
    const double wl4 = std::max(kTinyInterval, xs[last] - xs[n - 4]);
    c[0] = c[2] / w31 - c[1] / w20;
    c[last] = c[last - 1] / wl2 - c[n - 3] / wl3;
    c[0] = c[0] * d[0] * d[0] / w30;
    c[last] = -c[last] * d[last - 1] * d[last - 1] / wl4;
  }
  // Gaussian elimination without pivoting (the system is diagonally dominant inside).
  for (std::size_t i = 1; i < n; ++i) {
    const double t = d[i - 1] / b[i - 1];
    b[i] -= t * d[i - 1];
    c[i] -= t * c[i - 1];
  }
  c[last] /= b[last];
  for (std::size_t i = last; i-- > 0;) c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
  // Power-form coefficients on each interval.
  b[last] = (ys[last] - ys[last - 1]) / d[last - 1] + d[last - 1] * (c[last - 1] + 2.0 * c[last]);
  for (std::size_t i = 0; i < last; ++i) {
    b[i] = (ys[i + 1] - ys[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
    d[i] = (c[i + 1] - c[i]) / d[i];
    c[i] *= 3.0;
  }
  c[last] *= 3.0;
  d[last] = d[last - 1];
}

double SimmSpline::value(double t) const {
  const std::size_t last = x_.size() - 1;
  if (t < x_[0]) return y_[0] + (t - x_[0]) * b_[0];
  if (t > x_[last]) return y_[last] + (t - x_[last]) * b_[last];
  if (near(t, x_[0])) return y_[0];
  if (near(t, x_[last])) return y_[last];
  const std::size_t k = interior_interval(x_, t);
  const double dx = t - x_[k];
  return y_[k] + dx * (b_[k] + dx * (c_[k] + dx * d_[k]));
}

double SimmSpline::derivative(double t, int order) const {
  check_order(order);
  const std::size_t last = x_.size() - 1;
  if (t < x_[0]) return order == 1 ? b_[0] : 0.0;
  if (t > x_[last]) return order == 1 ? b_[last] : 0.0;
  if (near(t, x_[0])) return order == 1 ? b_[0] : 2.0 * c_[0];
  if (near(t, x_[last])) return order == 1 ? b_[last] : 2.0 * c_[last];
  const std::size_t k = interior_interval(x_, t);
  const double dx = t - x_[k];
  if (order == 1) return b_[k] + dx * (2.0 * c_[k] + 3.0 * dx * d_[k]);
  return 2.0 * c_[k] + 6.0 * dx * d_[k];
}

FunctionJet SimmSpline::jet(double t) const {
  const std::size_t last = x_.size() - 1;
  if (t < x_[0]) return {y_[0] + (t - x_[0]) * b_[0], b_[0], 0.0};
  if (t > x_[last]) return {y_[last] + (t - x_[last]) * b_[last], b_[last], 0.0};
  if (near(t, x_[0])) return {y_[0], b_[0], 2.0 * c_[0]};
  if (near(t, x_[last])) return {y_[last], b_[last], 2.0 * c_[last]};
  const std::size_t k = interior_interval(x_, t);
  const double dx = t - x_[k];
  return {y_[k] + dx * (b_[k] + dx * (c_[k] + dx * d_[k])), b_[k] + dx * (2.0 * c_[k] + 3.0 * dx * d_[k]),
          2.0 * c_[k] + 6.0 * dx * d_[k]};
}

std::unique_ptr<Function> SimmSpline::clone() const { return std::make_unique<SimmSpline>(*this); }

// --- PiecewiseLinearFunction ----------------------------------------------------------------

PiecewiseLinearFunction::PiecewiseLinearFunction(std::vector<double> x, std::vector<double> y)
    : x_(std::move(x)), y_(std::move(y)) {
  check_points(x_, y_, 1);
  const std::size_t n = x_.size();
  slope_.assign(n, 0.0);
  if (n == 1) return;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    slope_[i] = (y_[i + 1] - y_[i]) / std::max(kTinyInterval, x_[i + 1] - x_[i]);
  }
  slope_[n - 1] = slope_[n - 2];
}

double PiecewiseLinearFunction::value(double t) const {
  const std::size_t last = x_.size() - 1;
  if (t < x_[0]) return y_[0] + (t - x_[0]) * slope_[0];
  if (t > x_[last]) return y_[last] + (t - x_[last]) * slope_[last];
  if (near(t, x_[0])) return y_[0];
  if (near(t, x_[last])) return y_[last];
  const std::size_t k = interior_interval(x_, t);
  return y_[k] + (t - x_[k]) * slope_[k];
}

double PiecewiseLinearFunction::derivative(double t, int order) const {
  check_order(order);
  if (order == 2) return 0.0;
  const std::size_t last = x_.size() - 1;
  if (t < x_[0] || near(t, x_[0])) return slope_[0];
  if (t > x_[last] || near(t, x_[last])) return slope_[last];
  return slope_[interior_interval(x_, t)];
}

std::unique_ptr<Function> PiecewiseLinearFunction::clone() const {
  return std::make_unique<PiecewiseLinearFunction>(*this);
}

// --- PiecewiseConstantFunction --------------------------------------------------------------

PiecewiseConstantFunction::PiecewiseConstantFunction(std::vector<double> x, std::vector<double> y)
    : x_(std::move(x)), y_(std::move(y)) {
  check_points(x_, y_, 1);
}

double PiecewiseConstantFunction::value(double t) const {
  if (std::isnan(t)) return t;  // OpenSim would return some y[k]; a NaN coordinate stays visible
  const std::size_t last = x_.size() - 1;
  if (t < x_[0] || near(t, x_[0])) return y_[0];
  if (t > x_[last] || near(t, x_[last])) return y_[last];
  return y_[interior_interval(x_, t)];
}

double PiecewiseConstantFunction::derivative(double, int order) const {
  check_order(order);
  return 0.0;
}

std::unique_ptr<Function> PiecewiseConstantFunction::clone() const {
  return std::make_unique<PiecewiseConstantFunction>(*this);
}

// --- GCVSpline ------------------------------------------------------------------------------
//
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
    throw std::invalid_argument(fmt::format("<half_order> must be 1..{} (degree 2*half_order-1), got {}",
                                            max_half_order, half_order));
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

// --- MultiplierFunction ---------------------------------------------------------------------

MultiplierFunction::MultiplierFunction(std::unique_ptr<Function> inner, double scale)
    : inner_(std::move(inner)), scale_(scale) {
  if (!inner_) throw std::invalid_argument("a MultiplierFunction needs an inner function");
  require_finite("<scale>", scale);
}
MultiplierFunction::MultiplierFunction(const MultiplierFunction& other)
    : Function(other), inner_(other.inner_->clone()), scale_(other.scale_) {}
MultiplierFunction& MultiplierFunction::operator=(const MultiplierFunction& other) {
  if (this != &other) {
    inner_ = other.inner_->clone();
    scale_ = other.scale_;
  }
  return *this;
}
double MultiplierFunction::value(double x) const { return inner_->value(x) * scale_; }
double MultiplierFunction::derivative(double x, int order) const { return inner_->derivative(x, order) * scale_; }
FunctionJet MultiplierFunction::jet(double x) const {
  const FunctionJet j = inner_->jet(x);
  return {j.value * scale_, j.first * scale_, j.second * scale_};
}
std::unique_ptr<Function> MultiplierFunction::clone() const { return std::make_unique<MultiplierFunction>(*this); }

// --- Sine -----------------------------------------------------------------------------------

Sine::Sine(double amplitude, double omega, double phase, double offset)
    : amplitude_(amplitude), omega_(omega), phase_(phase), offset_(offset) {
  require_finite("<amplitude>", amplitude);
  require_finite("<omega>", omega);
  require_finite("<phase>", phase);
  require_finite("<offset>", offset);
}
double Sine::value(double x) const { return amplitude_ * std::sin(omega_ * x + phase_) + offset_; }
double Sine::derivative(double x, int order) const {
  check_order(order);
  // OpenSim's Sine.h: A w^n sin(w x + phase + n pi/2).
  return amplitude_ * std::pow(omega_, order) * std::sin(omega_ * x + phase_ + order * std::numbers::pi / 2);
}
std::unique_ptr<Function> Sine::clone() const { return std::make_unique<Sine>(*this); }

// --- StepFunction ---------------------------------------------------------------------------

StepFunction::StepFunction(double start_time, double end_time, double start_value, double end_value)
    : x0_(start_time), x1_(end_time), y0_(start_value), y1_(end_value) {
  require_finite("<transition_start_time>", start_time);
  require_finite("<transition_end_time>", end_time);
  require_finite("<start_value>", start_value);
  require_finite("<end_value>", end_value);
  if (start_time == end_time) {
    throw std::invalid_argument(fmt::format(
        "<transition_start_time> and <transition_end_time> are both {}: the transition must have a length",
        start_time));
  }
  inv_range_ = 1 / (x1_ - x0_);
  sign_ = inv_range_ > 0 ? 1.0 : -1.0;
}

namespace {
double step_fraction(double x0, double inv_range, double x) {
  double s = (x - x0) * inv_range;
  if (s < 0.0) {
    s = 0.0;
  } else if (s > 1.0) {
    s = 1.0;
  }
  return s;
}
}  // namespace

double StepFunction::value(double x) const {
  if ((x - x0_) * sign_ <= 0) return y0_;
  if ((x - x1_) * sign_ >= 0) return y1_;
  const double s = step_fraction(x0_, inv_range_, x);
  const double f = s * s * s * (10 + s * (6 * s - 15));  // 10s^3 - 15s^4 + 6s^5
  return y0_ + f * (y1_ - y0_);
}

double StepFunction::derivative(double x, int order) const {
  check_order(order);
  if ((x - x0_) * sign_ <= 0) return 0.0;
  if ((x - x1_) * sign_ >= 0) return 0.0;
  const double s = step_fraction(x0_, inv_range_, x);
  if (order == 1) {
    const double ss1 = s * (s - 1);
    return inv_range_ * (30 * ss1 * ss1) * (y1_ - y0_);  // 30s^2 - 60s^3 + 30s^4
  }
  return inv_range_ * inv_range_ * (60 * s * (1 + s * (2 * s - 3))) * (y1_ - y0_);  // 60s - 180s^2 + 120s^3
}

std::unique_ptr<Function> StepFunction::clone() const { return std::make_unique<StepFunction>(*this); }

// --- Reading --------------------------------------------------------------------------------

namespace {

// Every Function type OpenSim registers (opensim-core: Common/RegisterTypes_osimCommon.cpp with
// the renamed NaturalCubicSpline/natCubicSpline, and Actuators' muscle curves).
constexpr std::array<std::string_view, 19> kOpenSimFunctionTypes = {
    "Constant",          "LinearFunction",          "PolynomialFunction",
    "SimmSpline",        "NaturalCubicSpline",      "natCubicSpline",
    "GCVSpline",         "PiecewiseLinearFunction", "PiecewiseConstantFunction",
    "MultiplierFunction", "Sine",                   "StepFunction",
    "MultivariatePolynomialFunction", "ExpressionBasedFunction", "ActiveForceLengthCurve",
    "FiberForceLengthCurve", "ForceVelocityCurve",  "ForceVelocityInverseCurve",
    "TendonForceLengthCurve"};

std::string supported_list() {
  std::string out;
  for (auto t : supported_function_types()) {
    if (!out.empty()) out += ", ";
    out += t;
  }
  return out;
}

std::vector<double> required_numbers(const xml::Document& doc, pugi::xml_node e, const char* child) {
  const auto c = e.child(child);
  if (!c) xml::fail(doc, e, fmt::format("<{}> is missing its <{}> element", e.name(), child));
  auto values = xml::doubles_of(doc, c);
  if (values.empty()) xml::fail(doc, c, fmt::format("<{}> of <{}> holds no numbers", child, e.name()));
  return values;
}

// A numeric list property with a default when the element is absent.
std::vector<double> numbers_or(const xml::Document& doc, pugi::xml_node e, const char* child,
                               std::vector<double> fallback) {
  const auto c = e.child(child);
  if (!c) return fallback;
  auto values = xml::doubles_of(doc, c);
  if (values.empty()) xml::fail(doc, c, fmt::format("<{}> of <{}> holds no numbers", child, e.name()));
  return values;
}

std::unique_ptr<Function> read_known(const xml::Document& doc, pugi::xml_node e, std::string_view type) {
  if (type == "Constant") return std::make_unique<Constant>(xml::child_double(doc, e, "value", 0.0));
  if (type == "LinearFunction") {
    const auto c = numbers_or(doc, e, "coefficients", {1.0, 0.0});
    if (c.size() != 2) {
      xml::fail(doc, e.child("coefficients"),
                fmt::format("a LinearFunction takes 2 coefficients (slope intercept), got {}", c.size()));
    }
    return std::make_unique<LinearFunction>(c[0], c[1]);
  }
  if (type == "PolynomialFunction") {
    return std::make_unique<PolynomialFunction>(numbers_or(doc, e, "coefficients", {1.0}));
  }
  if (type == "SimmSpline" || type == "NaturalCubicSpline" || type == "natCubicSpline") {
    return std::make_unique<SimmSpline>(required_numbers(doc, e, "x"), required_numbers(doc, e, "y"));
  }
  if (type == "PiecewiseLinearFunction") {
    return std::make_unique<PiecewiseLinearFunction>(required_numbers(doc, e, "x"), required_numbers(doc, e, "y"));
  }
  if (type == "PiecewiseConstantFunction") {
    return std::make_unique<PiecewiseConstantFunction>(required_numbers(doc, e, "x"), required_numbers(doc, e, "y"));
  }
  if (type == "GCVSpline") {
    // <weights> and <coefficients> are not read: OpenSim refits with unit weights.
    const int half_order = xml::child_int(doc, e, "half_order", 0);
    const double variance = xml::child_double(doc, e, "error_variance", 0.0);
    return std::make_unique<GCVSpline>(half_order, variance, required_numbers(doc, e, "x"),
                                       required_numbers(doc, e, "y"));
  }
  if (type == "MultiplierFunction") {
    const auto inner = find_function_element(doc, e, "function");
    if (!inner) {
      xml::fail(doc, e,
                "a MultiplierFunction needs its inner function, as <function><SimmSpline>...</SimmSpline></function> "
                "or <SimmSpline name=\"function\">...</SimmSpline>");
    }
    auto f = read_function(doc, inner);
    return std::make_unique<MultiplierFunction>(std::move(f), xml::child_double(doc, e, "scale", 1.0));
  }
  if (type == "Sine") {
    return std::make_unique<Sine>(xml::child_double(doc, e, "amplitude", 1.0), xml::child_double(doc, e, "omega", 1.0),
                                  xml::child_double(doc, e, "phase", 0.0), xml::child_double(doc, e, "offset", 0.0));
  }
  if (type == "StepFunction") {
    return std::make_unique<StepFunction>(
        xml::child_double(doc, e, "transition_start_time", 0.99), xml::child_double(doc, e, "transition_end_time", 1.01),
        xml::child_double(doc, e, "start_value", 0.0), xml::child_double(doc, e, "end_value", 1.0));
  }
  return nullptr;
}

}  // namespace

bool is_function_type(std::string_view tag) {
  return std::find(kOpenSimFunctionTypes.begin(), kOpenSimFunctionTypes.end(), tag) != kOpenSimFunctionTypes.end();
}

const std::vector<std::string_view>& supported_function_types() {
  static const std::vector<std::string_view> types = {
      "Constant",      "LinearFunction", "PolynomialFunction", "SimmSpline",
      "NaturalCubicSpline", "natCubicSpline", "PiecewiseLinearFunction", "PiecewiseConstantFunction",
      "GCVSpline",     "MultiplierFunction", "Sine",           "StepFunction"};
  return types;
}

std::unique_ptr<Function> read_function(const xml::Document& doc, pugi::xml_node e) {
  if (!e || e.type() != pugi::node_element) throw std::invalid_argument("read_function: not an XML element");
  const std::string_view type = e.name();
  if (const auto file = e.attribute("file"); file && *file.value()) {
    xml::fail(doc, e,
              fmt::format("<{}> is to be read from the file \"{}\", which osimskin does not support; put the "
                          "function into this file",
                          type, file.value()));
  }
  std::unique_ptr<Function> f;
  try {
    f = read_known(doc, e, type);
  } catch (const std::invalid_argument& error) {
    xml::fail(doc, e, fmt::format("<{}>: {}", type, error.what()));
  }
  if (f) return f;
  if (is_function_type(type)) {
    xml::fail(doc, e,
              fmt::format("<{}> is an OpenSim function that osimskin does not evaluate (supported: {})", type,
                          supported_list()));
  }
  xml::fail(doc, e, fmt::format("unknown function type <{}> (supported: {})", type, supported_list()));
}

pugi::xml_node find_function_element(const xml::Document& doc, pugi::xml_node owner, const char* property) {
  const std::string_view prop(property);
  // (1) <property><Function/></property>
  for (auto c = owner.first_child(); c; c = c.next_sibling()) {
    if (c.type() != pugi::node_element || prop != c.name()) continue;
    for (auto f = c.first_child(); f; f = f.next_sibling()) {
      if (f.type() == pugi::node_element) return f;
    }
    return {};
  }
  // (2) <Function name="property"/>
  for (auto c = owner.first_child(); c; c = c.next_sibling()) {
    if (c.type() != pugi::node_element || prop != c.attribute("name").value()) continue;
    if (!is_function_type(c.name())) {
      xml::fail(doc, c,
                fmt::format("<{}> is named \"{}\" where a function is expected, but {} is not a function type "
                            "(supported: {})",
                            c.name(), prop, c.name(), supported_list()));
    }
    return c;
  }
  // (3) an unnamed function element
  for (auto c = owner.first_child(); c; c = c.next_sibling()) {
    if (c.type() == pugi::node_element && *c.attribute("name").value() == '\0' && is_function_type(c.name())) return c;
  }
  return {};
}

std::unique_ptr<Function> read_function_property(const xml::Document& doc, pugi::xml_node owner,
                                                 const char* property) {
  const auto e = find_function_element(doc, owner, property);
  if (!e) return nullptr;
  return read_function(doc, e);
}

std::unique_ptr<Function> scaled(std::unique_ptr<Function> f, double factor) {
  if (!f) throw std::invalid_argument("scaled: no function");
  if (auto* m = dynamic_cast<MultiplierFunction*>(f.get())) {
    m->set_scale(m->scale() * factor);
    return f;
  }
  return std::make_unique<MultiplierFunction>(std::move(f), factor);
}

}  // namespace osimskin::osim
