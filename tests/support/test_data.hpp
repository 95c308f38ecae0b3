// Paths for tests and benchmarks: the shared data ($OSIMSKIN_DATA or ../shared/data beside the
// repository), the repository itself (fuzz corpora), and scratch folders.
#pragma once

#include <filesystem>
#include <string>

namespace osimskin::test {

// The repository's root (where CMakeLists.txt is).
std::filesystem::path source_dir();
std::filesystem::path data_dir();
// data_dir() / relative.
std::filesystem::path data(const std::string& relative);
// A scratch folder for one test's output, emptied first.
std::filesystem::path scratch_dir(const std::string& name);

}  // namespace osimskin::test
