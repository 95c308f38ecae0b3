// Errors that reach the user. InputError is bad input (exit code 2): it names the file and
// where in it (a line, or an XML element path) and what was expected. Anything else that
// escapes to main is an internal failure (exit code 1).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace osimskin {

// `text` made safe to print: control bytes (NUL included; tab and line break kept) and bytes
// that are not valid UTF-8 become \xNN, so that a message quoting a hostile file is neither cut
// short nor raw binary on the terminal, and is valid UTF-8 in JSON.
std::string printable(std::string_view text);

// InputError::what() is printable(): composed of file, where and message, each escaped.
class InputError : public std::runtime_error {
 public:
  // file: the offending file (may be empty for command-line input); where: "line 12",
  // "/OpenSimDocument/Model/BodySet/objects/Body[3]" or empty; message: what was wrong and
  // what was expected.
  InputError(std::string file, std::string where, std::string message);

  const std::string& file() const noexcept { return file_; }
  const std::string& where() const noexcept { return where_; }
  const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  std::string where_;
  std::string message_;
};

// An InputError at a line of a text file ("file:12: message").
[[noreturn]] void throw_at_line(const std::filesystem::path& file, std::size_t line, const std::string& message);

// An InputError without a location inside the file ("file: message").
[[noreturn]] void throw_in_file(const std::filesystem::path& file, const std::string& message);

template <typename... Args>
[[noreturn]] void throw_input(const std::filesystem::path& file, std::string where, fmt::format_string<Args...> format,
                              Args&&... args) {
  throw InputError(file.string(), std::move(where), fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace osimskin
