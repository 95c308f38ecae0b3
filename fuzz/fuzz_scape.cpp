// libFuzzer target: the reader of BASH's learned SCAPE model files on arbitrary bytes. Only
// InputError may escape.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "osimskin/core/error.hpp"
#include "osimskin/deform/scape_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)osimskin::deform::parse_scape_model(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.bin");
  } catch (const osimskin::InputError&) {
  }
  return 0;
}
