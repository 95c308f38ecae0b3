// Geometry file lookup. Reference: OpenSim's ModelVisualizer::findGeometryFile (see the header).
#include "osimskin/io/geometry_lookup.hpp"

#include <algorithm>
#include <system_error>

namespace osimskin::io {

namespace {

namespace fs = std::filesystem;

bool is_file(const fs::path& p) {
  std::error_code ec;  // unreadable folders count as "not here", not as errors
  return fs::is_regular_file(p, ec);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c); });
  return s;
}

// A file in candidate's folder whose name equals candidate's name up to ASCII case; the
// alphabetically first if several do.
std::optional<fs::path> case_insensitive_match(const fs::path& candidate) {
  const fs::path folder = candidate.has_parent_path() ? candidate.parent_path() : fs::path(".");
  const std::string wanted = lower(candidate.filename().string());
  if (wanted.empty()) return std::nullopt;
  std::error_code ec;
  fs::directory_iterator it(folder, ec);
  if (ec) return std::nullopt;
  std::optional<fs::path> best;
  for (const fs::directory_iterator end{}; it != end; it.increment(ec)) {
    if (ec) break;
    const fs::path& entry = it->path();
    if (lower(entry.filename().string()) != wanted || !is_file(entry)) continue;
    if (!best || entry.filename() < best->filename()) best = entry;
  }
  return best;
}

// mesh_file as a relative path: models written on Windows use backslashes.
fs::path relative_name(const std::string& mesh_file) {
  std::string s = mesh_file;
  std::replace(s.begin(), s.end(), '\\', '/');
  return fs::path(s);
}

}  // namespace

std::vector<fs::path> geometry_candidates(const std::string& mesh_file, const fs::path& model_dir,
                                          const std::vector<fs::path>& extra_dirs, const fs::path& data_dir) {
  if (mesh_file.empty()) return {};
  const fs::path as_given(mesh_file);
  if (as_given.is_absolute()) return {as_given};
  const fs::path name = relative_name(mesh_file);
  if (name.is_absolute()) return {name};
  std::vector<fs::path> out;
  out.push_back(model_dir / name);
  out.push_back(model_dir / "Geometry" / name);
  for (const auto& dir : extra_dirs) out.push_back(dir / name);
  if (!data_dir.empty()) out.push_back(data_dir / "opensim-models" / "Geometry" / name);
  return out;
}

std::optional<fs::path> find_geometry_file(const std::string& mesh_file, const fs::path& model_dir,
                                           const std::vector<fs::path>& extra_dirs, const fs::path& data_dir) {
  const auto candidates = geometry_candidates(mesh_file, model_dir, extra_dirs, data_dir);
  for (const auto& c : candidates) {
    if (is_file(c)) return c;
  }
  for (const auto& c : candidates) {
    if (auto m = case_insensitive_match(c)) return m;
  }
  return std::nullopt;
}

}  // namespace osimskin::io
