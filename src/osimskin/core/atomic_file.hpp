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
//
// `out` is first resolved with resolve_output_path: a symbolic link is written through to its
// target, a character device or FIFO is written directly (nothing renamed over it).
void write_file_atomically(const std::filesystem::path& out, const std::function<void(std::ostream&)>& writer);

// Where an output named `out` is written. A symbolic link is followed to its target (the link
// stays a link); an existing character device (/dev/null) or a FIFO that has a reader is written
// through, with no temporary file and no rename (renaming over it would replace the device with
// a regular file); a FIFO with no reader, a socket, a block device or a folder is refused with
// an InputError naming `out` (waiting for a reader could hang).
struct OutputPath {
  std::filesystem::path path;  // the file to write or rename over
  bool write_through = false;  // a device or FIFO: open and write it directly
};
OutputPath resolve_output_path(const std::filesystem::path& out);

// Creates a new, empty file in `folder` named after `out` (.NAME.tmp.PID.N) that no other
// writer can have claimed (O_EXCL), for writers that rename their output into place themselves.
// InputError naming `out` when the folder cannot be written.
// Until commit_temporary or discard_temporary, the file is removed if the process is ended by
// SIGINT, SIGTERM or SIGHUP (unless the program installed its own handler); temporaries of this
// pattern left by a process that no longer runs (SIGKILL) are swept from the folder here.
std::filesystem::path create_temporary_beside(const std::filesystem::path& out, const std::filesystem::path& folder);

// Flushes `temporary` to disk, gives it the permissions of the file it replaces and renames it
// over `out`. InputError naming `out` when that fails (the temporary is left for the caller to
// discard).
void commit_temporary(const std::filesystem::path& temporary, const std::filesystem::path& out);

// Removes a temporary that will not be committed.
void discard_temporary(const std::filesystem::path& temporary);

}  // namespace osimskin
