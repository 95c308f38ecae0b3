// Reading a whole input file with the checks every reader shares: it must be a regular file
// (not a folder, a device such as /dev/zero or /dev/urandom, or a FIFO, which never end) and
// no larger than a stated limit, so that a hostile or mistaken input is refused with exit code 2
// instead of being read until memory runs out.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace osimskin {

// 1 GiB: far above any real model, motion, marker file or bone mesh (the largest shared file is
// a 70 MB marker table), far below this machine's memory.
inline constexpr std::uint64_t kMaxInputBytes = std::uint64_t{1} << 30;

// The bytes of `file`. InputError naming the file when it is a folder, is not a regular file,
// cannot be opened or read, or holds more than `max_bytes`; `expected` completes the message
// ("an OpenSim .sto/.mot file").
std::string read_input_file(const std::filesystem::path& file, std::string_view expected,
                            std::uint64_t max_bytes = kMaxInputBytes);

}  // namespace osimskin
