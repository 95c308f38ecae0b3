#include "osimskin/core/error.hpp"

namespace osimskin {

namespace {

// Length of the valid UTF-8 sequence starting at s[i] (RFC 3629: no overlongs, no surrogates,
// at most U+10FFFF), or 0.
std::size_t utf8_sequence(std::string_view s, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char b0 = byte(i);
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    n = 2;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    n = 3;
    if (b0 == 0xE0) lo = 0xA0;
    if (b0 == 0xED) hi = 0x9F;
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    n = 4;
    if (b0 == 0xF0) lo = 0x90;
    if (b0 == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  return n;
}

std::string compose(const std::string& file_raw, const std::string& where_raw, const std::string& message_raw) {
  const std::string file = printable(file_raw), where = printable(where_raw), message = printable(message_raw);
  // "file:12: ..." for lines, "file: <element>: ..." for XML paths.
  if (where.rfind("line ", 0) == 0) return fmt::format("{}:{}: {}", file, where.substr(5), message);
  if (!where.empty())
    return file.empty() ? fmt::format("{}: {}", where, message) : fmt::format("{}: {}: {}", file, where, message);
  return file.empty() ? message : fmt::format("{}: {}", file, message);
}

}  // namespace

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x80) {
      if (const std::size_t n = utf8_sequence(text, i)) {
        out.append(text.substr(i, n));
        i += n;
        continue;
      }
    } else if ((c >= 0x20 && c != 0x7F) || c == '\n' || c == '\t') {
      out.push_back(static_cast<char>(c));
      ++i;
      continue;
    }
    out += fmt::format("\\x{:02x}", c);
    ++i;
  }
  return out;
}

InputError::InputError(std::string file, std::string where, std::string message)
    : std::runtime_error(compose(file, where, message)),
      file_(std::move(file)),
      where_(std::move(where)),
      message_(std::move(message)) {}

void throw_at_line(const std::filesystem::path& file, std::size_t line, const std::string& message) {
  throw InputError(file.string(), "line " + std::to_string(line), message);
}

void throw_in_file(const std::filesystem::path& file, const std::string& message) {
  throw InputError(file.string(), "", message);
}

}  // namespace osimskin
