#include "support/test_data.hpp"

#include <cstdlib>

namespace osimskin::test {

std::filesystem::path source_dir() { return OSIMSKIN_SOURCE_DIR; }

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("OSIMSKIN_DATA"); env && *env) return env;
  return source_dir().parent_path() / "shared" / "data";
}

std::filesystem::path data(const std::string& relative) { return data_dir() / relative; }

std::filesystem::path scratch_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "osimskin-tests" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace osimskin::test
