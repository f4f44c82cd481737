#pragma once

/// Small numeric utilities.

namespace oat {

/// n! as a double (exact for n ≤ 22), 1 for n ≤ 1.
constexpr double Factorial(int n) {
  double f = 1.0;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

}  // namespace oat
