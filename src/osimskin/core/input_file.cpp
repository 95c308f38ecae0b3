#include "osimskin/core/input_file.hpp"

#include <fstream>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"

namespace osimskin {

namespace fs = std::filesystem;

std::string read_input_file(const fs::path& file, std::string_view expected, std::uint64_t max_bytes) {
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  if (fs::is_directory(status)) throw_in_file(file, fmt::format("is a folder (expected {})", expected));
  if (fs::exists(status) && !fs::is_regular_file(status)) {
    const char* kind = fs::is_character_file(status) ? "a device"
                       : fs::is_fifo(status)         ? "a FIFO"
                                                     : "not a regular file";
    throw_in_file(file, fmt::format("is {}, which may never end (expected {} on disk)", kind, expected));
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw_in_file(file, fmt::format("cannot open the file (expected a readable file: {})", expected));
  const std::uint64_t size = fs::file_size(file, ec);
  if (ec) throw_in_file(file, "cannot determine the file's size");
  if (size > max_bytes) {
    throw_in_file(
        file, fmt::format("is {:.1f} MiB, more than the {:.0f} MiB an input may be (expected {})",
                          static_cast<double>(size) / (1 << 20), static_cast<double>(max_bytes) / (1 << 20), expected));
  }
  std::string bytes(static_cast<std::size_t>(size), '\0');
  if (size > 0 && !in.read(bytes.data(), static_cast<std::streamsize>(size)))
    throw_in_file(file, "reading the file failed");
  return bytes;
}

}  // namespace osimskin
