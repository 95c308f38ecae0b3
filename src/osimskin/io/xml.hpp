// XML access for OpenSim files, with errors that name the file and the element path.
//
// pugixml is not namespace-aware, so element names with "::" (legal XML 1.0, found in old
// OpenSim files) load; bytes that are not UTF-8 in free text are kept as they are.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <pugixml.hpp>

namespace osimskin::xml {

struct Document {
  std::filesystem::path file;
  pugi::xml_document doc;
  std::string source;  // kept to map byte offsets to line numbers
};

// Loads an XML file; InputError (with the line) if it is missing or not well-formed.
std::unique_ptr<Document> load(const std::filesystem::path& file);
// Parses XML from memory (fuzzers, tests); `file` names it in errors.
std::unique_ptr<Document> parse(std::string source, const std::filesystem::path& file);

// "/OpenSimDocument/Model/BodySet/objects/Body[@name='pelvis']/mass": the node's place, for errors.
std::string element_path(pugi::xml_node node);

// The 1-based line of a node in its document (0 if unknown).
std::size_t line_of(const Document& doc, pugi::xml_node node);

// Location string for errors: "line 12, /OpenSimDocument/...".
std::string where(const Document& doc, pugi::xml_node node);

// [[noreturn]] error at a node.
[[noreturn]] void fail(const Document& doc, pugi::xml_node node, const std::string& message);

// Trimmed text of a child element, or nullopt if the child is absent.
std::optional<std::string> child_text(pugi::xml_node node, const char* child);

// Typed access to a child element's text; `fallback` when the child is absent; InputError
// naming the element when the text is not of the expected type.
double child_double(const Document& doc, pugi::xml_node node, const char* child, double fallback);
double child_double_required(const Document& doc, pugi::xml_node node, const char* child);
bool child_bool(const Document& doc, pugi::xml_node node, const char* child, bool fallback);
int child_int(const Document& doc, pugi::xml_node node, const char* child, int fallback);
Eigen::Vector3d child_vec3(const Document& doc, pugi::xml_node node, const char* child,
                           const Eigen::Vector3d& fallback);
std::vector<double> child_doubles(const Document& doc, pugi::xml_node node, const char* child);

// Parses a node's own text as numbers; InputError naming the element otherwise.
std::vector<double> doubles_of(const Document& doc, pugi::xml_node node);

// Whitespace-separated words of a child element (e.g. <coordinates>hip_flexion_r</coordinates>).
std::vector<std::string> child_words(pugi::xml_node node, const char* child);

// The object element of an OpenSim document, found as OpenSim's XMLDocument::getRootDataElement
// finds it: by position, the first element inside <OpenSimDocument> (or the root element of a
// file without that wrapper, as before OpenSim 1.6), whatever its name. When its name is not
// `expected` (OpenSim's own IK test spells it <InverseKinemtaticsTool>), a warning naming the
// file, the line and both names is appended to `warnings`. InputError when there is no element,
// or when it is another kind of OpenSim document (<ScaleTool> given as an IK setup, a <Model>...),
// which OpenSim would read as nothing useful.
pugi::xml_node root_data_element(const Document& doc, std::string_view expected, std::vector<std::string>& warnings);

// The element's "name" attribute ("" if none).
std::string name_of(pugi::xml_node node);

}  // namespace osimskin::xml
