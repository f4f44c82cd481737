#pragma once

/// Errors. Library code throws oat::Error for bad input and failed preconditions; the
/// message names the offending field and its value. Only main() decides to exit.

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

#include "oat/common/format.h"

namespace oat {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Formats any streamable value for an error message; a double in its shortest exact form.
template <typename T>
std::string ToString(const T& value) {
  if constexpr (std::is_same_v<T, double>) {
    return FormatShortest(value);
  } else {
    std::ostringstream out;
    out.precision(17);
    out << value;
    return out.str();
  }
}

/// Throws Error("<field> = <value>: <requirement>").
template <typename T>
[[noreturn]] void ThrowFieldError(std::string_view field, const T& value,
                                  std::string_view requirement) {
  throw Error(std::string(field) + " = " + ToString(value) + ": " + std::string(requirement));
}

/// Throws unless `value` is finite.
inline void CheckFinite(std::string_view field, double value) {
  if (!std::isfinite(value)) ThrowFieldError(field, value, "must be a finite number");
}

/// Throws unless `value` is finite and strictly positive.
inline void CheckPositive(std::string_view field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) ThrowFieldError(field, value, "must be > 0");
}

/// Throws unless `value` is finite and non-negative.
inline void CheckNonNegative(std::string_view field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) ThrowFieldError(field, value, "must be >= 0");
}

/// `options` after options.Validate() (which throws Error): for constructor initialiser
/// lists, so that invalid options are refused before any member is built from them.
template <typename Options>
const Options& Validated(const Options& options) {
  options.Validate();
  return options;
}

}  // namespace oat
