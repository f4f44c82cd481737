#pragma once

/// Univariate truncated Taylor series: x(t) = Σ_{i=0}^{D} c_i t^i, with arithmetic that
/// keeps every coefficient up to degree D exact (Griewank & Walther, "Evaluating
/// Derivatives", ch. 13). Evaluating a function on a Taylor argument gives the Taylor
/// coefficients of the composition; with Jet coefficients it also gives their derivatives
/// with respect to the Jet's variables. The observability module uses it to compute Lie
/// derivatives as time derivatives of the output along the flow of the dynamics.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>

#include "oat/common/scalar.h"

namespace oat {

template <typename T, int D>
struct Taylor {
  static_assert(D >= 0, "Taylor degree must be non-negative");
  std::array<T, D + 1> c{};  ///< c[i]: coefficient of t^i

  Taylor() = default;
  template <typename S, std::enable_if_t<std::is_arithmetic_v<S>, int> = 0>
  Taylor(S value) {  // NOLINT(google-explicit-constructor)
    c[0] = T(value);
  }
  template <typename S = T, std::enable_if_t<!std::is_arithmetic_v<S>, int> = 0>
  explicit Taylor(const T& value) {
    c[0] = value;
  }

  Taylor& operator+=(const Taylor& o) { return *this = *this + o; }
  Taylor& operator-=(const Taylor& o) { return *this = *this - o; }
  Taylor& operator*=(const Taylor& o) { return *this = *this * o; }
  Taylor& operator/=(const Taylor& o) { return *this = *this / o; }
};

template <typename T, int D>
inline Taylor<T, D> operator+(const Taylor<T, D>& x) {
  return x;
}
template <typename T, int D>
inline Taylor<T, D> operator-(const Taylor<T, D>& x) {
  Taylor<T, D> r;
  for (int i = 0; i <= D; ++i) r.c[i] = -x.c[i];
  return r;
}
template <typename T, int D>
inline Taylor<T, D> operator+(const Taylor<T, D>& x, const Taylor<T, D>& y) {
  Taylor<T, D> r;
  for (int i = 0; i <= D; ++i) r.c[i] = x.c[i] + y.c[i];
  return r;
}
template <typename T, int D>
inline Taylor<T, D> operator-(const Taylor<T, D>& x, const Taylor<T, D>& y) {
  Taylor<T, D> r;
  for (int i = 0; i <= D; ++i) r.c[i] = x.c[i] - y.c[i];
  return r;
}
template <typename T, int D>
inline Taylor<T, D> operator*(const Taylor<T, D>& x, const Taylor<T, D>& y) {
  Taylor<T, D> r;
  for (int k = 0; k <= D; ++k) {
    T sum = x.c[0] * y.c[k];
    for (int j = 1; j <= k; ++j) sum += x.c[j] * y.c[k - j];
    r.c[k] = sum;
  }
  return r;
}
template <typename T, int D>
inline Taylor<T, D> operator/(const Taylor<T, D>& x, const Taylor<T, D>& y) {
  // q = x / y  ⇔  q y = x:  q_k = (x_k − Σ_{j=1}^{k} y_j q_{k−j}) / y_0
  Taylor<T, D> q;
  const T inv = T(1) / y.c[0];
  for (int k = 0; k <= D; ++k) {
    T sum = x.c[k];
    for (int j = 1; j <= k; ++j) sum -= y.c[j] * q.c[k - j];
    q.c[k] = sum * inv;
  }
  return q;
}

#define OAT_TAYLOR_MIXED_OPS(S)                                      \
  template <typename T, int D>                                       \
  inline Taylor<T, D> operator+(const Taylor<T, D>& x, const S& s) { \
    Taylor<T, D> r = x;                                              \
    r.c[0] = x.c[0] + s;                                             \
    return r;                                                        \
  }                                                                  \
  template <typename T, int D>                                       \
  inline Taylor<T, D> operator+(const S& s, const Taylor<T, D>& x) { \
    return x + s;                                                    \
  }                                                                  \
  template <typename T, int D>                                       \
  inline Taylor<T, D> operator-(const Taylor<T, D>& x, const S& s) { \
    Taylor<T, D> r = x;                                              \
    r.c[0] = x.c[0] - s;                                             \
    return r;                                                        \
  }                                                                  \
  template <typename T, int D>                                       \
  inline Taylor<T, D> operator-(const S& s, const Taylor<T, D>& x) { \
    Taylor<T, D> r = -x;                                             \
    r.c[0] = s - x.c[0];                                             \
    return r;                                                        \
  }                                                                  \
  template <typename T, int D>                                       \
  inline Taylor<T, D> operator*(const Taylor<T, D>& x, const S& s) { \
    Taylor<T, D> r;                                                  \
    for (int i = 0; i <= D; ++i) r.c[i] = x.c[i] * s;                \
    return r;                                                        \
  }                                                                  \
  template <typename T, int D>                                       \
  inline Taylor<T, D> operator*(const S& s, const Taylor<T, D>& x) { \
    return x * s;                                                    \
  }                                                                  \
  template <typename T, int D>                                       \
  inline Taylor<T, D> operator/(const Taylor<T, D>& x, const S& s) { \
    return x * (1.0 / s);                                            \
  }                                                                  \
  template <typename T, int D>                                       \
  inline Taylor<T, D> operator/(const S& s, const Taylor<T, D>& x) { \
    return Taylor<T, D>(s) / x;                                      \
  }
OAT_TAYLOR_MIXED_OPS(double)
#undef OAT_TAYLOR_MIXED_OPS

#define OAT_TAYLOR_COMPARISON(op)                                         \
  template <typename T, int D>                                            \
  inline bool operator op(const Taylor<T, D>& x, const Taylor<T, D>& y) { \
    return x.c[0] op y.c[0];                                              \
  }                                                                       \
  template <typename T, int D>                                            \
  inline bool operator op(const Taylor<T, D>& x, double y) {              \
    return x.c[0] op y;                                                   \
  }                                                                       \
  template <typename T, int D>                                            \
  inline bool operator op(double x, const Taylor<T, D>& y) {              \
    return x op y.c[0];                                                   \
  }
OAT_TAYLOR_COMPARISON(<)
OAT_TAYLOR_COMPARISON(<=)
OAT_TAYLOR_COMPARISON(>)
OAT_TAYLOR_COMPARISON(>=)
OAT_TAYLOR_COMPARISON(==)
OAT_TAYLOR_COMPARISON(!=)
#undef OAT_TAYLOR_COMPARISON

template <typename T, int D>
inline Taylor<T, D> sqrt(const Taylor<T, D>& x) {
  using std::sqrt;
  // s² = x:  s_k = (x_k − Σ_{j=1}^{k−1} s_j s_{k−j}) / (2 s_0)
  Taylor<T, D> s;
  s.c[0] = sqrt(x.c[0]);
  const T inv = T(1) / (T(2) * s.c[0]);
  for (int k = 1; k <= D; ++k) {
    T sum = x.c[k];
    for (int j = 1; j < k; ++j) sum -= s.c[j] * s.c[k - j];
    s.c[k] = sum * inv;
  }
  return s;
}

/// sin and cos together: k s_k = Σ_{j=1}^{k} j x_j c_{k−j},  k c_k = −Σ_{j=1}^{k} j x_j s_{k−j}.
template <typename T, int D>
inline void SinCos(const Taylor<T, D>& x, Taylor<T, D>* s, Taylor<T, D>* c) {
  using std::cos;
  using std::sin;
  s->c[0] = sin(x.c[0]);
  c->c[0] = cos(x.c[0]);
  for (int k = 1; k <= D; ++k) {
    T ss = T(0), cc = T(0);
    for (int j = 1; j <= k; ++j) {
      const T jx = double(j) * x.c[j];
      ss += jx * c->c[k - j];
      cc -= jx * s->c[k - j];
    }
    s->c[k] = ss / double(k);
    c->c[k] = cc / double(k);
  }
}
template <typename T, int D>
inline Taylor<T, D> sin(const Taylor<T, D>& x) {
  Taylor<T, D> s, c;
  SinCos(x, &s, &c);
  return s;
}
template <typename T, int D>
inline Taylor<T, D> cos(const Taylor<T, D>& x) {
  Taylor<T, D> s, c;
  SinCos(x, &s, &c);
  return c;
}
/// e' = e x':  k e_k = Σ_{j=1}^{k} j x_j e_{k−j}.
template <typename T, int D>
inline Taylor<T, D> exp(const Taylor<T, D>& x) {
  using std::exp;
  Taylor<T, D> e;
  e.c[0] = exp(x.c[0]);
  for (int k = 1; k <= D; ++k) {
    T sum = T(0);
    for (int j = 1; j <= k; ++j) sum += double(j) * x.c[j] * e.c[k - j];
    e.c[k] = sum / double(k);
  }
  return e;
}

template <typename T, int D>
inline double ScalarValue(const Taylor<T, D>& x) {
  return ScalarValue(x.c[0]);
}

}  // namespace oat

namespace Eigen {

template <typename T, int D>
struct NumTraits<oat::Taylor<T, D>> : oat::AutodiffNumTraits<oat::Taylor<T, D>> {};

}  // namespace Eigen
