#include "osimskin/core/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

#include "osimskin/core/error.hpp"

namespace osimskin {

namespace fs = std::filesystem;

namespace {

std::string errno_text(int error) { return std::generic_category().message(error); }

// Creates a new, empty file beside `out` that no other writer can have claimed: O_EXCL makes
// the name ours, so two processes writing the same output never share a temporary file.
fs::path create_temporary_beside(const fs::path& out, const fs::path& folder) {
  static std::atomic<unsigned> counter{0};
  const std::string stem = fmt::format(".{}.tmp", out.filename().string());
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path candidate =
        folder / fmt::format("{}.{}.{}", stem, static_cast<long>(::getpid()), counter.fetch_add(1));
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      return candidate;
    }
    // A leftover from an earlier process with the same id: try the next name.
    if (errno == EEXIST) continue;
    throw InputError(out.string(), "",
                     fmt::format("cannot create a file in the folder '{}': {} (expected a writable folder)",
                                 folder.string(), errno_text(errno)));
  }
  throw InputError(out.string(), "",
                   fmt::format("cannot find a free temporary file name in the folder '{}'", folder.string()));
}

// Pushes the file's data to the device so that the rename cannot land before the contents.
void sync_to_disk(const fs::path& file, const fs::path& out) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || ::fsync(fd) != 0) {
    const int error = errno;
    if (fd >= 0) ::close(fd);
    throw InputError(out.string(), "", fmt::format("cannot flush the written data to disk: {}", errno_text(error)));
  }
  ::close(fd);
}

// Best effort: makes the rename itself durable; a failure here loses nothing already written.
void sync_folder(const fs::path& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

void write_file_atomically(const fs::path& out, const std::function<void(std::ostream&)>& writer) {
  if (out.empty() || !out.has_filename()) {
    throw InputError(out.string(), "", "not a file name (expected a path to the output file)");
  }
  const fs::path folder = out.has_parent_path() ? out.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw InputError(out.string(), "",
                     fmt::format("cannot write: the folder '{}' does not exist (expected an existing folder)",
                                 folder.string()));
  }
  if (fs::is_directory(out, ec)) {
    throw InputError(out.string(), "", "is a folder (expected a path to the output file)");
  }

  const fs::path temporary = create_temporary_beside(out, folder);
  try {
    {
      std::ofstream stream(temporary, std::ios::binary | std::ios::trunc);
      if (!stream) {
        throw InputError(out.string(), "", fmt::format("cannot open '{}' for writing", temporary.string()));
      }
      writer(stream);
      stream.flush();
      if (!stream) {
        throw InputError(out.string(), "", "writing failed (is the disk full?)");
      }
      stream.close();
      if (stream.fail()) {
        throw InputError(out.string(), "", "closing the written file failed (is the disk full?)");
      }
    }
    sync_to_disk(temporary, out);
    // Keep a replaced file's permissions (a user who made it private keeps it private).
    if (const auto status = fs::status(out, ec); !ec && fs::is_regular_file(status)) {
      fs::permissions(temporary, status.permissions(), fs::perm_options::replace, ec);
    }
    fs::rename(temporary, out, ec);
    if (ec) {
      throw InputError(out.string(), "", fmt::format("cannot move the written file into place: {}", ec.message()));
    }
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  sync_folder(folder);
}

}  // namespace osimskin
