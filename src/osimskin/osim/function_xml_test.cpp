// Tests for reading OpenSim functions from XML: the 3.x and 4.x property layouts, OpenSim's
// defaults and aliases, errors that name the element, and every function in the shared .osim
// files.
#include "osimskin/osim/function_xml.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "osimskin/core/error.hpp"
#include "osimskin/io/xml.hpp"
#include "support/test_data.hpp"

namespace osimskin::osim {
namespace {

std::unique_ptr<xml::Document> snippet(const std::string& text) { return xml::parse(text, "snippet.osim"); }

// read_function on the root element of an XML snippet.
std::unique_ptr<Function> fn(const std::string& text) {
  const auto doc = snippet(text);
  return read_function(*doc, doc->doc.document_element());
}

// read_function_property on the root element of an XML snippet.
std::unique_ptr<Function> prop(const std::string& text, const char* property) {
  const auto doc = snippet(text);
  return read_function_property(*doc, doc->doc.document_element(), property);
}

InputError input_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError";
  return InputError("", "", "");
}

// ---------------------------------------------------------------------------------------------
// XML layouts

TEST(ReadFunctionProperty, WrappedNamedAndUnnamedLayouts) {
  // 3.x: the property element wraps the function.
  auto f = prop(
      "<TransformAxis name='r1'><coordinates>q</coordinates><function><LinearFunction>"
      "<coefficients> 2 1</coefficients></LinearFunction></function></TransformAxis>",
      "function");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->type_name(), "LinearFunction");
  EXPECT_EQ(f->value(3.0), 7.0);
  // 4.x: the function element carries the property's name.
  f = prop(
      "<TransformAxis name='r1'><axis>1 0 0</axis><LinearFunction name='function'>"
      "<coefficients>2 1</coefficients></LinearFunction></TransformAxis>",
      "function");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->value(3.0), 7.0);
  // 2.x writes name="" inside the wrapper.
  f = prop("<TransformAxis><function><Constant name=''><value> 0.25 </value></Constant></function></TransformAxis>",
           "function");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->value(9.0), 0.25);
  // OpenSim's loophole: an unnamed function element of an acceptable type.
  f = prop("<TransformAxis><Constant><value>4</value></Constant></TransformAxis>", "function");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->value(0.0), 4.0);
  // A wrapper wins over a named element, as in OpenSim.
  f = prop(
      "<TransformAxis><Constant name='function'><value>1</value></Constant>"
      "<function><Constant><value>2</value></Constant></function></TransformAxis>",
      "function");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->value(0.0), 2.0);
  // Absent, or an empty wrapper: nothing.
  EXPECT_EQ(prop("<TransformAxis><axis>1 0 0</axis></TransformAxis>", "function"), nullptr);
  EXPECT_EQ(prop("<TransformAxis><function/></TransformAxis>", "function"), nullptr);
  EXPECT_EQ(prop("<TransformAxis><function>  </function></TransformAxis>", "function"), nullptr);
  // A named function for another property is not taken.
  EXPECT_EQ(prop("<MovingPathPoint><SimmSpline name='x_location'><x>0 1</x><y>0 1</y></SimmSpline>"
                 "</MovingPathPoint>",
                 "y_location"),
            nullptr);
}

TEST(ReadFunctionProperty, MultiplierFunctionNestsEitherWay) {
  const std::string spline = "<x>0 1 2 3</x><y>0 1 0 2</y>";
  const SimmSpline s({0, 1, 2, 3}, {0, 1, 0, 2});
  const char* forms[] = {
      // 4.x outer named, inner wrapped (what OpenSim 4 writes)
      "<TransformAxis><MultiplierFunction name='function'><function><SimmSpline>{}</SimmSpline></function>"
      "<scale>2</scale></MultiplierFunction></TransformAxis>",
      // outer and inner named
      "<TransformAxis><MultiplierFunction name='function'><SimmSpline name='function'>{}</SimmSpline>"
      "<scale>2</scale></MultiplierFunction></TransformAxis>",
      // 3.x: both wrapped, the inner one with its own name
      "<TransformAxis><function><MultiplierFunction><function><SimmSpline name='f9'>{}</SimmSpline></function>"
      "<scale>2</scale></MultiplierFunction></function></TransformAxis>",
      // 2.x NaturalCubicSpline with name=""
      "<TransformAxis><function><MultiplierFunction name=''><function><NaturalCubicSpline name=''>{}"
      "</NaturalCubicSpline></function><scale> 2 </scale></MultiplierFunction></function></TransformAxis>",
  };
  for (const char* form : forms) {
    std::string text = form;
    text.replace(text.find("{}"), 2, spline);
    const auto f = prop(text, "function");
    ASSERT_TRUE(f) << text;
    const auto& m = dynamic_cast<const MultiplierFunction&>(*f);
    EXPECT_EQ(m.scale(), 2.0);
    EXPECT_EQ(m.inner().type_name(), "SimmSpline");
    for (double x : {-1.0, 0.5, 2.2, 4.0}) EXPECT_EQ(f->value(x), s.value(x) * 2.0) << text;
  }
  // A MultiplierFunction in a MultiplierFunction keeps OpenSim's order of multiplication.
  const auto nested =
      fn("<MultiplierFunction><function><MultiplierFunction><function><Constant><value>3</value>"
         "</Constant></function><scale>0.1</scale></MultiplierFunction></function><scale>0.7</scale>"
         "</MultiplierFunction>");
  EXPECT_EQ(nested->value(0.0), (3.0 * 0.1) * 0.7);
}

TEST(ReadFunctionProperty, MovingPathPointAndCoupler) {
  const auto doc3 = snippet(
      "<MovingPathPoint name='p'><location>1 2 3</location>"
      "<x_location><SimmSpline><x>0 1</x><y>0.5 1.5</y></SimmSpline></x_location>"
      "<x_coordinate>knee_angle_r</x_coordinate>"
      "<y_location><MultiplierFunction><function><SimmSpline><x>0 1 2</x><y>1 0 1</y></SimmSpline></function>"
      "<scale>0.5</scale></MultiplierFunction></y_location>"
      "<z_location><Constant><value>0.02</value></Constant></z_location></MovingPathPoint>");
  const auto root3 = doc3->doc.document_element();
  const auto x3 = read_function_property(*doc3, root3, "x_location");
  const auto y3 = read_function_property(*doc3, root3, "y_location");
  const auto z3 = read_function_property(*doc3, root3, "z_location");
  ASSERT_TRUE(x3 && y3 && z3);
  EXPECT_DOUBLE_EQ(x3->value(0.5), 1.0);
  EXPECT_DOUBLE_EQ(y3->value(1.0), 0.0);
  EXPECT_DOUBLE_EQ(z3->value(0.3), 0.02);

  const auto doc4 = snippet(
      "<MovingPathPoint name='p'><SimmSpline name='x_location'><x>0 1</x><y>0.5 1.5</y></SimmSpline>"
      "<Constant name='y_location'><value>-1</value></Constant><socket_x_coordinate>/q</socket_x_coordinate>"
      "</MovingPathPoint>");
  const auto root4 = doc4->doc.document_element();
  const auto x4 = read_function_property(*doc4, root4, "x_location");
  const auto y4 = read_function_property(*doc4, root4, "y_location");
  ASSERT_TRUE(x4 && y4);
  EXPECT_DOUBLE_EQ(x4->value(0.5), 1.0);
  EXPECT_EQ(y4->value(0.5), -1.0);
  EXPECT_EQ(read_function_property(*doc4, root4, "z_location"), nullptr);

  const auto c = prop(
      "<CoordinateCouplerConstraint name='c'><coupled_coordinates_function><LinearFunction>"
      "<coefficients> 1 0</coefficients></LinearFunction></coupled_coordinates_function>"
      "</CoordinateCouplerConstraint>",
      "coupled_coordinates_function");
  ASSERT_TRUE(c);
  EXPECT_EQ(c->value(0.3), 0.3);
}

TEST(ReadFunction, DefaultsAndAliases) {
  EXPECT_EQ(fn("<Constant/>")->value(5.0), 0.0);
  EXPECT_EQ(fn("<LinearFunction name='function'/>")->value(5.0), 5.0);  // coefficients 1 0
  EXPECT_EQ(fn("<PolynomialFunction/>")->value(5.0), 1.0);              // coefficients 1
  EXPECT_EQ(fn("<MultiplierFunction><function><Constant><value>4</value></Constant></function></MultiplierFunction>")
                ->value(0.0),
            4.0);  // scale 1
  const auto p = fn("<PolynomialFunction name='function'><coefficients>1 0 -2</coefficients></PolynomialFunction>");
  EXPECT_EQ(p->value(3.0), 7.0);
  for (const char* alias : {"NaturalCubicSpline", "natCubicSpline", "SimmSpline"}) {
    const auto f = fn(std::string("<") + alias + "><x>0 1 2 3</x><y>0 1 0 2</y></" + alias + ">");
    EXPECT_EQ(f->type_name(), "SimmSpline") << alias;
    EXPECT_EQ(f->value(1.7), SimmSpline({0, 1, 2, 3}, {0, 1, 0, 2}).value(1.7)) << alias;
  }
  const auto g =
      fn("<GCVSpline><half_order>2</half_order><error_variance>0</error_variance>"
         "<x>0 1 2 3 4</x><weights>1 1 1 1 1</weights><coefficients>9 9 9 9 9</coefficients>"
         "<y>0 1 0 1 0</y></GCVSpline>");
  EXPECT_EQ(g->type_name(), "GCVSpline");
  EXPECT_NEAR(g->value(1.0), 1.0, 1e-10);  // refitted: the file's coefficients are not used
  const auto pl = fn("<PiecewiseLinearFunction><x>0 2</x><y>0 4</y></PiecewiseLinearFunction>");
  EXPECT_EQ(pl->value(1.0), 2.0);
  const auto pc = fn("<PiecewiseConstantFunction><x>0 2</x><y>3 4</y></PiecewiseConstantFunction>");
  EXPECT_EQ(pc->value(1.0), 3.0);
  const auto sine = fn("<Sine><amplitude>2</amplitude><omega>1</omega><phase>0</phase><offset>1</offset></Sine>");
  EXPECT_DOUBLE_EQ(sine->value(std::numbers::pi / 2), 3.0);
  const auto step =
      fn("<StepFunction><transition_start_time>0</transition_start_time>"
         "<transition_end_time>1</transition_end_time><start_value>0</start_value>"
         "<end_value>2</end_value></StepFunction>");
  EXPECT_EQ(step->value(0.5), 1.0);
}

// ---------------------------------------------------------------------------------------------
// Errors name the element

TEST(ReadFunction, ErrorsNameTheElement) {
  auto e = input_error_of([] { fn("<SimmSpline name='f'><x>0 1 2</x><y>0 1</y></SimmSpline>"); });
  EXPECT_NE(e.where().find("SimmSpline[@name='f']"), std::string::npos) << e.where();
  EXPECT_NE(e.message().find("same length"), std::string::npos) << e.message();
  EXPECT_EQ(e.file(), "snippet.osim");

  e = input_error_of([] { fn("<NaturalCubicSpline><x>0 2 1</x><y>0 1 2</y></NaturalCubicSpline>"); });
  EXPECT_NE(e.where().find("NaturalCubicSpline"), std::string::npos) << e.where();
  EXPECT_NE(e.message().find("strictly increasing"), std::string::npos) << e.message();

  EXPECT_NO_THROW(fn("<SimmSpline><x>0 1</x><y>0 0</y></SimmSpline>"));  // two points are enough
  e = input_error_of([] { fn("<SimmSpline><x>0</x><y>0</y></SimmSpline>"); });
  EXPECT_NE(e.message().find("at least 2 points"), std::string::npos) << e.message();

  e = input_error_of([] { fn("<SimmSpline><y>0 1</y></SimmSpline>"); });
  EXPECT_NE(e.message().find("<x>"), std::string::npos) << e.message();

  e = input_error_of([] { fn("<SimmSpline><x>0 a 2</x><y>0 1 2</y></SimmSpline>"); });
  EXPECT_NE(e.where().find("SimmSpline/x"), std::string::npos) << e.where();

  e = input_error_of([] { fn("<FooFunction name='function'/>"); });
  EXPECT_NE(e.message().find("unknown function type <FooFunction>"), std::string::npos) << e.message();
  EXPECT_NE(e.message().find("SimmSpline"), std::string::npos) << e.message();  // the supported list
  EXPECT_NE(e.message().find("GCVSpline"), std::string::npos) << e.message();

  e = input_error_of([] { fn("<MultivariatePolynomialFunction name='function'/>"); });
  EXPECT_NE(e.message().find("does not evaluate"), std::string::npos) << e.message();
  EXPECT_NE(e.where().find("MultivariatePolynomialFunction"), std::string::npos) << e.where();

  e = input_error_of([] { fn("<LinearFunction><coefficients>1 2 3</coefficients></LinearFunction>"); });
  EXPECT_NE(e.message().find("2 coefficients"), std::string::npos) << e.message();

  e = input_error_of([] { fn("<MultiplierFunction name='m'><scale>2</scale></MultiplierFunction>"); });
  EXPECT_NE(e.where().find("MultiplierFunction[@name='m']"), std::string::npos) << e.where();
  EXPECT_NE(e.message().find("inner function"), std::string::npos) << e.message();

  e = input_error_of([] { fn("<GCVSpline><half_order>3</half_order><x>0 1 2</x><y>0 1 2</y></GCVSpline>"); });
  EXPECT_NE(e.message().find("at least 6 points"), std::string::npos) << e.message();

  e = input_error_of([] {
    fn("<StepFunction><transition_start_time>1</transition_start_time>"
       "<transition_end_time>1</transition_end_time></StepFunction>");
  });
  EXPECT_NE(e.where().find("StepFunction"), std::string::npos);

  // Inside owners: a wrapped unknown type, a named element that is not a function.
  e = input_error_of(
      [] { prop("<TransformAxis name='t'><function><Splinee/></function></TransformAxis>", "function"); });
  EXPECT_NE(e.where().find("TransformAxis[@name='t']/function/Splinee"), std::string::npos) << e.where();
  e = input_error_of([] { prop("<TransformAxis><axis name='function'>1 0 0</axis></TransformAxis>", "function"); });
  EXPECT_NE(e.message().find("not a function type"), std::string::npos) << e.message();
  // The inner function's own error names the inner element.
  e = input_error_of([] {
    prop(
        "<TransformAxis><MultiplierFunction name='function'><function><SimmSpline><x>1 0</x><y>0 1</y>"
        "</SimmSpline></function></MultiplierFunction></TransformAxis>",
        "function");
  });
  EXPECT_NE(e.where().find("MultiplierFunction[@name='function']/function/SimmSpline"), std::string::npos) << e.where();
}

// ---------------------------------------------------------------------------------------------
// Every function in the shared models

bool has_function_ancestor(pugi::xml_node n) {
  for (auto p = n.parent(); p && p.type() == pugi::node_element; p = p.parent()) {
    if (is_function_type(p.name())) return true;
  }
  return false;
}

bool is_supported(std::string_view tag) {
  const auto& s = supported_function_types();
  return std::find(s.begin(), s.end(), tag) != s.end();
}

TEST(SharedData, EveryFunctionInEveryModelReads) {
  const auto root = test::data("");
  ASSERT_TRUE(std::filesystem::is_directory(root)) << root;
  std::size_t files = 0, through_owners = 0, refused_curves = 0;
  std::map<std::string, std::size_t> by_type;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".osim") continue;
    ++files;
    const auto doc = xml::load(entry.path());
    std::set<const void*> found;  // function elements reached from their owners
    std::vector<pugi::xml_node> elements;
    for (auto n : doc->doc.select_nodes("//*")) elements.push_back(n.node());
    for (const auto& e : elements) {
      const std::string_view tag = e.name();
      std::vector<const char*> properties;
      if (tag == "TransformAxis") properties = {"function"};
      if (tag == "MovingPathPoint") properties = {"x_location", "y_location", "z_location"};
      if (tag == "CoordinateCouplerConstraint") properties = {"coupled_coordinates_function"};
      if (tag == "Ligament") properties = {"force_length_curve"};  // MoBL-ARMS's shoulder ligaments
      for (const char* p : properties) {
        const auto fe = find_function_element(*doc, e, p);
        if (!fe) continue;
        found.insert(fe.internal_object());
        std::unique_ptr<Function> f;
        ASSERT_NO_THROW(f = read_function(*doc, fe)) << entry.path() << " " << xml::element_path(fe);
        ASSERT_TRUE(f);
        EXPECT_TRUE(std::isfinite(f->value(0.1))) << entry.path() << " " << xml::element_path(fe);
        ++through_owners;
        ++by_type[std::string(f->type_name())];
      }
    }
    for (const auto& e : elements) {
      const std::string_view tag = e.name();
      if (!is_function_type(tag)) continue;
      if (is_supported(tag)) {
        // Readable on its own, nested ones included; and every outermost one belongs to an owner.
        EXPECT_NO_THROW(read_function(*doc, e)) << entry.path() << " " << xml::element_path(e);
        if (!has_function_ancestor(e)) {
          EXPECT_TRUE(found.count(e.internal_object()))
              << "not reached from an owner: " << entry.path() << " " << xml::element_path(e);
        }
      } else {
        // Muscle curves (Millard muscles) are OpenSim Functions that kinematics never evaluates.
        const auto err = input_error_of([&] { read_function(*doc, e); });
        EXPECT_NE(err.message().find("does not evaluate"), std::string::npos) << err.message();
        ++refused_curves;
      }
    }
  }
  EXPECT_GE(files, 30u);
  EXPECT_GT(through_owners, 1500u);
  for (const char* t : {"Constant", "LinearFunction", "SimmSpline", "MultiplierFunction", "PolynomialFunction"}) {
    EXPECT_GT(by_type[t], 0u) << t;
  }
  EXPECT_GT(refused_curves, 0u);
}

}  // namespace
}  // namespace osimskin::osim
