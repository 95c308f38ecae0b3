// All-or-nothing file output: readers of `out` see either the old file or the complete new
// one, never a half-written file.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>

namespace osimskin {

// Calls `writer` on a stream to a new temporary file in the folder of `out`, flushes it to
// disk and renames it over `out` (an atomic replace on POSIX file systems). The new file gets
// the permissions of the file it replaces, else the usual ones (0666 less the umask).
//
// On any failure the temporary file is removed and nothing at `out` changes:
//  - an exception thrown by `writer` propagates unchanged;
//  - a folder that does not exist or cannot be written, a stream error (disk full) or a
//    failed rename throw InputError naming `out` (exit code 2: the user chose the path).
void write_file_atomically(const std::filesystem::path& out,
                           const std::function<void(std::ostream&)>& writer);

}  // namespace osimskin
