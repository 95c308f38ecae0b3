// Reading OpenSim function elements from XML: the element names OpenSim registers, where a
// one-object property keeps its function in the 3.x and 4.x layouts, and the OpenSim defaults of
// absent properties. The functions themselves: function.hpp.
#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include <pugixml.hpp>

#include "osimskin/osim/function.hpp"

namespace osimskin::xml {
struct Document;
}

namespace osimskin::osim {

// Reads a function element (<SimmSpline>, <LinearFunction>, <MultiplierFunction>, ...): the
// node is the function element itself. InputError (naming the element) for unknown or
// unsupported types, malformed numbers, x/y of different lengths, x not strictly increasing,
// too few points; absent properties take OpenSim's defaults (Constant value 0,
// LinearFunction 1 0, PolynomialFunction 1, MultiplierFunction scale 1, ...).
std::unique_ptr<Function> read_function(const xml::Document& doc, pugi::xml_node function_element);

// The function element that `owner` holds under `property`, found by OpenSim's rules for a
// one-object property: (1) a child element named `property` wrapping the function (3.x:
// <function><LinearFunction>...</LinearFunction></function>; its first element child); else
// (2) a child whose name attribute is `property` (4.x: <LinearFunction name="function">);
// else (3) the first unnamed child whose tag is an OpenSim function type. A null node when
// absent, or when the wrapper is empty (OpenSim then leaves the property empty). InputError
// when a child named `property` is not a function type.
pugi::xml_node find_function_element(const xml::Document& doc, pugi::xml_node owner, const char* property);

// read_function(find_function_element(...)), or nullptr when absent. Works for a
// TransformAxis's "function", a MovingPathPoint's "x_location"/"y_location"/"z_location", a
// CoordinateCouplerConstraint's "coupled_coordinates_function" and a MultiplierFunction's
// inner "function", in every layout.
std::unique_ptr<Function> read_function_property(const xml::Document& doc, pugi::xml_node owner, const char* property);

// Whether `tag` is the element name of an OpenSim function type (evaluated here or not).
bool is_function_type(std::string_view tag);

// The element names read_function evaluates.
const std::vector<std::string_view>& supported_function_types();

}  // namespace osimskin::osim
