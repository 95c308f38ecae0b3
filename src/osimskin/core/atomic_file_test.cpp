// Outputs that are not plain files: a symbolic link, a character device, a FIFO. Regressions
// from the hostile-input pass: `--bodies /dev/full` (as root) replaced /dev/full with a regular
// file, a link given as output was replaced by a file, and a FIFO would have been renamed over.
#include "osimskin/core/atomic_file.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(AtomicFile, ASymbolicLinkIsWrittenThroughAndStaysALink) {
  const fs::path scratch = test::scratch_dir("atomic-symlink");
  const fs::path target = scratch / "real.sto", link = scratch / "link.sto";
  std::ofstream(target) << "old";
  fs::create_symlink(target, link);
  write_file_atomically(link, [](std::ostream& s) { s << "new"; });
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  EXPECT_EQ(read_text(target), "new");
  // A dangling link: its target is created, as a shell's redirection would.
  const fs::path dangling = scratch / "dangling.sto";
  fs::create_symlink(scratch / "later.sto", dangling);
  write_file_atomically(dangling, [](std::ostream& s) { s << "made"; });
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dangling)));
  EXPECT_EQ(read_text(scratch / "later.sto"), "made");
  // Nothing else left in the folder (no temporary file).
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(scratch)) ++entries;
  EXPECT_EQ(entries, 4u);
  // A loop is refused, naming the link.
  const fs::path a = scratch / "a", b = scratch / "b";
  fs::create_symlink(b, a);
  fs::create_symlink(a, b);
  try {
    write_file_atomically(a, [](std::ostream& s) { s << "x"; });
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), a.string());
  }
}

TEST(AtomicFile, ACharacterDeviceIsWrittenThroughNeverReplaced) {
  ASSERT_TRUE(fs::is_character_file("/dev/null"));
  write_file_atomically("/dev/null", [](std::ostream& s) { s << "discarded\n"; });
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_TRUE(resolve_output_path("/dev/null").write_through);
  if (fs::is_character_file("/dev/full")) {
    // A full device: a clear error, and the device is still a device.
    try {
      write_file_atomically("/dev/full", [](std::ostream& s) { s << std::string(1 << 16, 'x'); });
      ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("writing failed"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(fs::is_character_file("/dev/full"));
  }
}

TEST(AtomicFile, AFifoWithNoReaderIsRefusedAtOnceAndOneWithAReaderGetsTheData) {
  const fs::path scratch = test::scratch_dir("atomic-fifo");
  const fs::path fifo = scratch / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    write_file_atomically(fifo, [](std::ostream& s) { s << "x"; });
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("FIFO that nobody reads"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  EXPECT_TRUE(fs::is_fifo(fifo));
  // With a reader (this process holds the read end open), the data goes through the FIFO.
  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0);
  write_file_atomically(fifo, [](std::ostream& s) { s << "through"; });
  char buffer[16] = {};
  EXPECT_EQ(::read(reader, buffer, sizeof buffer), 7);
  EXPECT_EQ(std::string(buffer), "through");
  ::close(reader);
  EXPECT_TRUE(fs::is_fifo(fifo));
}

std::size_t entries_in(const fs::path& folder) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(folder)) ++n;
  return n;
}

// Regression: a killed run's 20 MB `.big2.glb.tmp.*` stayed forever.
TEST(AtomicFile, ARunEndedBySigtermLeavesNoTemporaryFile) {
  const fs::path scratch = test::scratch_dir("atomic-sigterm");
  const fs::path out = scratch / "big.glb";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    write_file_atomically(out, [](std::ostream& s) {
      s << std::string(1 << 20, 'x');
      s.flush();
      ::raise(SIGTERM);  // as a user's Ctrl-C or a cluster's time limit would, mid-write
    });
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  EXPECT_EQ(entries_in(scratch), 0u) << "the temporary file was left behind";
}

// A run killed with SIGKILL cannot clean up: the next write beside the same output removes the
// temporaries whose process is gone, and leaves those of a live process alone.
TEST(AtomicFile, TheNextWriteSweepsTemporariesOfProcessesThatAreGone) {
  const fs::path scratch = test::scratch_dir("atomic-sweep");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) ::_exit(0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);  // reaped: the id names no process now
  const fs::path stale = scratch / fmt::format(".out.sto.tmp.{}.0", static_cast<long>(child));
  const fs::path live = scratch / fmt::format(".out.sto.tmp.{}.3", static_cast<long>(::getppid()));
  const fs::path other = scratch / fmt::format(".other.sto.tmp.{}.0", static_cast<long>(child));
  for (const auto& p : {stale, live, other}) std::ofstream(p) << "partial";
  write_file_atomically(scratch / "out.sto", [](std::ostream& s) { s << "whole"; });
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other));  // another output's: swept when that output is written
  EXPECT_EQ(read_text(scratch / "out.sto"), "whole");
}

}  // namespace
}  // namespace osimskin
