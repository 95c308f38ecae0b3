// Locale-independent number parsing shared by every reader.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace osimskin {

// Parses a whole token as a double: decimal, e-notation, a leading '+', and the spellings of
// infinity and NaN that OpenSim and motion-capture software write (inf, Inf, -Inf, NaN, nan,
// 1.#INF, 1.#QNAN, -1.#IND). Returns nullopt if the token is not entirely a number.
std::optional<double> parse_double(std::string_view token);

// Splits on spaces, tabs, CR and LF and parses every token; nullopt if any token is not a number.
std::optional<std::vector<double>> parse_doubles(std::string_view text);

// Trims ASCII whitespace (space, tab, CR, LF) from both ends.
std::string_view trim(std::string_view s);

// ASCII case-insensitive equality.
bool iequals(std::string_view a, std::string_view b);

// The text with ASCII letters in lower case (other bytes kept: names, extensions, XML flags).
std::string ascii_lower(std::string_view s);

// Hands out the lines of a text one at a time, without their terminators. A line ends at LF,
// CRLF or a lone CR (files saved by old Mac tools), so the numbering matches an editor's; a
// UTF-8 byte-order mark is skipped. Copyable, so a caller can look ahead and step back.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text);
  bool next(std::string_view& line);
  // The next line that is not blank; false at the end of the text.
  bool next_nonblank(std::string_view& line);
  std::size_t number() const { return number_; }  // 1-based, of the line last returned
  // The text after the line last returned.
  std::string_view rest() const { return text_.substr(offset_); }

 private:
  std::string_view text_;
  std::size_t offset_ = 0;
  std::size_t number_ = 0;
};

}  // namespace osimskin
