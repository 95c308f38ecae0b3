// Naming the command-line option behind a library error. A library function that reads a value
// the user typed names the value in InputError::where() ("skinning method", "frame rate",
// "muscle list", "data folder") and says what is wrong with it; which option carried the value
// only the app knows. for_option runs such a call and rethrows its InputError with the option
// in place of where(), the file and the message kept:
//
//   options.method = for_option("--deform", [&] { return deform::parse_method(a.deform); });
//
// reads "--deform: 'x' is not a skinning method: expected lbs, dqs or scape". An InputError
// without a where() (one that is not about the value) passes unchanged.
#pragma once

#include <string>
#include <string_view>
#include <utility>

#include "osimskin/core/error.hpp"

namespace osimskin::app {

template <typename Call>
decltype(auto) for_option(std::string_view option, Call&& call) {
  try {
    return std::forward<Call>(call)();
  } catch (const InputError& e) {
    if (e.where().empty()) throw;
    throw InputError(e.file(), std::string(option), e.message());
  }
}

}  // namespace osimskin::app
