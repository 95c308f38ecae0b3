// The regression inputs of a fuzz target (fuzz/corpus/<name>/, in the repository): what the
// fuzzer found and the hand-made edge cases kept beside it. Files named valid-* must be read;
// every other one must be refused with an InputError.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace osimskin::test {

// The corpus's regular files, sorted; empty (and a test failure) when the folder is missing or
// holds none.
std::vector<std::filesystem::path> fuzz_corpus(const std::string& name);
// Whether a corpus file is one that must be read (its name starts with "valid-").
bool must_be_read(const std::filesystem::path& file);

}  // namespace osimskin::test
