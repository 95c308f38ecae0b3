#include "osimskin/core/error.hpp"

namespace osimskin {

namespace {
std::string compose(const std::string& file, const std::string& where, const std::string& message) {
  // "file:12: ..." for lines, "file: <element>: ..." for XML paths.
  if (where.rfind("line ", 0) == 0) return fmt::format("{}:{}: {}", file, where.substr(5), message);
  if (!where.empty()) return file.empty() ? fmt::format("{}: {}", where, message) : fmt::format("{}: {}: {}", file, where, message);
  return file.empty() ? message : fmt::format("{}: {}", file, message);
}
}  // namespace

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
