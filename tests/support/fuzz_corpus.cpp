#include "support/fuzz_corpus.hpp"

#include <algorithm>

#include <gtest/gtest.h>

#include "support/test_data.hpp"

namespace osimskin::test {

namespace fs = std::filesystem;

std::vector<fs::path> fuzz_corpus(const std::string& name) {
  const fs::path dir = source_dir() / "fuzz" / "corpus" / name;
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) {
    ADD_FAILURE() << "no fuzz corpus at " << dir;
    return files;
  }
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) ADD_FAILURE() << "the fuzz corpus " << dir << " is empty";
  return files;
}

bool must_be_read(const fs::path& file) { return file.filename().string().rfind("valid-", 0) == 0; }

}  // namespace osimskin::test
