#include "osimskin/core/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <system_error>

#include "osimskin/core/error.hpp"

namespace osimskin {

namespace fs = std::filesystem;

namespace {

std::string errno_text(int error) { return std::generic_category().message(error); }

// The temporary files this process has open, for the SIGINT/SIGTERM/SIGHUP handler to remove:
// fixed slots, so that the handler touches no allocator or lock. A slot is free (0), being
// written (1) or holds a live path (2); more temporaries at once than slots are left to the
// next run's sweep.
struct TemporarySlot {
  std::atomic<int> state{0};
  std::array<char, 4096> path{};
};
std::array<TemporarySlot, 32> g_temporaries;

void remove_temporaries_and_die(int signal_number) {
  for (auto& slot : g_temporaries) {
    if (slot.state.load() == 2) ::unlink(slot.path.data());
  }
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

// Installs the handler for signals whose action is still the default (a program that set its
// own keeps it).
void install_signal_cleanup() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
      struct sigaction current {};
      if (::sigaction(sig, nullptr, &current) == 0 && current.sa_handler == SIG_DFL) {
        struct sigaction action {};
        action.sa_handler = remove_temporaries_and_die;
        sigemptyset(&action.sa_mask);
        ::sigaction(sig, &action, nullptr);
      }
    }
  });
}

void remember_temporary(const fs::path& file) {
  install_signal_cleanup();
  const std::string& text = file.native();
  if (text.size() >= TemporarySlot{}.path.size()) return;
  for (auto& slot : g_temporaries) {
    int expected = 0;
    if (slot.state.compare_exchange_strong(expected, 1)) {
      std::memcpy(slot.path.data(), text.c_str(), text.size() + 1);
      slot.state.store(2);
      return;
    }
  }
}

// Removes temporaries of our naming pattern for `out` whose process is gone (a run killed with
// SIGKILL, or a machine that lost power), so that they do not pile up beside the output.
void sweep_stale_temporaries(const fs::path& stem, const fs::path& folder) {
  const std::string prefix = stem.string() + ".";
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = name.substr(prefix.size());  // PID.N
    const std::size_t dot = rest.find('.');
    if (dot == 0 || dot == std::string::npos) continue;
    char* end_of_pid = nullptr;
    const long pid = std::strtol(rest.c_str(), &end_of_pid, 10);
    if (end_of_pid != rest.c_str() + dot || pid <= 0 || pid == static_cast<long>(::getpid())) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    std::error_code ignored;
    fs::remove(it->path(), ignored);
  }
}

void forget_temporary(const fs::path& file) {
  for (auto& slot : g_temporaries) {
    if (slot.state.load() == 2 && file.native() == slot.path.data()) {
      slot.state.store(0);
      return;
    }
  }
}

}  // namespace

// O_EXCL makes the name ours, so two processes writing the same output never share a temporary file.
fs::path create_temporary_beside(const fs::path& out, const fs::path& folder) {
  static std::atomic<unsigned> counter{0};
  const std::string stem = fmt::format(".{}.tmp", out.filename().string());
  sweep_stale_temporaries(stem, folder);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path candidate =
        folder / fmt::format("{}.{}.{}", stem, static_cast<long>(::getpid()), counter.fetch_add(1));
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      remember_temporary(candidate);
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

namespace {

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

OutputPath resolve_output_path(const fs::path& out) {
  if (out.empty() || !out.has_filename()) {
    throw InputError(out.string(), "", "not a file name (expected a path to the output file)");
  }
  std::error_code ec;
  OutputPath result{out, false};
  // Follow a chain of links by hand: a dangling link's target is created (as a shell's
  // redirection would), which weakly_canonical would not see through.
  for (int hops = 0; fs::is_symlink(fs::symlink_status(result.path, ec)); ++hops) {
    if (hops == 40) throw InputError(out.string(), "", "cannot follow the symbolic link: too many levels (a loop?)");
    const fs::path next = fs::read_symlink(result.path, ec);
    if (ec) throw InputError(out.string(), "", fmt::format("cannot follow the symbolic link: {}", ec.message()));
    result.path = next.is_absolute() ? next : result.path.parent_path() / next;
  }
  const fs::file_status status = fs::status(result.path, ec);
  if (ec || !fs::exists(status) || fs::is_regular_file(status)) return result;
  if (fs::is_directory(status)) throw InputError(out.string(), "", "is a folder (expected a path to the output file)");
  if (fs::is_character_file(status)) {
    result.write_through = true;
    return result;
  }
  if (fs::is_fifo(status)) {
    // Opening a FIFO for writing waits for a reader; without one, refuse rather than hang.
    const int fd = ::open(result.path.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
      throw InputError(
          out.string(), "",
          fmt::format("is a FIFO that nobody reads ({}); expected a file, or a FIFO with a reader", errno_text(errno)));
    }
    ::close(fd);
    result.write_through = true;
    return result;
  }
  throw InputError(out.string(), "",
                   fmt::format("is a {}, not a regular file (expected a path to the output file)",
                               fs::is_socket(status)       ? "socket"
                               : fs::is_block_file(status) ? "block device"
                                                           : "special file"));
}

void write_file_atomically(const fs::path& requested, const std::function<void(std::ostream&)>& writer) {
  const OutputPath target = resolve_output_path(requested);
  if (target.write_through) {
    std::ofstream stream(target.path, std::ios::binary);
    if (!stream) throw InputError(requested.string(), "", "cannot open it for writing");
    writer(stream);
    stream.flush();
    if (!stream) throw InputError(requested.string(), "", "writing failed (is the device full?)");
    return;
  }
  const fs::path& out = target.path;
  const fs::path folder = out.has_parent_path() ? out.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw InputError(
        out.string(), "",
        fmt::format("cannot write: the folder '{}' does not exist (expected an existing folder)", folder.string()));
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
    commit_temporary(temporary, out);
  } catch (...) {
    discard_temporary(temporary);
    throw;
  }
}

void commit_temporary(const fs::path& temporary, const fs::path& out) {
  sync_to_disk(temporary, out);
  std::error_code ec;
  // Keep a replaced file's permissions (a user who made it private keeps it private).
  if (const auto status = fs::status(out, ec); !ec && fs::is_regular_file(status)) {
    fs::permissions(temporary, status.permissions(), fs::perm_options::replace, ec);
  }
  fs::rename(temporary, out, ec);
  if (ec) throw InputError(out.string(), "", fmt::format("cannot move the written file into place: {}", ec.message()));
  forget_temporary(temporary);
  sync_folder(out.has_parent_path() ? out.parent_path() : fs::path("."));
}

void discard_temporary(const fs::path& temporary) {
  std::error_code ignored;
  fs::remove(temporary, ignored);
  forget_temporary(temporary);
}

}  // namespace osimskin
