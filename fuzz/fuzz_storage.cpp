// libFuzzer target for the .sto/.mot reader: any input must either parse or be refused with
// an InputError. Any other exception, a crash or a sanitizer report is a bug.
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string_view>
#include <vector>

#include "osimskin/core/error.hpp"
#include "osimskin/io/storage.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const osimskin::io::Table table = osimskin::io::parse_storage(text, "fuzz.sto");
    // The shape promises callers rely on.
    if (table.values.rows() != static_cast<Eigen::Index>(table.rows()) ||
        table.values.cols() != static_cast<Eigen::Index>(table.labels.size())) {
      __builtin_trap();
    }
    if (table.rows() > 0) {
      const double times[] = {table.time.front() - 1.0, table.time.front(),
                              0.5 * (table.time.front() + table.time.back()), table.time.back(),
                              table.time.back() + 1.0};
      const Eigen::MatrixXd resampled = osimskin::io::resample_linear(table, {std::begin(times), std::end(times)});
      if (resampled.rows() != 5 || resampled.cols() != table.values.cols()) __builtin_trap();
    }
  } catch (const osimskin::InputError&) {
  }
  return 0;
}
