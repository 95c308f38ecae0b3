// The MakeHuman asset files and what both of their readers need: the text load
// (makehuman_assets.cpp) and the compiled cache (makehuman_cache.cpp) read the same list of
// files and the same measure modifiers. Not part of the public API (that is makehuman.hpp).
#pragma once

#include <sys/mman.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "osimskin/body/makehuman.hpp"

namespace osimskin::body::makehuman_files {

// Paths under the data folder (.../makehuman/makehuman/data).
inline constexpr const char* kBaseObj = "3dobjs/base.obj";
inline constexpr const char* kSkeleton = "rigs/default.mhskel";
inline constexpr const char* kWeights = "rigs/default_weights.mhw";
inline constexpr const char* kMeasureModifiers = "modifiers/measurement_modifiers.json";

struct TargetSpec {
  std::string name;  // under targets/, no extension
  TargetFactors factors;
};

// Every target the shape space uses, in the order of MakeHumanAssets::targets.
std::vector<TargetSpec> target_specs(const std::vector<std::string>& measure_names);

// A source file of the assets: its path and what it is, for messages.
struct Source {
  std::string relative;  // to the data folder, '/'-separated
  const char* what;
};

// Every source file (base mesh, skeleton, weights, measure modifiers, then the targets in the
// order of target_specs).
std::vector<Source> source_files(const std::vector<std::string>& measure_names);

// InputError: `file` (the asset `what`) is missing.
[[noreturn]] void missing(const std::filesystem::path& file, const char* what);

// The bytes of the asset `file`; InputError (missing) when it does not exist.
std::string read_asset(const std::filesystem::path& file, const char* what);

// The measure modifiers' names (without "measure-") from modifiers/measurement_modifiers.json;
// InputError naming `file` when the list is malformed or empty.
std::vector<std::string> parse_measure_modifiers(const std::string& bytes, const std::filesystem::path& file);

// Reserves room for n elements and asks the kernel to back the block with huge pages where it
// can (transparent huge pages in "madvise" mode): tens of MB of fresh memory then cost a few
// dozen page faults instead of thousands. A no-op where the advice is not supported.
template <typename T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t last = (begin + n * sizeof(T)) & ~(kHuge - 1);
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#endif
}

}  // namespace osimskin::body::makehuman_files
