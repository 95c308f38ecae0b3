// Tests for OpenSim's one-argument functions: values checked against independent
// computations (the polynomials a spline must reproduce, a natural cubic spline solved here,
// divided differences, hand-traced bisection), derivatives against central differences, and
// OpenSim's Scale tool's output. Reading them from XML: function_xml_test.cpp.
#include "osimskin/osim/function.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "osimskin/io/xml.hpp"
#include "osimskin/osim/function_xml.hpp"
#include "support/test_data.hpp"

namespace osimskin::osim {
namespace {

// Central differences of a function and of its first derivative.
void expect_derivatives_match_differences(const Function& f, double x, double tol) {
  const double h = 1e-5;
  const double d1 = (f.value(x + h) - f.value(x - h)) / (2 * h);
  const double d2 = (f.derivative(x + h, 1) - f.derivative(x - h, 1)) / (2 * h);
  const double s1 = std::max(1.0, std::abs(d1));
  const double s2 = std::max(1.0, std::abs(d2));
  EXPECT_NEAR(f.derivative(x, 1), d1, tol * s1) << f.type_name() << " first derivative at " << x;
  EXPECT_NEAR(f.derivative(x, 2), d2, tol * s2) << f.type_name() << " second derivative at " << x;
}

void expect_jet_matches(const Function& f, double x) {
  const FunctionJet j = f.jet(x);
  EXPECT_EQ(j.value, f.value(x)) << f.type_name() << " at " << x;
  EXPECT_EQ(j.first, f.derivative(x, 1)) << f.type_name() << " at " << x;
  EXPECT_EQ(j.second, f.derivative(x, 2)) << f.type_name() << " at " << x;
}

// Newton's divided difference f[x_i, ..., x_j].
double divided_difference(const std::vector<double>& x, const std::vector<double>& y, std::size_t i, std::size_t j) {
  if (i == j) return y[i];
  return (divided_difference(x, y, i + 1, j) - divided_difference(x, y, i, j - 1)) / (x[j] - x[i]);
}

// The interpolating natural cubic spline (s'' = 0 at both ends), continued linearly: written
// here independently of the library, from the textbook second-derivative formulation.
struct NaturalCubic {
  std::vector<double> x, y, m;  // m: second derivatives at the knots
  NaturalCubic(std::vector<double> xs, std::vector<double> ys) : x(std::move(xs)), y(std::move(ys)), m(x.size(), 0.0) {
    const std::size_t n = x.size();
    std::vector<double> diag(n, 1.0), upper(n, 0.0), lower(n, 0.0), rhs(n, 0.0);
    for (std::size_t i = 1; i + 1 < n; ++i) {
      const double h0 = x[i] - x[i - 1], h1 = x[i + 1] - x[i];
      lower[i] = h0;
      diag[i] = 2 * (h0 + h1);
      upper[i] = h1;
      rhs[i] = 6 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
    }
    for (std::size_t i = 1; i < n; ++i) {  // Thomas algorithm
      const double w = lower[i] / diag[i - 1];
      diag[i] -= w * upper[i - 1];
      rhs[i] -= w * rhs[i - 1];
    }
    m[n - 1] = rhs[n - 1] / diag[n - 1];
    for (std::size_t i = n - 1; i-- > 0;) m[i] = (rhs[i] - upper[i] * m[i + 1]) / diag[i];
  }
  // value, first, second derivative
  std::array<double, 3> at(double t) const {
    const std::size_t n = x.size();
    if (t < x[0]) {
      const auto e = at(x[0]);
      return {e[0] + (t - x[0]) * e[1], e[1], 0.0};
    }
    if (t > x[n - 1]) {
      const auto e = at(x[n - 1]);
      return {e[0] + (t - x[n - 1]) * e[1], e[1], 0.0};
    }
    std::size_t k = static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), t) - x.begin());
    k = std::clamp<std::size_t>(k, 1, n - 1) - 1;
    const double h = x[k + 1] - x[k], a = (x[k + 1] - t) / h, b = (t - x[k]) / h;
    const double v = a * y[k] + b * y[k + 1] + ((a * a * a - a) * m[k] + (b * b * b - b) * m[k + 1]) * h * h / 6;
    const double d1 = (y[k + 1] - y[k]) / h + ((1 - 3 * a * a) * m[k] + (3 * b * b - 1) * m[k + 1]) * h / 6;
    const double d2 = a * m[k] + b * m[k + 1];
    return {v, d1, d2};
  }
};

const std::vector<double> kKneeX = {-2.0944,   -1.74533, -1.39626, -1.0472,  -0.698132, -0.349066,
                                    -0.174533, 0.197344, 0.337395, 0.490178, 1.52146,   2.0944};
const std::vector<double> kKneeY = {-0.0032, 0.00179,   0.00411,   0.0041,    0.00212,   -0.001,
                                    -0.0031, -0.005227, -0.005435, -0.005574, -0.005435, -0.00525};

// Irregular knots and values, for the generic spline properties.
const std::vector<double> kX = {-1.3, -0.9, -0.2, 0.1, 0.75, 1.0, 1.9, 2.2};
const std::vector<double> kY = {0.4, -0.2, 0.9, 1.3, 0.1, -0.6, 0.35, 0.8};

// ---------------------------------------------------------------------------------------------
// Simple functions

TEST(Function, ConstantLinearPolynomial) {
  const Constant c(2.5);
  EXPECT_EQ(c.value(-7.0), 2.5);
  EXPECT_EQ(c.derivative(3.0, 1), 0.0);
  EXPECT_EQ(c.derivative(3.0, 2), 0.0);
  EXPECT_EQ(c.type_name(), "Constant");

  const LinearFunction l(-1.5, 0.25);
  EXPECT_DOUBLE_EQ(l.value(2.0), -2.75);
  EXPECT_EQ(l.derivative(9.0, 1), -1.5);
  EXPECT_EQ(l.derivative(9.0, 2), 0.0);

  // 2x^3 - x^2 + 0.5x - 3 (highest order first, as OpenSim)
  const PolynomialFunction p({2.0, -1.0, 0.5, -3.0});
  for (double x : {-1.7, 0.0, 0.3, 2.4}) {
    EXPECT_NEAR(p.value(x), 2 * x * x * x - x * x + 0.5 * x - 3, 1e-13);
    EXPECT_NEAR(p.derivative(x, 1), 6 * x * x - 2 * x + 0.5, 1e-13);
    EXPECT_NEAR(p.derivative(x, 2), 12 * x - 2, 1e-13);
  }
  const PolynomialFunction line({3.0, 1.0});
  EXPECT_EQ(line.derivative(5.0, 2), 0.0);  // order above the degree
  const PolynomialFunction constant({4.0});
  EXPECT_EQ(constant.value(11.0), 4.0);
  EXPECT_EQ(constant.derivative(11.0, 1), 0.0);
}

TEST(Function, DerivativeOrderMustBeOneOrTwo) {
  const SimmSpline s(kX, kY);
  EXPECT_THROW(s.derivative(0.0, 0), std::invalid_argument);
  EXPECT_THROW(s.derivative(0.0, 3), std::invalid_argument);
  EXPECT_THROW(Constant(1).derivative(0.0, 3), std::invalid_argument);
  EXPECT_THROW(LinearFunction(1, 0).derivative(0.0, -1), std::invalid_argument);
}

TEST(Function, SineAndStep) {
  const Sine s(1.5, 2.0, 0.3, -0.2);
  for (double x : {-1.0, 0.0, 0.7}) {
    EXPECT_NEAR(s.value(x), 1.5 * std::sin(2 * x + 0.3) - 0.2, 1e-14);
    EXPECT_NEAR(s.derivative(x, 1), 3.0 * std::cos(2 * x + 0.3), 1e-14);
    EXPECT_NEAR(s.derivative(x, 2), -6.0 * std::sin(2 * x + 0.3), 1e-14);
  }
  const StepFunction st(1.0, 3.0, -1.0, 5.0);
  EXPECT_EQ(st.value(0.5), -1.0);
  EXPECT_EQ(st.value(1.0), -1.0);
  EXPECT_EQ(st.value(3.0), 5.0);
  EXPECT_EQ(st.value(7.0), 5.0);
  EXPECT_DOUBLE_EQ(st.value(2.0), 2.0);  // the quintic passes the midpoint at half height
  const double u = 0.25;                 // x = 1.5
  EXPECT_NEAR(st.value(1.5), -1.0 + 6.0 * (10 * u * u * u - 15 * u * u * u * u + 6 * u * u * u * u * u), 1e-14);
  EXPECT_NEAR(st.derivative(1.5, 1), 6.0 * (30 * u * u - 60 * u * u * u + 30 * u * u * u * u) / 2.0, 1e-13);
  EXPECT_NEAR(st.derivative(1.5, 2), 6.0 * (60 * u - 180 * u * u + 120 * u * u * u) / 4.0, 1e-13);
  EXPECT_EQ(st.derivative(0.0, 1), 0.0);
  EXPECT_EQ(st.derivative(4.0, 2), 0.0);
  const StepFunction down(3.0, 1.0, 0.0, 1.0);  // x0 > x1: from 0 at x >= 3 to 1 at x <= 1
  EXPECT_EQ(down.value(3.5), 0.0);
  EXPECT_EQ(down.value(0.5), 1.0);
  EXPECT_DOUBLE_EQ(down.value(2.0), 0.5);
  EXPECT_THROW(StepFunction(1.0, 1.0, 0.0, 1.0), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// SimmSpline (Forsythe, Malcolm & Moler)

TEST(SimmSpline, InterpolatesTheKnots) {
  const SimmSpline s(kKneeX, kKneeY);
  for (std::size_t i = 0; i < kKneeX.size(); ++i) EXPECT_NEAR(s.value(kKneeX[i]), kKneeY[i], 1e-17) << i;
  const SimmSpline r(kX, kY);
  for (std::size_t i = 0; i < kX.size(); ++i) EXPECT_NEAR(r.value(kX[i]), kY[i], 1e-15) << i;
}

TEST(SimmSpline, ReproducesACubicWithFourOrMorePoints) {
  // FMM's end conditions take the third derivative from the cubic through the end points, so
  // a cubic is reproduced exactly, and beyond the ends it continues with the cubic's end slope.
  auto p = [](double x) { return 0.3 * x * x * x - x * x + 0.5 * x - 2; };
  auto dp = [](double x) { return 0.9 * x * x - 2 * x + 0.5; };
  auto ddp = [](double x) { return 1.8 * x - 2; };
  for (std::size_t n : {4u, 5u, 8u}) {
    std::vector<double> x(kX.begin(), kX.begin() + static_cast<std::ptrdiff_t>(n)), y;
    for (double xi : x) y.push_back(p(xi));
    const SimmSpline s(x, y);
    for (double t = x.front(); t <= x.back(); t += 0.0137) {
      EXPECT_NEAR(s.value(t), p(t), 1e-12) << n << " " << t;
      EXPECT_NEAR(s.derivative(t, 1), dp(t), 1e-11) << n << " " << t;
      EXPECT_NEAR(s.derivative(t, 2), ddp(t), 1e-10) << n << " " << t;
    }
    for (double dt : {0.1, 0.8}) {
      EXPECT_NEAR(s.value(x.back() + dt), p(x.back()) + dt * dp(x.back()), 1e-11);
      EXPECT_NEAR(s.value(x.front() - dt), p(x.front()) - dt * dp(x.front()), 1e-11);
      EXPECT_NEAR(s.derivative(x.front() - dt, 1), dp(x.front()), 1e-11);
      EXPECT_EQ(s.derivative(x.back() + dt, 2), 0.0);
    }
  }
}

TEST(SimmSpline, ThreePointsGiveTheParabolaTwoTheLine) {
  const std::vector<double> x = {-0.5, 0.2, 1.4}, y = {1.0, -0.3, 0.8};
  // The parabola through the three points, in Newton form.
  const double f01 = (y[1] - y[0]) / (x[1] - x[0]);
  const double f012 = ((y[2] - y[1]) / (x[2] - x[1]) - f01) / (x[2] - x[0]);
  auto p = [&](double t) { return y[0] + f01 * (t - x[0]) + f012 * (t - x[0]) * (t - x[1]); };
  auto dp = [&](double t) { return f01 + f012 * (2 * t - x[0] - x[1]); };
  const SimmSpline s(x, y);
  for (double t = -0.5; t <= 1.4; t += 0.05) {
    EXPECT_NEAR(s.value(t), p(t), 1e-14) << t;
    EXPECT_NEAR(s.derivative(t, 1), dp(t), 1e-13) << t;
    EXPECT_NEAR(s.derivative(t, 2), 2 * f012, 1e-12) << t;
  }
  EXPECT_NEAR(s.value(2.0), p(1.4) + 0.6 * dp(1.4), 1e-13);

  const SimmSpline line({1.0, 3.0}, {2.0, -2.0});
  EXPECT_DOUBLE_EQ(line.value(2.0), 0.0);
  EXPECT_DOUBLE_EQ(line.value(5.0), -6.0);
  EXPECT_DOUBLE_EQ(line.value(-1.0), 6.0);
  EXPECT_EQ(line.derivative(0.0, 1), -2.0);
  EXPECT_EQ(line.derivative(2.0, 2), 0.0);

  EXPECT_THROW(SimmSpline({1.0}, {2.0}), std::invalid_argument);  // OpenSim would give NaN
}

TEST(SimmSpline, IsTwiceContinuouslyDifferentiableAtInteriorKnots) {
  const SimmSpline s(kX, kY);
  const double d = 1e-7;
  bool third_derivative_jumps = false;
  for (std::size_t i = 1; i + 1 < kX.size(); ++i) {
    const double k = kX[i];
    EXPECT_NEAR(s.value(k - d), s.value(k + d) - 2 * d * s.derivative(k, 1), 1e-12) << i;
    EXPECT_NEAR(s.derivative(k - d, 1), s.derivative(k + d, 1), 1e-5) << i;
    EXPECT_NEAR(s.derivative(k - d, 2), s.derivative(k + d, 2), 1e-4) << i;
    // The third derivative (constant per interval) generally changes: continuity of the second
    // derivative is not trivial.
    const double h0 = kX[i] - kX[i - 1], h1 = kX[i + 1] - kX[i];
    const double left = (s.derivative(k - 0.25 * h0, 2) - s.derivative(k - 0.75 * h0, 2)) / (0.5 * h0);
    const double right = (s.derivative(k + 0.75 * h1, 2) - s.derivative(k + 0.25 * h1, 2)) / (0.5 * h1);
    if (std::abs(left - right) > 1e-3) third_derivative_jumps = true;
  }
  EXPECT_TRUE(third_derivative_jumps);
}

TEST(SimmSpline, EndConditionsMatchTheCubicThroughTheEndPoints) {
  // FMM: s''' on the first (last) interval = 6 f[x0,x1,x2,x3] (6 f[x(n-4)..x(n-1)]).
  const SimmSpline s(kX, kY);
  const std::size_t n = kX.size();
  auto third = [&](double a, double b) {
    const double h = b - a;
    return (s.derivative(a + 0.75 * h, 2) - s.derivative(a + 0.25 * h, 2)) / (0.5 * h);
  };
  EXPECT_NEAR(third(kX[0], kX[1]), 6 * divided_difference(kX, kY, 0, 3), 1e-9);
  EXPECT_NEAR(third(kX[n - 2], kX[n - 1]), 6 * divided_difference(kX, kY, n - 4, n - 1), 1e-9);
}

TEST(SimmSpline, ExtrapolatesLinearlyWithTheEndSlope) {
  const SimmSpline s(kX, kY);
  const double x0 = kX.front(), xn = kX.back();
  const double slope0 = s.derivative(x0, 1), slopen = s.derivative(xn, 1);
  // The end slope is the end cubic's slope at the knot.
  EXPECT_NEAR(slope0, s.derivative(x0 + 1e-9, 1), 1e-7);
  EXPECT_NEAR(slopen, s.derivative(xn - 1e-9, 1), 1e-7);
  EXPECT_NEAR(s.derivative(x0, 2), s.derivative(x0 + 1e-9, 2), 1e-6);  // 2c at the knot itself
  for (double dt : {1e-6, 0.3, 2.0}) {
    EXPECT_NEAR(s.value(x0 - dt), kY.front() - dt * slope0, 1e-14);
    EXPECT_NEAR(s.value(xn + dt), kY.back() + dt * slopen, 1e-14);
    EXPECT_EQ(s.derivative(x0 - dt, 1), slope0);
    EXPECT_EQ(s.derivative(xn + dt, 1), slopen);
    EXPECT_EQ(s.derivative(x0 - dt, 2), 0.0);
    EXPECT_EQ(s.derivative(xn + dt, 2), 0.0);
  }
  // Within OpenSim's 2e-13 of an end knot the value is the knot's y exactly.
  EXPECT_EQ(s.value(x0 + 1e-13), kY.front());
  EXPECT_EQ(s.value(xn - 1e-13), kY.back());
}

TEST(SimmSpline, MatchesOpenSimsOwnCode) {
  // Values computed once with opensim-core's SimmSpline::calcCoefficients/calcValue/
  // calcDerivative (compiled on their own) for gait2354's knee_r translation1 spline.
  const SimmSpline s(kKneeX, kKneeY);
  struct Row {
    double x, v, d1, d2;
  };
  const Row rows[] = {
      {-2.5, -0.010689669209195545, 0.018465653868825298, 0},
      {-2.0944, -0.0032000000000000002, 0.018465653868825298, -0.024825097586180431},
      {-1, 0.0039252685084184965, -0.0041109002692347714, -0.016660489366453961},
      {0, -0.0044998565175360132, -0.0056468842095570362, 0.023767834422454961},
      {0.197344, -0.0052270000000000007, -0.0021054000143871047, 0.012123646394493429},
      {0.3, -0.0053918668090567907, -0.0012295196969390777, 0.0049407301143910825},
      {2.0944, -0.0052500000000000003, -1.3526141561142778e-05, -0.0016732413759526555},
      {2.5, -0.0052554862030171996, -1.3526141561142778e-05, 0},
  };
  for (const auto& r : rows) {
    EXPECT_DOUBLE_EQ(s.value(r.x), r.v) << r.x;
    EXPECT_DOUBLE_EQ(s.derivative(r.x, 1), r.d1) << r.x;
    EXPECT_DOUBLE_EQ(s.derivative(r.x, 2), r.d2) << r.x;
  }
}

// ---------------------------------------------------------------------------------------------
// Piecewise functions

TEST(PiecewiseLinearFunction, InterpolatesAndExtrapolatesWithTheEndSegments) {
  const PiecewiseLinearFunction f({0.0, 1.0, 3.0}, {1.0, 3.0, 2.0});
  EXPECT_DOUBLE_EQ(f.value(0.5), 2.0);
  EXPECT_DOUBLE_EQ(f.value(2.0), 2.5);
  EXPECT_DOUBLE_EQ(f.value(1.0), 3.0);
  EXPECT_DOUBLE_EQ(f.value(-1.0), -1.0);  // slope 2
  EXPECT_DOUBLE_EQ(f.value(5.0), 1.0);    // slope -0.5
  EXPECT_EQ(f.derivative(0.5, 1), 2.0);
  EXPECT_EQ(f.derivative(2.0, 1), -0.5);
  EXPECT_EQ(f.derivative(-3.0, 1), 2.0);
  EXPECT_EQ(f.derivative(9.0, 1), -0.5);
  EXPECT_EQ(f.derivative(2.0, 2), 0.0);
  const PiecewiseLinearFunction one({2.0}, {7.0});
  EXPECT_EQ(one.value(-5.0), 7.0);
  EXPECT_EQ(one.value(9.0), 7.0);
  EXPECT_EQ(one.derivative(9.0, 1), 0.0);
}

TEST(PiecewiseConstantFunction, TakesTheLeftValueAndOpenSimsSideAtKnots) {
  const PiecewiseConstantFunction f({0.0, 1.0, 2.0, 3.0, 4.0}, {10.0, 11.0, 12.0, 13.0, 14.0});
  EXPECT_EQ(f.value(-1.0), 10.0);
  EXPECT_EQ(f.value(0.0), 10.0);
  EXPECT_EQ(f.value(0.5), 10.0);
  EXPECT_EQ(f.value(2.5), 12.0);
  EXPECT_EQ(f.value(3.5), 13.0);
  EXPECT_EQ(f.value(4.0), 14.0);
  EXPECT_EQ(f.value(9.0), 14.0);
  // At interior knots OpenSim's bisection (lo=0, hi=5, mid=(lo+hi)/2) decides: for x=1 it
  // goes mid=2 (1<2: hi=2), mid=1 (stop) -> y[1]; for x=2, mid=2 stops -> y[2]; for x=3, mid=2
  // stops too (3 is not above x[3]) -> y[2], the left neighbour's value.
  EXPECT_EQ(f.value(1.0), 11.0);
  EXPECT_EQ(f.value(2.0), 12.0);
  EXPECT_EQ(f.value(3.0), 12.0);
  EXPECT_EQ(f.derivative(0.5, 1), 0.0);
  EXPECT_EQ(f.derivative(0.5, 2), 0.0);
}

// ---------------------------------------------------------------------------------------------
// GCVSpline (Woltring)

TEST(GCVSpline, DegreeOneInterpolatesLinearlyAndIsConstantOutside) {
  // error_variance 0: the smoothing parameter goes to its floor, i.e. interpolation; a natural
  // spline of degree 1 is the broken line, continued as a constant (degree m-1 = 0).
  const std::vector<double> x = {0.0, 0.5, 1.3, 2.0, 3.1}, y = {1.0, 2.0, 0.5, 0.7, 3.0};
  const GCVSpline g(1, 0.0, x, y);
  EXPECT_EQ(g.degree(), 1);
  EXPECT_EQ(g.smoothing_parameter(), 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(g.value(x[i]), y[i], 1e-12);
  EXPECT_NEAR(g.value(0.25), 1.5, 1e-12);
  EXPECT_NEAR(g.value(2.55), 1.85, 1e-12);
  EXPECT_NEAR(g.derivative(0.25, 1), 2.0, 1e-11);
  EXPECT_NEAR(g.derivative(2.55, 1), 2.3 / 1.1, 1e-11);
  EXPECT_NEAR(g.value(-1.0), 1.0, 1e-12);
  EXPECT_NEAR(g.value(5.0), 3.0, 1e-12);
  EXPECT_EQ(g.derivative(5.0, 1), 0.0);
  EXPECT_EQ(g.derivative(0.25, 2), 0.0);
}

TEST(GCVSpline, CubicWithoutErrorIsTheNaturalInterpolatingSpline) {
  const GCVSpline g(2, 0.0, kX, kY);
  const NaturalCubic ref(kX, kY);
  for (double t = -2.5; t <= 3.5; t += 0.0173) {
    const auto r = ref.at(t);
    EXPECT_NEAR(g.value(t), r[0], 1e-11) << t;
    EXPECT_NEAR(g.derivative(t, 1), r[1], 1e-10) << t;
    EXPECT_NEAR(g.derivative(t, 2), r[2], 1e-9) << t;
  }
}

TEST(GCVSpline, ReproducesPolynomialsBelowHalfTheOrderWhateverTheSmoothing) {
  // Degree < half_order polynomials are not penalised, so the fit returns them for any p.
  std::vector<double> yline, yquad;
  for (double xi : kX) {
    yline.push_back(0.7 * xi - 0.2);
    yquad.push_back(0.5 * xi * xi - xi + 0.25);
  }
  for (double variance : {-1.0, 0.0, 0.05}) {
    const GCVSpline cubic(2, variance, kX, yline);
    const GCVSpline quintic(3, variance, kX, yquad);
    // With variance 0.05 the search settles on a large p (B + pE badly conditioned): there
    // Simbody's own fit misses the line by 3.8e-9 too, so allow more.
    const double tol = variance > 0 ? 1e-7 : 1e-12;
    if (variance > 0) {
      EXPECT_GT(cubic.smoothing_parameter(), 1e6);
    }
    for (double t : {-2.0, -1.3, 0.0, 0.42, 2.2, 3.0}) {
      EXPECT_NEAR(cubic.value(t), 0.7 * t - 0.2, tol) << variance << " " << t;
      EXPECT_NEAR(cubic.derivative(t, 1), 0.7, 10 * tol) << variance << " " << t;
      EXPECT_NEAR(quintic.value(t), 0.5 * t * t - t + 0.25, tol) << variance << " " << t;
      EXPECT_NEAR(quintic.derivative(t, 2), 1.0, 1000 * tol) << variance << " " << t;
    }
  }
}

TEST(GCVSpline, MatchesSimbodysGcvsplOnNoisyData) {
  // y = sin(3x) +- 0.02 at x = 0, 0.1, ..., 1; expected values computed once with Simbody's
  // gcvspl/splder (SimTKmath/Geometry/src/gcvspl.cpp, compiled on their own) the way
  // SimTK::SplineFitter calls them: mode 2 (GCV) for error_variance < 0, mode 3 otherwise.
  std::vector<double> x, y;
  for (int i = 0; i <= 10; ++i) {
    x.push_back(0.1 * i);
    y.push_back(std::sin(3 * x.back()) + 0.02 * ((i % 2) ? -1 : 1));
  }
  struct Row {
    double t, v, d1, d2;
  };
  struct Case {
    int half_order;
    double variance;
    double p;
    std::vector<Row> rows;
  };
  const Case cases[] = {
      {2,
       -1.0,
       0.00064488921566239425,
       {{-0.2, -0.52824470013203106, 2.7646101936245331, 0},
        {0, 0.024677338592875617, 2.7646101936245331, 0},
        {0.05, 0.16275674549295532, 2.7555440267557181, -0.36264667475260193},
        {0.5, 0.99120753434324615, 0.21009002910692715, -8.3726590249942063},
        {0.93, 0.3524130353491754, -2.5855885155062142, -0.94982450827495724},
        {1, 0.16987045923355804, -2.6188323732958376, 0},
        {1.3, -0.6157792527551933, -2.6188323732958376, 0}}},
      {3,
       -1.0,
       1.026994621787823e-05,
       {{-0.2, -0.7017521334919703, 3.8765144336748754, -3.4557951509305624},
        {0, 0.0044348502243935078, 3.1853554034887628, -3.4557951509305624},
        {0.05, 0.15937892958027758, 3.0121709579531508, -3.4873701900572485},
        {0.5, 0.99297344935957588, 0.21196097254486165, -8.8873394568583368},
        {0.93, 0.35460855356595111, -2.8133785053179725, -4.6066545787086541},
        {1, 0.14650534064989745, -3.1315733910404209, -4.5253034399056569},
        {1.3, -0.99660533145798369, -4.4891644230121184, -4.5253034399056569}}},
      {2,
       1e-4,
       2.1407813967555684e-06,
       {{-0.2, -0.44816445515674996, 2.3393437043500218, 0},
        {0, 0.019704285713254402, 2.3393437043500218, 0},
        {0.05, 0.13954925860049949, 2.512010964534662, 6.9066904073856037},
        {0.5, 0.97933694966221496, 0.21216956633087164, 12.687514824271302},
        {0.93, 0.32687218105260257, -2.5725311639730086, 8.6092141271044298},
        {1, 0.16085671598209594, -2.2712086695243539, 0},
        {1.3, -0.52050588487521032, -2.2712086695243539, 0}}},
  };
  for (const auto& c : cases) {
    const GCVSpline g(c.half_order, c.variance, x, y);
    EXPECT_NEAR(g.smoothing_parameter(), c.p, 1e-12 * c.p) << c.half_order << " " << c.variance;
    for (const auto& r : c.rows) {
      EXPECT_NEAR(g.value(r.t), r.v, 1e-12) << c.half_order << " " << c.variance << " " << r.t;
      EXPECT_NEAR(g.derivative(r.t, 1), r.d1, 1e-10) << c.half_order << " " << c.variance << " " << r.t;
      EXPECT_NEAR(g.derivative(r.t, 2), r.d2, 1e-8) << c.half_order << " " << c.variance << " " << r.t;
    }
    // Smoothing: the curve no longer passes through the noisy points.
    EXPECT_GT(std::abs(g.value(0.5) - y[5]), 1e-3);
  }
}

TEST(GCVSpline, RejectsWhatSimbodyRejects) {
  EXPECT_THROW(GCVSpline(2, 0.0, {0, 1, 2}, {0, 1, 0}), std::invalid_argument);  // n < 2*half_order
  EXPECT_THROW(GCVSpline(0, 0.0, {0, 1, 2}, {0, 1, 0}), std::invalid_argument);  // degree -1
  EXPECT_THROW(GCVSpline(1, 0.0, {0, 1, 1, 2}, {0, 1, 2, 0}), std::invalid_argument);
  EXPECT_NO_THROW(GCVSpline(2, 0.0, {0, 1, 2, 3}, {0, 1, 0, 1}));
}

// ---------------------------------------------------------------------------------------------
// Every class: analytic derivatives against differences, jet against the separate calls.

std::vector<std::unique_ptr<Function>> one_of_each() {
  std::vector<std::unique_ptr<Function>> fs;
  fs.push_back(std::make_unique<Constant>(1.5));
  fs.push_back(std::make_unique<LinearFunction>(0.8, -0.1));
  fs.push_back(std::make_unique<PolynomialFunction>(std::vector<double>{0.2, -0.5, 1.0, 0.3, -2.0}));
  fs.push_back(std::make_unique<SimmSpline>(kX, kY));
  fs.push_back(std::make_unique<SimmSpline>(std::vector<double>{0.0, 1.0, 2.5}, std::vector<double>{0.0, 1.0, 0.2}));
  fs.push_back(std::make_unique<PiecewiseLinearFunction>(kX, kY));
  fs.push_back(std::make_unique<PiecewiseConstantFunction>(kX, kY));
  fs.push_back(std::make_unique<GCVSpline>(2, -1.0, kX, kY));
  fs.push_back(std::make_unique<GCVSpline>(3, 0.0, kX, kY));
  fs.push_back(std::make_unique<GCVSpline>(4, 0.01, kX, kY));
  fs.push_back(std::make_unique<MultiplierFunction>(std::make_unique<SimmSpline>(kX, kY), -1.7));
  fs.push_back(std::make_unique<Sine>(0.5, 3.0, 0.1, 1.0));
  fs.push_back(std::make_unique<StepFunction>(-0.5, 1.5, 2.0, -1.0));
  return fs;
}

TEST(Function, DerivativesMatchCentralDifferences) {
  std::vector<double> points = {-2.0, -1.6, 2.7, 3.5};  // beyond the knots
  for (std::size_t i = 0; i + 1 < kX.size(); ++i) {
    for (double f : {0.23, 0.5, 0.81}) points.push_back(kX[i] + f * (kX[i + 1] - kX[i]));
  }
  for (const auto& f : one_of_each()) {
    for (double x : points) expect_derivatives_match_differences(*f, x, 2e-6);
  }
}

TEST(Function, JetEqualsTheSeparateCalls) {
  std::vector<double> points = {-2.0, 3.5};
  for (double k : kX) {
    points.push_back(k);
    points.push_back(k + 1e-13);
    points.push_back(k + 0.1);
  }
  for (const auto& f : one_of_each()) {
    for (double x : points) expect_jet_matches(*f, x);
  }
}

TEST(Function, CloneIsDeepAndEqual) {
  for (const auto& f : one_of_each()) {
    const auto c = f->clone();
    EXPECT_EQ(c->type_name(), f->type_name());
    for (double x : {-2.0, -0.4, 0.33, 1.7, 3.0}) EXPECT_EQ(c->value(x), f->value(x)) << f->type_name();
  }
  auto m = std::make_unique<MultiplierFunction>(std::make_unique<Constant>(2.0), 3.0);
  const auto copy = m->clone();
  m->set_scale(10.0);
  EXPECT_EQ(copy->value(0.0), 6.0);
  EXPECT_EQ(m->value(0.0), 20.0);
}

// ---------------------------------------------------------------------------------------------
// MultiplierFunction and scaled()

TEST(MultiplierFunction, ScalesValueAndDerivatives) {
  const MultiplierFunction m(std::make_unique<SimmSpline>(kX, kY), 1.25);
  const SimmSpline s(kX, kY);
  for (double x : {-2.0, -0.5, 0.4, 2.0, 4.0}) {
    EXPECT_EQ(m.value(x), s.value(x) * 1.25);
    EXPECT_EQ(m.derivative(x, 1), s.derivative(x, 1) * 1.25);
    EXPECT_EQ(m.derivative(x, 2), s.derivative(x, 2) * 1.25);
  }
  EXPECT_EQ(m.inner().type_name(), "SimmSpline");
}

TEST(Scaled, WrapsOnceAndMultipliesExistingScales) {
  auto f = scaled(std::make_unique<Constant>(2.0), 3.0);
  ASSERT_EQ(f->type_name(), "MultiplierFunction");
  EXPECT_EQ(f->value(0.0), 6.0);
  f = scaled(std::move(f), 0.5);
  const auto& m = dynamic_cast<const MultiplierFunction&>(*f);
  EXPECT_EQ(m.scale(), 1.5);
  EXPECT_EQ(m.inner().type_name(), "Constant");  // not nested twice
  EXPECT_EQ(f->value(0.0), 3.0);
  EXPECT_THROW(scaled(nullptr, 2.0), std::invalid_argument);
}

TEST(Scaled, ReproducesTheScaleToolsKneeFunction) {
  // gait2354's knee_r translation1 spline, scaled by femur_r's factor 1.14724 (scaleSet_applied),
  // is the MultiplierFunction that OpenSim's Scale tool wrote into subject01_scaledOnly.osim.
  auto find_axis = [](const xml::Document& doc, const std::string& joint, const std::string& axis) {
    const std::string path = "//CustomJoint[@name='" + joint + "']//TransformAxis[@name='" + axis + "']";
    return doc.doc.select_node(path.c_str()).node();
  };
  const auto generic = xml::load(test::data("opensim-models/Models/Gait2354_Simbody/gait2354_simbody.osim"));
  const auto scaled_model =
      xml::load(test::data("opensim-models/Pipelines/Gait2354_Simbody/OutputReference/subject01_scaledOnly.osim"));
  for (const char* axis : {"translation1", "translation2"}) {
    const auto g = find_axis(*generic, "knee_r", axis);
    const auto s = find_axis(*scaled_model, "knee_r", axis);
    ASSERT_TRUE(g && s) << axis;
    auto mine = scaled(read_function_property(*generic, g, "function"), 1.14724);
    const auto theirs = read_function_property(*scaled_model, s, "function");
    ASSERT_TRUE(mine && theirs);
    EXPECT_EQ(theirs->type_name(), "MultiplierFunction");
    for (double q = -2.5; q <= 2.5; q += 0.01) EXPECT_EQ(mine->value(q), theirs->value(q)) << axis << " " << q;
  }
}

}  // namespace
}  // namespace osimskin::osim
