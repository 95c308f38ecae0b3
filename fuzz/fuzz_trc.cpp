// libFuzzer target for the .trc reader: any input must either parse or be refused with an
// InputError. Any other exception, a crash or a sanitizer report is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "osimskin/core/error.hpp"
#include "osimskin/io/trc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const osimskin::io::MarkerTable table = osimskin::io::parse_trc(text, "fuzz.trc");
    // The shape promises callers rely on.
    if (table.xyz.rows() != static_cast<Eigen::Index>(table.frames()) ||
        table.xyz.cols() != static_cast<Eigen::Index>(3 * table.markers.size()) ||
        table.frame_numbers.size() != table.frames()) {
      __builtin_trap();
    }
    if (table.frames() > 0 && !table.markers.empty()) {
      (void)table.position(table.frames() - 1, table.markers.size() - 1);
    }
  } catch (const osimskin::InputError&) {
  }
  return 0;
}
