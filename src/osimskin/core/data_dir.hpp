// Where the shared input data lives: a folder the user gives (the app's --data), else
// $OSIMSKIN_DATA, else ../shared/data beside the repository root (found from the executable's
// location, then from the source tree it was built from).
#pragma once

#include <filesystem>
#include <optional>

namespace osimskin {

// Resolves the data folder: `given` when set, else $OSIMSKIN_DATA, else the default places.
// InputError (exit 2, where "data folder") when `given` is not a folder or when no default place
// exists (naming every place tried); where empty for a bad $OSIMSKIN_DATA.
std::filesystem::path resolve_data_dir(const std::optional<std::filesystem::path>& given);

// The repository root this build came from (compile-time), for tests and defaults.
std::filesystem::path source_dir();

}  // namespace osimskin
