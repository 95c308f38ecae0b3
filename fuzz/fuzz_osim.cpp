// libFuzzer target: the .osim model reader on arbitrary bytes. Only InputError may escape the
// reader; anything else (a crash, a sanitizer report, another exception) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "osimskin/core/error.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto model = osimskin::osim::parse_model(std::string(reinterpret_cast<const char*>(data), size), "fuzz.osim");
    // A model that loads must also pose.
    (void)osimskin::osim::body_transforms(model, osimskin::osim::default_coordinates(model));
  } catch (const osimskin::InputError&) {
  }
  return 0;
}
