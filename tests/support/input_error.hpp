// Checks that a call refuses its input: an InputError (core/error.hpp) whose message names what
// was wrong. Header-only; include it from a GoogleTest program.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"

namespace osimskin::test {

// Runs f; fails the test unless it throws an InputError whose what() contains fragment. Returns
// the error for further checks (the file, the element), or nothing when none was thrown.
inline std::optional<InputError> expect_input_error(const std::function<void()>& f, const std::string& fragment) {
  try {
    f();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << "message: " << e.what();
    return e;
  }
  ADD_FAILURE() << "expected an InputError mentioning \"" << fragment << "\"";
  return std::nullopt;
}

}  // namespace osimskin::test
