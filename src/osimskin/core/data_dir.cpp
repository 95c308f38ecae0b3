#include "osimskin/core/data_dir.hpp"

#include <cstdlib>
#include <string>
#include <system_error>
#include <vector>

#include "osimskin/core/error.hpp"

#ifndef OSIMSKIN_SOURCE_DIR
#define OSIMSKIN_SOURCE_DIR "."
#endif

namespace osimskin {

namespace fs = std::filesystem;

fs::path source_dir() { return fs::path(OSIMSKIN_SOURCE_DIR); }

namespace {
bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
}  // namespace

fs::path resolve_data_dir(const std::optional<fs::path>& given) {
  if (given) {
    if (!is_dir(*given)) {
      throw InputError(given->string(), "data folder",
                       "not a folder (expected the shared data folder, e.g. ../shared/data)");
    }
    return *given;
  }
  if (const char* env = std::getenv("OSIMSKIN_DATA"); env && *env) {
    if (!is_dir(env)) {
      throw InputError(env, "", "OSIMSKIN_DATA: not a folder (expected the shared data folder, e.g. ../shared/data)");
    }
    return env;
  }
  std::vector<fs::path> tried;
  // The repository root is an ancestor of the executable (build/osimskin, build/x/osimskin...).
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (fs::path dir = exe.parent_path(); !dir.empty() && dir != dir.root_path(); dir = dir.parent_path()) {
      if (is_dir(dir / ".git") || fs::exists(dir / "CMakeLists.txt")) {
        const fs::path candidate = dir.parent_path() / "shared" / "data";
        tried.push_back(candidate);
        if (is_dir(candidate)) return candidate;
        break;
      }
    }
  }
  const fs::path from_source = source_dir().parent_path() / "shared" / "data";
  tried.push_back(from_source);
  if (is_dir(from_source)) return from_source;
  std::string list;
  for (const auto& t : tried) list += (list.empty() ? "" : ", ") + t.string();
  throw InputError("", "data folder",
                   "cannot find the shared data folder (tried " + list + "); give it, or set OSIMSKIN_DATA");
}

}  // namespace osimskin
