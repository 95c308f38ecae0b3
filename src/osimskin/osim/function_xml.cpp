// Reading OpenSim function elements (<SimmSpline>, <LinearFunction name="function">, ...) into
// osim::Function, with OpenSim's rules for where a one-object property keeps its function.
#include "osimskin/osim/function_xml.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "osimskin/io/xml.hpp"
#include "osimskin/osim/function.hpp"

namespace osimskin::osim {

namespace {

// Every Function type OpenSim registers (opensim-core: Common/RegisterTypes_osimCommon.cpp with
// the renamed NaturalCubicSpline/natCubicSpline, and Actuators' muscle curves).
constexpr std::array<std::string_view, 19> kOpenSimFunctionTypes = {"Constant",
                                                                    "LinearFunction",
                                                                    "PolynomialFunction",
                                                                    "SimmSpline",
                                                                    "NaturalCubicSpline",
                                                                    "natCubicSpline",
                                                                    "GCVSpline",
                                                                    "PiecewiseLinearFunction",
                                                                    "PiecewiseConstantFunction",
                                                                    "MultiplierFunction",
                                                                    "Sine",
                                                                    "StepFunction",
                                                                    "MultivariatePolynomialFunction",
                                                                    "ExpressionBasedFunction",
                                                                    "ActiveForceLengthCurve",
                                                                    "FiberForceLengthCurve",
                                                                    "ForceVelocityCurve",
                                                                    "ForceVelocityInverseCurve",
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
    return std::make_unique<StepFunction>(xml::child_double(doc, e, "transition_start_time", 0.99),
                                          xml::child_double(doc, e, "transition_end_time", 1.01),
                                          xml::child_double(doc, e, "start_value", 0.0),
                                          xml::child_double(doc, e, "end_value", 1.0));
  }
  return nullptr;
}

}  // namespace

bool is_function_type(std::string_view tag) {
  return std::find(kOpenSimFunctionTypes.begin(), kOpenSimFunctionTypes.end(), tag) != kOpenSimFunctionTypes.end();
}

const std::vector<std::string_view>& supported_function_types() {
  static const std::vector<std::string_view> types = {"Constant",
                                                      "LinearFunction",
                                                      "PolynomialFunction",
                                                      "SimmSpline",
                                                      "NaturalCubicSpline",
                                                      "natCubicSpline",
                                                      "PiecewiseLinearFunction",
                                                      "PiecewiseConstantFunction",
                                                      "GCVSpline",
                                                      "MultiplierFunction",
                                                      "Sine",
                                                      "StepFunction"};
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

std::unique_ptr<Function> read_function_property(const xml::Document& doc, pugi::xml_node owner, const char* property) {
  const auto e = find_function_element(doc, owner, property);
  if (!e) return nullptr;
  return read_function(doc, e);
}

}  // namespace osimskin::osim
