// Paths to the shared data for tests: $OSIMSKIN_DATA or ../shared/data beside the repository.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace osimskin::test {

inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("OSIMSKIN_DATA"); env && *env) return env;
  return std::filesystem::path(OSIMSKIN_SOURCE_DIR).parent_path() / "shared" / "data";
}

inline std::filesystem::path data(const std::string& relative) { return data_dir() / relative; }

// A scratch folder for one test's output, emptied first.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "osimskin-tests" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace osimskin::test
