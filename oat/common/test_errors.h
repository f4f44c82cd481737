#pragma once

// Test helper: the message of the oat::Error an expression throws.

#include <gtest/gtest.h>

#include <string>

#include "oat/common/error.h"

namespace oat::testing {

/// Runs `f` and returns the message of the oat::Error it must throw (a test failure if it
/// throws none).
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an oat::Error";
  return "";
}

}  // namespace oat::testing
