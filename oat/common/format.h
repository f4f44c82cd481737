#pragma once

/// Numbers as text, in the shortest decimal form that reads back to the same double
/// (std::to_chars), so files round-trip bit for bit and stay readable.

#include <charconv>
#include <string>
#include <system_error>

namespace oat {

/// Appends the shortest exact form of `value` to *out ("nan", "inf", "-inf" for those).
inline void AppendShortest(std::string* out, double value) {
  char buffer[32];  // the longest shortest form of a double is 24 characters
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, ec == std::errc() ? ptr : buffer);
}

}  // namespace oat
