// Where the shared input data lives: --data DIR, else $OSIMSKIN_DATA, else ../shared/data
// beside the repository root (found from the executable's location, then from the source
// tree it was built from).
#pragma once

#include <filesystem>
#include <optional>

namespace osimskin {

// Resolves the data folder; InputError (exit 2) naming every place tried when none exists.
std::filesystem::path resolve_data_dir(const std::optional<std::filesystem::path>& from_command_line);

// The repository root this build came from (compile-time), for tests and defaults.
std::filesystem::path source_dir();

}  // namespace osimskin
