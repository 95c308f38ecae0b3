// One-argument functions of a coordinate (TransformAxis functions, MovingPathPoint locations,
// CoordinateCouplerConstraint couplings), evaluated as OpenSim 4.x evaluates them, including
// what OpenSim does at and beyond the ends of the data and at knots. Derivatives are analytic.
//
// Methods:
//  - SimmSpline: the cubic interpolating spline of Forsythe, Malcolm & Moler, "Computer Methods
//    for Mathematical Computations" (1977), routines SPLINE/SEVAL: not-a-knot-like end
//    conditions that match the third derivative of the cubic through the first (last) four
//    points; a parabola for three points; a line for two. Outside [x0, xn-1] it continues
//    linearly with the end slope (second derivative 0 there). OpenSim reads the element names
//    NaturalCubicSpline and natCubicSpline as SimmSpline (Object::renameType in
//    RegisterTypes_osimCommon.cpp), so they are this spline too, not a natural spline.
//  - GCVSpline: Woltring's generalized cross-validatory smoothing spline, H.J. Woltring (1986),
//    "A FORTRAN package for generalized, cross-validatory spline smoothing and differentiation",
//    Advances in Engineering Software 8(2):104-113: a natural spline of degree 2*half_order-1
//    with knots at the data x, fitted at construction from x and y (unit weights) with the
//    smoothing parameter chosen from error_variance exactly as SimTK::SplineFitter does
//    (error_variance < 0: minimum GCV; otherwise the known-variance criterion), and evaluated
//    with the B-spline recurrence of Woltring's SPLDER. Beyond the data it continues as the
//    polynomial of degree half_order-1 that natural splines have there.
//
// Evaluation allocates nothing and finds the interval by bisection. Reading functions from an
// .osim file: function_xml.hpp.
#pragma once

#include <memory>
#include <string_view>
#include <vector>

namespace osimskin::osim {

// A function's value and first two derivatives at one point.
struct FunctionJet {
  double value = 0.0;
  double first = 0.0;
  double second = 0.0;
};

class Function {
 public:
  virtual ~Function();
  virtual double value(double x) const = 0;
  // d^order f / dx^order for order 1 or 2; std::invalid_argument for any other order.
  virtual double derivative(double x, int order) const = 0;
  // Value, first and second derivative at once; identical to the three separate calls.
  virtual FunctionJet jet(double x) const;
  virtual std::unique_ptr<Function> clone() const = 0;
  // The OpenSim class name ("SimmSpline" also for NaturalCubicSpline elements).
  virtual std::string_view type_name() const = 0;

 protected:
  Function() = default;
  Function(const Function&) = default;
  Function& operator=(const Function&) = default;
};

// The constructors below check their arguments and throw std::invalid_argument with a message
// that read_function (function_xml.hpp) turns into an InputError naming the element.

// f(x) = value.
class Constant final : public Function {
 public:
  explicit Constant(double value);
  double value(double x) const override;
  double derivative(double x, int order) const override;
  FunctionJet jet(double x) const override;
  std::unique_ptr<Function> clone() const override;
  std::string_view type_name() const override { return "Constant"; }
  double constant() const { return value_; }

 private:
  double value_;
};

// f(x) = slope * x + intercept (OpenSim's <coefficients>slope intercept</coefficients>).
class LinearFunction final : public Function {
 public:
  LinearFunction(double slope, double intercept);
  double value(double x) const override;
  double derivative(double x, int order) const override;
  FunctionJet jet(double x) const override;
  std::unique_ptr<Function> clone() const override;
  std::string_view type_name() const override { return "LinearFunction"; }
  double slope() const { return slope_; }
  double intercept() const { return intercept_; }

 private:
  double slope_;
  double intercept_;
};

// f(x) = c[0] x^(n-1) + c[1] x^(n-2) + ... + c[n-1]: coefficients highest order first, at least one.
class PolynomialFunction final : public Function {
 public:
  explicit PolynomialFunction(std::vector<double> coefficients);
  double value(double x) const override;
  double derivative(double x, int order) const override;
  std::unique_ptr<Function> clone() const override;
  std::string_view type_name() const override { return "PolynomialFunction"; }
  const std::vector<double>& coefficients() const { return c_; }

 private:
  std::vector<double> c_;
};

// Forsythe-Malcolm-Moler cubic spline through (x[i], y[i]); x strictly increasing, n >= 2.
class SimmSpline final : public Function {
 public:
  SimmSpline(std::vector<double> x, std::vector<double> y);
  double value(double x) const override;
  double derivative(double x, int order) const override;
  FunctionJet jet(double x) const override;
  std::unique_ptr<Function> clone() const override;
  std::string_view type_name() const override { return "SimmSpline"; }
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }

 private:
  std::vector<double> x_, y_;
  // On interval k: y[k] + b[k] dx + c[k] dx^2 + d[k] dx^3 with dx = x - x[k].
  std::vector<double> b_, c_, d_;
};

// Straight segments between the points, continued with the end segments' slopes; n >= 1.
class PiecewiseLinearFunction final : public Function {
 public:
  PiecewiseLinearFunction(std::vector<double> x, std::vector<double> y);
  double value(double x) const override;
  double derivative(double x, int order) const override;
  std::unique_ptr<Function> clone() const override;
  std::string_view type_name() const override { return "PiecewiseLinearFunction"; }
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }

 private:
  std::vector<double> x_, y_, slope_;
};

// y[k] on (x[k], x[k+1]) (the left point's value), y[0] up to x[0], y[n-1] from x[n-1] on;
// at an interior knot OpenSim's bisection decides which neighbour's value it returns, and so
// does this. Derivatives are 0. n >= 1.
class PiecewiseConstantFunction final : public Function {
 public:
  PiecewiseConstantFunction(std::vector<double> x, std::vector<double> y);
  double value(double x) const override;
  double derivative(double x, int order) const override;
  std::unique_ptr<Function> clone() const override;
  std::string_view type_name() const override { return "PiecewiseConstantFunction"; }
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }

 private:
  std::vector<double> x_, y_;
};

// Woltring's smoothing spline of degree 2*half_order-1 (see the top of this file); x strictly
// increasing, n >= 2*half_order, 1 <= half_order <= max_half_order.
class GCVSpline final : public Function {
 public:
  static constexpr int max_half_order = 16;
  GCVSpline(int half_order, double error_variance, std::vector<double> x, std::vector<double> y);
  double value(double x) const override;
  double derivative(double x, int order) const override;
  FunctionJet jet(double x) const override;
  std::unique_ptr<Function> clone() const override;
  std::string_view type_name() const override { return "GCVSpline"; }
  int half_order() const { return m_; }
  int degree() const { return 2 * m_ - 1; }
  double error_variance() const { return error_variance_; }
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }
  // The fitted B-spline coefficients (what OpenSim writes back into <coefficients>).
  const std::vector<double>& coefficients() const { return c_; }
  // The smoothing parameter the fit settled on (0 when it hit the interpolating limit).
  double smoothing_parameter() const { return p_; }

 private:
  double splder(int order, double t, std::size_t interval) const;
  std::size_t interval_of(double t) const;
  int m_;
  double error_variance_;
  std::vector<double> x_, y_, c_;
  double p_ = 0.0;
};

// f(x) = inner(x) * scale.
class MultiplierFunction final : public Function {
 public:
  MultiplierFunction(std::unique_ptr<Function> inner, double scale);
  MultiplierFunction(const MultiplierFunction& other);
  MultiplierFunction& operator=(const MultiplierFunction& other);
  double value(double x) const override;
  double derivative(double x, int order) const override;
  FunctionJet jet(double x) const override;
  std::unique_ptr<Function> clone() const override;
  std::string_view type_name() const override { return "MultiplierFunction"; }
  const Function& inner() const { return *inner_; }
  double scale() const { return scale_; }
  void set_scale(double scale) { scale_ = scale; }

 private:
  std::unique_ptr<Function> inner_;
  double scale_;
};

// f(x) = amplitude * sin(omega * x + phase) + offset.
class Sine final : public Function {
 public:
  Sine(double amplitude, double omega, double phase, double offset);
  double value(double x) const override;
  double derivative(double x, int order) const override;
  std::unique_ptr<Function> clone() const override;
  std::string_view type_name() const override { return "Sine"; }

 private:
  double amplitude_, omega_, phase_, offset_;
};

// SimTK::Function::Step: start_value up to start_time, end_value from end_time on, and the
// quintic 10s^3 - 15s^4 + 6s^5 (s = (x - start)/(end - start)) in between; start != end.
class StepFunction final : public Function {
 public:
  StepFunction(double start_time, double end_time, double start_value, double end_value);
  double value(double x) const override;
  double derivative(double x, int order) const override;
  std::unique_ptr<Function> clone() const override;
  std::string_view type_name() const override { return "StepFunction"; }

 private:
  double x0_, x1_, y0_, y1_, inv_range_, sign_;
};

// What OpenSim's Scale tool does to a function: a MultiplierFunction gets its scale multiplied
// by `factor`; anything else is wrapped in MultiplierFunction(f, factor).
std::unique_ptr<Function> scaled(std::unique_ptr<Function> f, double factor);

}  // namespace osimskin::osim
