#pragma once

/// The plain double value of a scalar that may be an automatic-differentiation type,
/// for error messages and branch decisions in templated code.

#include <limits>
#include <type_traits>
#include <unsupported/Eigen/AutoDiff>

namespace oat {

inline double ScalarValue(double x) { return x; }

/// Eigen's NumTraits of an automatic-differentiation scalar S whose value is a double: the
/// double's limits, and a cost model of a few flops per operation. Jet and Taylor derive
/// from it (Eigen::NumTraits<Jet<T, N>>, Eigen::NumTraits<Taylor<T, D>>).
template <typename S>
struct AutodiffNumTraits {
  using Real = S;
  using NonInteger = S;
  using Nested = S;
  using Literal = S;
  static Real dummy_precision() { return Real(1e-12); }
  static Real epsilon() { return Real(std::numeric_limits<double>::epsilon()); }
  static Real highest() { return Real(std::numeric_limits<double>::max()); }
  static Real lowest() { return Real(-std::numeric_limits<double>::max()); }
  static int digits10() { return std::numeric_limits<double>::digits10; }
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 3,
    HasFloatingPoint = 1,
    RequireInitialization = 1
  };
  template <bool Vectorized>
  struct Div {
    enum { AVX = false, Cost = 3 };
  };
};

template <typename Derivatives>
double ScalarValue(const Eigen::AutoDiffScalar<Derivatives>& x) {
  return ScalarValue(x.value());
}

}  // namespace oat
