#pragma once

/// Numbers as text, in the shortest decimal form that reads back to the same double
/// (std::to_chars), so files round-trip bit for bit and stay readable. Every file OAT
/// writes and every number in an error message goes through here, so the same double is
/// spelled the same way everywhere (docs/file_formats.md).
///
///     std::string row;
///     oat::AppendShortestRow(&row, {0.1, 2.0, -0.0});  // "0.1,2,-0\n"
///     oat::FormatShortest(1e-17);                     // "1e-17"

#include <charconv>
#include <initializer_list>
#include <string>
#include <system_error>

namespace oat {

/// Appends the shortest exact form of `value` to *out ("nan", "inf", "-inf" for those).
inline void AppendShortest(std::string* out, double value) {
  char buffer[32];  // the longest shortest form of a double is 24 characters
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, ec == std::errc() ? ptr : buffer);
}

/// The shortest exact form of `value`, as AppendShortest writes it.
inline std::string FormatShortest(double value) {
  std::string out;
  AppendShortest(&out, value);
  return out;
}

/// "[a b c]": a vector's entries (anything with size() and operator[], an Eigen vector among
/// them) in their shortest exact forms, for messages.
template <typename Vector>
std::string FormatVector(const Vector& v) {
  std::string out = "[";
  for (decltype(v.size()) i = 0; i < v.size(); ++i) {
    if (i > 0) out += ' ';
    AppendShortest(&out, static_cast<double>(v[i]));
  }
  out += ']';
  return out;
}

/// Appends `values` in their shortest exact forms, separated by `separator`, then a newline:
/// one row of a CSV (',') or whitespace-separated (' ') file.
inline void AppendShortestRow(std::string* out, std::initializer_list<double> values,
                              char separator = ',') {
  bool first = true;
  for (const double v : values) {
    if (!first) out->push_back(separator);
    AppendShortest(out, v);
    first = false;
  }
  out->push_back('\n');
}

}  // namespace oat
