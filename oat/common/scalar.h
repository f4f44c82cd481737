#pragma once

/// The plain double value of a scalar that may be an automatic-differentiation type,
/// for error messages and branch decisions in templated code.

#include <type_traits>
#include <unsupported/Eigen/AutoDiff>

namespace oat {

inline double ScalarValue(double x) { return x; }

template <typename Derivatives>
double ScalarValue(const Eigen::AutoDiffScalar<Derivatives>& x) {
  return ScalarValue(x.value());
}

}  // namespace oat
