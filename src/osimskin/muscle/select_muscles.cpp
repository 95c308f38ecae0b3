// A muscle list "a,b,c" (intensity.hpp): names and `*` patterns to flags per model muscle.
#include <algorithm>
#include <string>

#include "osimskin/core/error.hpp"
#include "osimskin/muscle/intensity.hpp"

namespace osimskin::muscle {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// `*` matches any run of characters, everything else itself (iterative, with backtracking to
// the last star).
bool glob_match(std::string_view pattern, std::string_view name) {
  std::size_t p = 0, n = 0, star = std::string_view::npos, mark = 0;
  while (n < name.size()) {
    if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      mark = n;
    } else if (p < pattern.size() && pattern[p] == name[n]) {
      ++p;
      ++n;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      n = ++mark;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

// Levenshtein distance, case-insensitive (a typo's case is a typo too).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// Up to three muscle names close to `name`: within a third of its length in edits (at least 2),
// or sharing its stem before the side suffix (`soleus` for `soleus_r`).
std::string suggestions(const osim::Model& model, std::string_view name) {
  std::vector<std::pair<std::size_t, std::string>> close;
  const std::size_t limit = std::max<std::size_t>(2, name.size() / 3);
  for (const auto& m : model.muscles) {
    const std::size_t d = edit_distance(name, m.name);
    const bool prefix =
        name.size() >= 3 && m.name.size() > name.size() &&
        std::equal(name.begin(), name.end(), m.name.begin(), [](char x, char y) { return lower(x) == lower(y); });
    if (d <= limit || prefix) close.emplace_back(prefix ? 0 : d, m.name);
  }
  std::stable_sort(close.begin(), close.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  if (close.size() > 3) close.resize(3);
  std::string out;
  for (const auto& c : close) out += (out.empty() ? "" : ", ") + c.second;
  return out;
}

}  // namespace

std::vector<bool> select_muscles(const osim::Model& model, std::string_view comma_list) {
  std::vector<bool> shown(model.muscles.size(), false);
  bool any = false;
  std::string_view rest = comma_list;
  while (true) {
    const std::size_t comma = rest.find(',');
    const std::string_view item = trim(rest.substr(0, comma));
    if (!item.empty()) {
      any = true;
      bool matched = false;
      for (std::size_t m = 0; m < model.muscles.size(); ++m) {
        if (glob_match(item, model.muscles[m].name)) {
          shown[m] = true;
          matched = true;
        }
      }
      if (!matched) {
        const std::string close = suggestions(model, item);
        const std::string first = model.muscles.empty() ? std::string() : model.muscles.front().name;
        if (!close.empty()) {
          throw_input("", "muscle list", "no muscle of model '{}' is named '{}'; did you mean {}?", model.name, item,
                      close);
        }
        throw_input(
            "", "muscle list",
            "no muscle of model '{}' is named '{}' (expected names of its {} muscles, e.g. '{}', or a pattern such as '*_r')",
            model.name, item, model.muscles.size(), first);
      }
    }
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  if (!any)
    throw_input("", "muscle list",
                "expected a comma-separated list of muscle names (e.g. 'soleus_r,gasmed_r' or 'gas*_r'), got '{}'",
                comma_list);
  return shown;
}

}  // namespace osimskin::muscle
