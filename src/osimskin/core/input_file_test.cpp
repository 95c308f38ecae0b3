// Inputs that never end or are larger than any real one. Regressions: `/dev/zero` and
// `/dev/urandom` as a motion or model were read until memory ran out; a 2.5 GB sparse motion
// exited 1 (out of memory) instead of 2.
#include "osimskin/core/input_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <fstream>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

namespace fs = std::filesystem;

std::string message_of(const fs::path& file, std::uint64_t limit = kMaxInputBytes) {
  try {
    read_input_file(file, "an OpenSim .sto/.mot file", limit);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file.string());
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError for " << file;
  return "";
}

TEST(InputFile, ReadsARegularFileWhole) {
  const fs::path scratch = test::scratch_dir("input-file-regular");
  std::ofstream(scratch / "a.sto", std::ios::binary) << std::string("a\0b", 3);
  EXPECT_EQ(read_input_file(scratch / "a.sto", "x"), std::string("a\0b", 3));
  std::ofstream(scratch / "empty.sto");
  EXPECT_EQ(read_input_file(scratch / "empty.sto", "x"), "");
}

TEST(InputFile, RefusesDevicesFifosFoldersAndMissingFilesAtOnce) {
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(message_of("/dev/zero").find("is a device, which may never end"), std::string::npos);
  EXPECT_NE(message_of("/dev/urandom").find("is a device"), std::string::npos);
  const fs::path scratch = test::scratch_dir("input-file-special");
  ASSERT_EQ(::mkfifo((scratch / "pipe.sto").c_str(), 0600), 0);
  EXPECT_NE(message_of(scratch / "pipe.sto").find("is a FIFO"), std::string::npos);  // no writer: would block
  EXPECT_NE(message_of(scratch).find("is a folder (expected an OpenSim .sto/.mot file)"), std::string::npos);
  EXPECT_NE(message_of(scratch / "missing.sto").find("cannot open the file"), std::string::npos);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}

TEST(InputFile, RefusesAFileAboveTheLimitBeforeReadingIt) {
  const fs::path scratch = test::scratch_dir("input-file-large");
  const fs::path sparse = scratch / "huge.mot";
  std::ofstream(sparse) << "version=1\n";
  fs::resize_file(sparse, kMaxInputBytes + 1);  // sparse: no disk space, no memory
  EXPECT_NE(message_of(sparse).find("more than the 1024 MiB an input may be"), std::string::npos) << message_of(sparse);
  fs::resize_file(sparse, 100);
  EXPECT_NE(message_of(sparse, 99).find("more than"), std::string::npos);
  EXPECT_EQ(read_input_file(sparse, "x", 100).size(), 100u);
}

}  // namespace
}  // namespace osimskin
