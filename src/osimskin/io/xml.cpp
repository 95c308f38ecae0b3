#include "osimskin/io/xml.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "osimskin/core/error.hpp"
#include "osimskin/core/input_file.hpp"
#include "osimskin/core/parse.hpp"

namespace osimskin::xml {

namespace {
std::size_t line_at_offset(const std::string& source, std::ptrdiff_t offset) {
  if (offset < 0) return 0;
  const auto end = source.begin() + std::min<std::ptrdiff_t>(offset, static_cast<std::ptrdiff_t>(source.size()));
  return 1 + static_cast<std::size_t>(std::count(source.begin(), end, '\n'));
}

// The encoding the XML declaration names (`<?xml version="1.0" encoding="ISO-8859-1"?>`), as
// pugixml should read it: models written on Windows declare Latin-1 and hold accented names in
// it, which read as UTF-8 became invalid UTF-8 in JSON, glTF and the page.
pugi::xml_encoding declared_encoding(const std::string& source, const std::filesystem::path& file) {
  const std::string head = source.substr(0, std::min<std::size_t>(source.size(), 256));
  if (head.rfind("<?xml", 0) != 0) return pugi::encoding_utf8;
  const std::size_t end = head.find("?>");
  const std::size_t at = head.find("encoding", 0);
  if (at == std::string::npos || (end != std::string::npos && at > end)) return pugi::encoding_utf8;
  const std::size_t open = head.find_first_of("\"'", at);
  if (open == std::string::npos) return pugi::encoding_utf8;
  const std::size_t close = head.find(head[open], open + 1);
  if (close == std::string::npos) return pugi::encoding_utf8;
  const std::string name = ascii_lower(head.substr(open + 1, close - open - 1));
  if (name == "utf-8" || name == "utf8" || name == "us-ascii" || name == "ascii") return pugi::encoding_utf8;
  if (name == "iso-8859-1" || name == "iso8859-1" || name == "latin1" || name == "latin-1" || name == "l1" ||
      name == "windows-1252" || name == "cp1252") {
    return pugi::encoding_latin1;  // windows-1252's 0x80-0x9f extras read as control characters
  }
  if (name.rfind("utf-16", 0) == 0 || name.rfind("utf-32", 0) == 0) return pugi::encoding_auto;  // by the BOM
  throw_at_line(file, 1,
                "the XML declaration names the encoding \"" + head.substr(open + 1, close - open - 1) +
                    "\" (expected UTF-8 or ISO-8859-1)");
}

}  // namespace

std::unique_ptr<Document> parse(std::string source, const std::filesystem::path& file) {
  auto doc = std::make_unique<Document>();
  doc->file = file;
  doc->source = std::move(source);
  const auto result = doc->doc.load_buffer(doc->source.data(), doc->source.size(), pugi::parse_default,
                                           declared_encoding(doc->source, file));
  if (!result) {
    throw_at_line(file, line_at_offset(doc->source, result.offset),
                  std::string("not well-formed XML: ") + result.description());
  }
  return doc;
}

std::unique_ptr<Document> load(const std::filesystem::path& file) {
  return parse(read_input_file(file, "an XML file (an OpenSim model or setup)"), file);
}

std::string element_path(pugi::xml_node node) {
  std::vector<std::string> parts;
  for (auto n = node; n && n.type() == pugi::node_element; n = n.parent()) {
    std::string part = n.name();
    if (const auto name = n.attribute("name"); name) part += "[@name='" + std::string(name.value()) + "']";
    parts.push_back(std::move(part));
  }
  std::string out;
  for (auto it = parts.rbegin(); it != parts.rend(); ++it) out += "/" + *it;
  return out;
}

std::size_t line_of(const Document& doc, pugi::xml_node node) {
  return line_at_offset(doc.source, node.offset_debug());
}

std::string where(const Document& doc, pugi::xml_node node) {
  const auto line = line_of(doc, node);
  return (line ? "line " + std::to_string(line) + ", " : std::string()) + element_path(node);
}

void fail(const Document& doc, pugi::xml_node node, const std::string& message) {
  const auto line = line_of(doc, node);
  throw InputError(doc.file.string(), element_path(node),
                   (line ? "(line " + std::to_string(line) + ") " : std::string()) + message);
}

std::optional<std::string> child_text(pugi::xml_node node, const char* child) {
  const auto c = node.child(child);
  if (!c) return std::nullopt;
  return std::string(trim(c.text().get()));
}

std::vector<double> doubles_of(const Document& doc, pugi::xml_node node) {
  const auto values = parse_doubles(node.text().get());
  if (!values)
    fail(doc, node, "expected numbers separated by spaces, got \"" + std::string(trim(node.text().get())) + "\"");
  return *values;
}

double child_double(const Document& doc, pugi::xml_node node, const char* child, double fallback) {
  const auto c = node.child(child);
  if (!c) return fallback;
  const auto text = trim(c.text().get());
  if (text.empty()) return fallback;
  const auto v = parse_double(text);
  if (!v) fail(doc, c, "expected a number, got \"" + std::string(text) + "\"");
  return *v;
}

double child_double_required(const Document& doc, pugi::xml_node node, const char* child) {
  const auto c = node.child(child);
  if (!c) fail(doc, node, std::string("missing element <") + child + ">");
  const auto v = parse_double(c.text().get());
  if (!v) fail(doc, c, "expected a number, got \"" + std::string(trim(c.text().get())) + "\"");
  return *v;
}

bool child_bool(const Document& doc, pugi::xml_node node, const char* child, bool fallback) {
  const auto c = node.child(child);
  if (!c) return fallback;
  const std::string text = ascii_lower(trim(c.text().get()));
  if (text.empty()) return fallback;
  if (text == "true" || text == "1") return true;
  if (text == "false" || text == "0") return false;
  fail(doc, c, "expected true or false, got \"" + text + "\"");
}

int child_int(const Document& doc, pugi::xml_node node, const char* child, int fallback) {
  const double v = child_double(doc, node, child, fallback);
  if (v != static_cast<int>(v)) fail(doc, node.child(child), "expected an integer");
  return static_cast<int>(v);
}

Eigen::Vector3d child_vec3(const Document& doc, pugi::xml_node node, const char* child,
                           const Eigen::Vector3d& fallback) {
  const auto c = node.child(child);
  if (!c) return fallback;
  const auto values = doubles_of(doc, c);
  if (values.empty()) return fallback;
  if (values.size() != 3) fail(doc, c, "expected three numbers (x y z), got " + std::to_string(values.size()));
  return {values[0], values[1], values[2]};
}

std::vector<double> child_doubles(const Document& doc, pugi::xml_node node, const char* child) {
  const auto c = node.child(child);
  if (!c) return {};
  return doubles_of(doc, c);
}

std::vector<std::string> child_words(pugi::xml_node node, const char* child) {
  std::vector<std::string> words;
  const auto c = node.child(child);
  if (!c) return words;
  std::istringstream in(c.text().get());
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

std::string name_of(pugi::xml_node node) { return node.attribute("name").value(); }

pugi::xml_node root_data_element(const Document& doc, std::string_view expected, std::vector<std::string>& warnings) {
  const pugi::xml_node root = doc.doc.document_element();
  const std::string wanted(expected);
  if (!root) throw_in_file(doc.file, "expected an OpenSim document with a <" + wanted + "> element, found no element");
  pugi::xml_node element = root;
  if (std::string_view(root.name()) == "OpenSimDocument") {
    element = root.find_child([](pugi::xml_node n) { return n.type() == pugi::node_element; });
    if (!element) fail(doc, root, "expected a <" + wanted + "> element inside <OpenSimDocument>, found none");
  }
  // Documents of these kinds are never a misspelling of one another.
  static constexpr std::string_view kKinds[] = {
      "Model",       "InverseKinematicsTool", "ScaleTool", "AnalyzeTool", "InverseDynamicsTool", "CMCTool",  "RRATool",
      "ForwardTool", "ExternalLoads",         "MarkerSet", "ScaleSet",    "IKTaskSet",           "MocoStudy"};
  const std::string_view found = element.name();
  if (found != expected && std::find(std::begin(kKinds), std::end(kKinds), found) != std::end(kKinds)) {
    fail(doc, element, "expected an OpenSim <" + wanted + "> document, found a <" + std::string(found) + "> one");
  }
  if (found != expected) {
    warnings.push_back(doc.file.string() + ": " + where(doc, element) + ": the element is <" + element.name() +
                       ">, not <" + wanted + ">; read as <" + wanted +
                       ">, as OpenSim does, because it is the document's first element");
  }
  return element;
}

}  // namespace osimskin::xml
