// OpenSim's one-argument functions but GCVSpline (gcv_spline.cpp); reading them from XML is in
// function_xml.cpp. What OpenSim does, and where it says so (opensim-core OpenSim/Common/,
// Simbody SimTKcommon Function.h):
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
//
// The arithmetic below is done in the same order as in those sources so that results agree
// to the last bit; the code is written from the methods, not taken from them.
#include "osimskin/osim/function.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/osim/function_checks.hpp"

namespace osimskin::osim {

namespace function_checks {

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

}  // namespace function_checks

using function_checks::check_order;
using function_checks::check_points;
using function_checks::require_finite;

namespace {

constexpr double kTinyInterval = 0.0000001;        // OpenSim's TINY_NUMBER
constexpr double kKnotRoundoff = 0.0000000000002;  // OpenSim's ROUNDOFF_ERROR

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
    throw std::invalid_argument(
        fmt::format("<transition_start_time> and <transition_end_time> are both {}: the transition must have a length",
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

std::unique_ptr<Function> scaled(std::unique_ptr<Function> f, double factor) {
  if (!f) throw std::invalid_argument("scaled: no function");
  if (auto* m = dynamic_cast<MultiplierFunction*>(f.get())) {
    m->set_scale(m->scale() * factor);
    return f;
  }
  return std::make_unique<MultiplierFunction>(std::move(f), factor);
}

}  // namespace osimskin::osim
