#include "osimskin/core/parse.hpp"

#include <charconv>
#include <cmath>
#include <limits>

namespace osimskin {

std::string_view trim(std::string_view s) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

std::string ascii_lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

LineCursor::LineCursor(std::string_view text) : text_(text) {
  if (text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);  // UTF-8 byte-order mark
}

bool LineCursor::next(std::string_view& line) {
  if (offset_ >= text_.size()) return false;
  const std::size_t end = text_.find_first_of("\r\n", offset_);
  if (end == std::string_view::npos) {
    line = text_.substr(offset_);
    offset_ = text_.size();
  } else {
    line = text_.substr(offset_, end - offset_);
    offset_ = end + ((text_[end] == '\r' && end + 1 < text_.size() && text_[end + 1] == '\n') ? 2 : 1);
  }
  ++number_;
  return true;
}

bool LineCursor::next_nonblank(std::string_view& line) {
  while (next(line)) {
    if (!trim(line).empty()) return true;
  }
  return false;
}

std::optional<double> parse_double(std::string_view token) {
  token = trim(token);
  if (token.empty()) return std::nullopt;
  bool negative = false;
  std::string_view body = token;
  if (body.front() == '+' || body.front() == '-') {
    negative = body.front() == '-';
    body.remove_prefix(1);
    if (body.empty() || body.front() == '+' || body.front() == '-') return std::nullopt;
  }
  // MSVC-era spellings: 1.#INF, 1.#QNAN, 1.#IND, 1.#SNAN.
  if (const auto hash = body.find(".#"); hash != std::string_view::npos) {
    const std::string_view tag = body.substr(hash + 2);
    if (iequals(tag.substr(0, 3), "INF")) {
      return negative ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    }
    if (iequals(tag.substr(0, 3), "IND") || iequals(tag.substr(0, 4), "QNAN") || iequals(tag.substr(0, 4), "SNAN")) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    return std::nullopt;
  }
  double value = 0.0;
  const char* first = body.data();
  const char* last = body.data() + body.size();
  const auto result = std::from_chars(first, last, value, std::chars_format::general);
  if (result.ec == std::errc::result_out_of_range) {
    // Denormal underflow or overflow: keep the sign, saturate as strtod would.
    value = (body.find_first_of("eE") != std::string_view::npos && body.find("e-") != std::string_view::npos)
                ? 0.0
                : std::numeric_limits<double>::infinity();
  } else if (result.ec != std::errc() || result.ptr != last) {
    return std::nullopt;
  }
  return negative ? -value : value;
}

std::optional<std::vector<double>> parse_doubles(std::string_view text) {
  std::vector<double> values;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r' || text[i] == '\n')) ++i;
    if (i >= text.size()) break;
    std::size_t j = i;
    while (j < text.size() && !(text[j] == ' ' || text[j] == '\t' || text[j] == '\r' || text[j] == '\n')) ++j;
    const auto v = parse_double(text.substr(i, j - i));
    if (!v) return std::nullopt;
    values.push_back(*v);
    i = j;
  }
  return values;
}

}  // namespace osimskin
