#include "osimskin/app/viewer_script.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <sstream>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"

namespace osimskin::app::viewer {

namespace {

struct Verb {
  const char* name;
  int min_args, max_args;
  int numbers;  // how many leading arguments must be numbers
};
constexpr Verb kVerbs[] = {
    {"play", 0, 1, 1},    {"wait", 0, 1, 1},   {"pause", 0, 0, 0},  {"resume", 0, 0, 0},     {"frame", 1, 1, 1},
    {"time", 1, 1, 1},    {"step", 0, 1, 1},   {"speed", 1, 1, 1},  {"loop", 1, 1, 0},       {"toggle", 1, 1, 0},
    {"show", 1, 1, 0},    {"hide", 1, 1, 0},   {"key", 1, 1, 0},    {"camera", 1, 1, 0},     {"orbit", 2, 2, 2},
    {"zoom", 1, 1, 1},    {"pan", 2, 2, 2},    {"stage", 1, 1, 0},  {"layout", 1, 1, 0},     {"set", 2, 2, 0},
    {"muscles", 1, 1, 0}, {"select", 1, 1, 0}, {"hover", 2, 2, 2},  {"screenshot", 1, 1, 0}, {"window-shot", 1, 1, 0},
    {"record", 1, 1, 0},  {"stop", 0, 0, 0},   {"reload", 0, 0, 0}, {"stats", 0, 0, 0},      {"quit", 0, 0, 0},
};

const std::map<std::string, int>& named_keys() {
  static const std::map<std::string, int> keys{
      {"space", GLFW_KEY_SPACE},   {"left", GLFW_KEY_LEFT},   {"right", GLFW_KEY_RIGHT},
      {"up", GLFW_KEY_UP},         {"down", GLFW_KEY_DOWN},   {"home", GLFW_KEY_HOME},
      {"end", GLFW_KEY_END},       {"tab", GLFW_KEY_TAB},     {"esc", GLFW_KEY_ESCAPE},
      {"escape", GLFW_KEY_ESCAPE}, {"f1", GLFW_KEY_F1},       {"enter", GLFW_KEY_ENTER},
      {"plus", GLFW_KEY_EQUAL},    {"minus", GLFW_KEY_MINUS}, {"backspace", GLFW_KEY_BACKSPACE}};
  return keys;
}

std::string verb_list() {
  std::string out;
  for (const auto& v : kVerbs) out += (out.empty() ? "" : ", ") + std::string(v.name);
  return out;
}

}  // namespace

bool key_from_name(const std::string& name_in, int& key, int& mods) {
  std::string name = ascii_lower(name_in);
  mods = 0;
  if (name.rfind("shift+", 0) == 0) {
    mods = GLFW_MOD_SHIFT;
    name = name.substr(6);
  }
  if (const auto it = named_keys().find(name); it != named_keys().end()) {
    key = it->second;
    return true;
  }
  if (name.size() == 1) {
    const char c = name[0];
    // GLFW's printable key codes are their ASCII upper-case characters.
    if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9')) {
      key = std::toupper(static_cast<unsigned char>(c));
      return true;
    }
    switch (c) {
      case '[': key = GLFW_KEY_LEFT_BRACKET; return true;
      case ']': key = GLFW_KEY_RIGHT_BRACKET; return true;
      case '=':
      case '+': key = GLFW_KEY_EQUAL; return true;
      case '-': key = GLFW_KEY_MINUS; return true;
      default: break;
    }
  }
  return false;
}

std::vector<ScriptCommand> parse_script(const std::string& text_in) {
  std::string text = text_in;
  if (!text.empty() && text[0] == '@') {
    std::ifstream in(text.substr(1));
    if (!in) throw InputError(text.substr(1), "--script", "cannot read the script file");
    std::ostringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  std::vector<ScriptCommand> out;
  std::string piece;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream commands(line);
    while (std::getline(commands, piece, ';')) {
      std::istringstream words(piece);
      ScriptCommand c;
      std::string w;
      while (words >> w) (c.verb.empty() ? c.verb : c.args.emplace_back()) = w;
      if (c.verb.empty()) continue;
      c.text = piece.substr(piece.find_first_not_of(" \t"));
      c.text.erase(c.text.find_last_not_of(" \t\r") + 1);
      c.verb = ascii_lower(c.verb);
      const auto v =
          std::find_if(std::begin(kVerbs), std::end(kVerbs), [&](const Verb& x) { return c.verb == x.name; });
      if (v == std::end(kVerbs)) {
        throw InputError("", "--script",
                         fmt::format("'{}': unknown command '{}'; expected one of {}", c.text, c.verb, verb_list()));
      }
      const int n = static_cast<int>(c.args.size());
      if (n < v->min_args || n > v->max_args) {
        throw InputError("", "--script",
                         fmt::format("'{}': {} takes {} argument{}", c.text, c.verb,
                                     v->min_args == v->max_args ? std::to_string(v->min_args)
                                                                : fmt::format("{} to {}", v->min_args, v->max_args),
                                     v->max_args == 1 ? "" : "s"));
      }
      for (int k = 0; k < std::min(n, v->numbers); ++k) {
        if (!parse_double(c.args[static_cast<std::size_t>(k)])) {
          throw InputError("", "--script",
                           fmt::format("'{}': '{}' is not a number", c.text, c.args[static_cast<std::size_t>(k)]));
        }
      }
      if (c.verb == "key") {
        int key = 0, mods = 0;
        if (!key_from_name(c.args[0], key, mods)) {
          throw InputError("", "--script",
                           fmt::format("'{}': unknown key '{}'; expected a letter or digit, [, ], +, -, space, left, "
                                       "right, up, down, home, end, tab, esc, f1, enter (shift+ in front for shift)",
                                       c.text, c.args[0]));
        }
      }
      out.push_back(std::move(c));
    }
  }
  return out;
}

}  // namespace osimskin::app::viewer
