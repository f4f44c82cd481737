#pragma once

/// Forward-mode automatic differentiation: a Jet carries a value and its derivatives with
/// respect to up to N variables (the dual numbers of Ceres' jet.h, which this follows).
///
///     oat::Jet<double, 2> x = oat::Jet<double, 2>::Variable(1.5, 0, 2);  // ∂/∂x0
///     oat::Jet<double, 2> y = oat::Jet<double, 2>::Variable(0.5, 1, 2);  // ∂/∂x1
///     const auto f = sin(x) * y;   // f.a = sin 1.5 · 0.5, f.v = (cos 1.5 · 0.5, sin 1.5)
///
/// The number of active derivatives `n` is a run-time count up to the capacity N, so one
/// instantiation serves any selection of up to N directions and costs O(n), not O(N), per
/// operation (copies included); constants have n = 0 and cost nothing extra. Jets nest
/// (Jet<Jet<double, M>, N>) for mixed second derivatives, and work as Eigen scalars (matrices,
/// quaternions) through the NumTraits specialisation below.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <type_traits>

#include "oat/common/scalar.h"

namespace oat {

template <typename T, int N>
struct Jet {
  static_assert(N >= 1, "Jet capacity must be positive");
  T a = T(0);          ///< value
  std::array<T, N> v;  ///< derivatives; only v[0 … n) are meaningful
  int n = 0;           ///< number of active derivatives (0 for a constant)

  Jet() = default;
  /// A constant (implicit, so that literals mix with jets).
  template <typename S, std::enable_if_t<std::is_arithmetic_v<S>, int> = 0>
  Jet(S value) : a(T(value)) {}  // NOLINT(google-explicit-constructor)
  /// A constant of the inner scalar type (for nested jets).
  template <typename S = T, std::enable_if_t<!std::is_arithmetic_v<S>, int> = 0>
  explicit Jet(const T& value) : a(value) {}

  // Copies move only the active derivatives: cheap for small n, and never touch the
  // unused (uninitialised) capacity.
  Jet(const Jet& o) : a(o.a), n(o.n) {
    for (int i = 0; i < n; ++i) v[i] = o.v[i];
  }
  Jet& operator=(const Jet& o) {
    a = o.a;
    n = o.n;
    for (int i = 0; i < n; ++i) v[i] = o.v[i];
    return *this;
  }

  /// The variable with index `index` among `count` active ones: value `value`, ∂/∂x_index = 1.
  static Jet Variable(const T& value, int index, int count) {
    Jet j;
    j.a = value;
    j.n = count;
    for (int i = 0; i < count; ++i) j.v[i] = T(0);
    j.v[index] = T(1);
    return j;
  }

  /// ∂/∂x_i: v[i] for an active derivative, zero otherwise (also for constants, whose
  /// storage is left uninitialised). Read derivatives through this unless n is known.
  T derivative(int i) const { return i < n ? v[i] : T(0); }

  Jet& operator+=(const Jet& o) { return *this = *this + o; }
  Jet& operator-=(const Jet& o) { return *this = *this - o; }
  Jet& operator*=(const Jet& o) { return *this = *this * o; }
  Jet& operator/=(const Jet& o) { return *this = *this / o; }
};

// Invariant: the non-constant jets combined in one computation all have the same active
// count (they are seeded together); a constant (n = 0) combines with anything.

/// r = value + α x' + β y'.
template <typename T, int N, typename A, typename B>
inline Jet<T, N> Combine(const T& value, const A& alpha, const Jet<T, N>& x, const B& beta,
                         const Jet<T, N>& y) {
  Jet<T, N> r;
  r.a = value;
  if (x.n == 0) {
    r.n = y.n;
    for (int i = 0; i < r.n; ++i) r.v[i] = beta * y.v[i];
  } else if (y.n == 0) {
    r.n = x.n;
    for (int i = 0; i < r.n; ++i) r.v[i] = alpha * x.v[i];
  } else {
    assert(x.n == y.n && "jets seeded with different active counts");
    r.n = x.n;
    for (int i = 0; i < r.n; ++i) r.v[i] = alpha * x.v[i] + beta * y.v[i];
  }
  return r;
}

/// r = value + α x'.
template <typename T, int N>
inline Jet<T, N> Scaled(const T& value, const T& alpha, const Jet<T, N>& x) {
  Jet<T, N> r;
  r.a = value;
  r.n = x.n;
  for (int i = 0; i < r.n; ++i) r.v[i] = alpha * x.v[i];
  return r;
}

template <typename T, int N>
inline Jet<T, N> operator+(const Jet<T, N>& x) {
  return x;
}
template <typename T, int N>
inline Jet<T, N> operator-(const Jet<T, N>& x) {
  Jet<T, N> r;
  r.a = -x.a;
  r.n = x.n;
  for (int i = 0; i < r.n; ++i) r.v[i] = -x.v[i];
  return r;
}
template <typename T, int N>
inline Jet<T, N> operator+(const Jet<T, N>& x, const Jet<T, N>& y) {
  if (y.n == 0) {
    Jet<T, N> r = x;
    r.a = x.a + y.a;
    return r;
  }
  if (x.n == 0) {
    Jet<T, N> r = y;
    r.a = x.a + y.a;
    return r;
  }
  assert(x.n == y.n && "jets seeded with different active counts");
  Jet<T, N> r;
  r.a = x.a + y.a;
  r.n = x.n;
  for (int i = 0; i < r.n; ++i) r.v[i] = x.v[i] + y.v[i];
  return r;
}
template <typename T, int N>
inline Jet<T, N> operator-(const Jet<T, N>& x, const Jet<T, N>& y) {
  if (y.n == 0) {
    Jet<T, N> r = x;
    r.a = x.a - y.a;
    return r;
  }
  if (x.n == 0) {
    Jet<T, N> r = -y;
    r.a = x.a - y.a;
    return r;
  }
  assert(x.n == y.n && "jets seeded with different active counts");
  Jet<T, N> r;
  r.a = x.a - y.a;
  r.n = x.n;
  for (int i = 0; i < r.n; ++i) r.v[i] = x.v[i] - y.v[i];
  return r;
}
template <typename T, int N>
inline Jet<T, N> operator*(const Jet<T, N>& x, const Jet<T, N>& y) {
  if (x.n == 0) return Scaled(T(x.a * y.a), x.a, y);
  if (y.n == 0) return Scaled(T(x.a * y.a), y.a, x);
  return Combine(T(x.a * y.a), y.a, x, x.a, y);
}
template <typename T, int N>
inline Jet<T, N> operator/(const Jet<T, N>& x, const Jet<T, N>& y) {
  const T inv = T(1) / y.a;
  const T q = x.a * inv;
  if (y.n == 0) return Scaled(q, inv, x);
  // (x/y)' = (x' − q y') / y
  return Combine(q, inv, x, T(-q * inv), y);
}

// Mixed operations with plain numbers and with the inner scalar.
#define OAT_JET_MIXED_OPS(S)                                   \
  template <typename T, int N>                                 \
  inline Jet<T, N> operator+(const Jet<T, N>& x, const S& s) { \
    Jet<T, N> r = x;                                           \
    r.a = x.a + s;                                             \
    return r;                                                  \
  }                                                            \
  template <typename T, int N>                                 \
  inline Jet<T, N> operator+(const S& s, const Jet<T, N>& x) { \
    return x + s;                                              \
  }                                                            \
  template <typename T, int N>                                 \
  inline Jet<T, N> operator-(const Jet<T, N>& x, const S& s) { \
    Jet<T, N> r = x;                                           \
    r.a = x.a - s;                                             \
    return r;                                                  \
  }                                                            \
  template <typename T, int N>                                 \
  inline Jet<T, N> operator-(const S& s, const Jet<T, N>& x) { \
    Jet<T, N> r = -x;                                          \
    r.a = s - x.a;                                             \
    return r;                                                  \
  }                                                            \
  template <typename T, int N>                                 \
  inline Jet<T, N> operator*(const Jet<T, N>& x, const S& s) { \
    return Scaled(T(x.a * s), T(s), x);                        \
  }                                                            \
  template <typename T, int N>                                 \
  inline Jet<T, N> operator*(const S& s, const Jet<T, N>& x) { \
    return x * s;                                              \
  }                                                            \
  template <typename T, int N>                                 \
  inline Jet<T, N> operator/(const Jet<T, N>& x, const S& s) { \
    const T inv = T(1) / T(s);                                 \
    return Scaled(T(x.a * inv), inv, x);                       \
  }                                                            \
  template <typename T, int N>                                 \
  inline Jet<T, N> operator/(const S& s, const Jet<T, N>& x) { \
    return Jet<T, N>(T(s)) / x;                                \
  }
OAT_JET_MIXED_OPS(double)
#undef OAT_JET_MIXED_OPS

// Comparisons look at the value only (branches in templated code follow the value).
#define OAT_JET_COMPARISON(op)                                      \
  template <typename T, int N>                                      \
  inline bool operator op(const Jet<T, N>& x, const Jet<T, N>& y) { \
    return x.a op y.a;                                              \
  }                                                                 \
  template <typename T, int N>                                      \
  inline bool operator op(const Jet<T, N>& x, double y) {           \
    return x.a op y;                                                \
  }                                                                 \
  template <typename T, int N>                                      \
  inline bool operator op(double x, const Jet<T, N>& y) {           \
    return x op y.a;                                                \
  }
OAT_JET_COMPARISON(<)
OAT_JET_COMPARISON(<=)
OAT_JET_COMPARISON(>)
OAT_JET_COMPARISON(>=)
OAT_JET_COMPARISON(==)
OAT_JET_COMPARISON(!=)
#undef OAT_JET_COMPARISON

// Elementary functions: f(x) = f(a) + f'(a) · v.
template <typename T, int N>
inline Jet<T, N> sqrt(const Jet<T, N>& x) {
  using std::sqrt;
  const T s = sqrt(x.a);
  return Scaled(s, T(T(0.5) / s), x);
}
template <typename T, int N>
inline Jet<T, N> sin(const Jet<T, N>& x) {
  using std::cos;
  using std::sin;
  return Scaled(sin(x.a), cos(x.a), x);
}
template <typename T, int N>
inline Jet<T, N> cos(const Jet<T, N>& x) {
  using std::cos;
  using std::sin;
  return Scaled(cos(x.a), T(-sin(x.a)), x);
}
template <typename T, int N>
inline Jet<T, N> exp(const Jet<T, N>& x) {
  using std::exp;
  const T e = exp(x.a);
  return Scaled(e, e, x);
}
template <typename T, int N>
inline Jet<T, N> log(const Jet<T, N>& x) {
  using std::log;
  return Scaled(log(x.a), T(T(1) / x.a), x);
}
template <typename T, int N>
inline Jet<T, N> abs(const Jet<T, N>& x) {
  return x.a < T(0) ? -x : x;
}
template <typename T, int N>
inline Jet<T, N> atan2(const Jet<T, N>& y, const Jet<T, N>& x) {
  using std::atan2;
  // d atan2(y, x) = (x dy − y dx) / (x² + y²)
  const T inv = T(1) / (x.a * x.a + y.a * y.a);
  return Combine(atan2(y.a, x.a), T(-y.a * inv), x, T(x.a * inv), y);
}
template <typename T, int N>
inline bool isfinite(const Jet<T, N>& x) {
  using std::isfinite;
  if (!isfinite(x.a)) return false;
  for (int i = 0; i < x.n; ++i) {
    if (!isfinite(x.v[i])) return false;
  }
  return true;
}

template <typename T, int N>
inline double ScalarValue(const Jet<T, N>& x) {
  return ScalarValue(x.a);
}

}  // namespace oat

namespace Eigen {

template <typename T, int N>
struct NumTraits<oat::Jet<T, N>> : oat::AutodiffNumTraits<oat::Jet<T, N>> {};

}  // namespace Eigen
