#include "oat/estimation/chi_squared.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "oat/common/error.h"

namespace oat::estimation {
namespace {

constexpr double kEpsilon = 1e-16;

/// Series γ(a, x) / Γ(a) = e^{−x} x^a / Γ(a) Σ_n x^n / (a (a+1) … (a+n)), for x < a + 1.
double GammaSeries(double a, double x) {
  double term = 1.0 / a;
  double sum = term;
  for (int n = 1; n < 10000; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * kEpsilon) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

/// Continued fraction for Γ(a, x) / Γ(a) (modified Lentz), for x ≥ a + 1.
double GammaContinuedFraction(double a, double x) {
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < kEpsilon) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

/// The χ² density f(x; k) = x^{k/2−1} e^{−x/2} / (2^{k/2} Γ(k/2)).
double ChiSquaredPdf(double x, double dof) {
  if (x <= 0.0) return 0.0;
  const double a = 0.5 * dof;
  return std::exp((a - 1.0) * std::log(x) - 0.5 * x - a * std::log(2.0) - std::lgamma(a));
}

}  // namespace

double RegularizedGammaP(double a, double x) {
  if (!(a > 0.0) || !std::isfinite(a)) ThrowFieldError("a", a, "must be > 0");
  if (!(x >= 0.0)) ThrowFieldError("x", x, "must be >= 0");
  if (x == 0.0) return 0.0;
  if (std::isinf(x)) return 1.0;
  return x < a + 1.0 ? GammaSeries(a, x) : 1.0 - GammaContinuedFraction(a, x);
}

double ChiSquaredCdf(double x, double dof) {
  if (!(dof > 0.0) || !std::isfinite(dof)) ThrowFieldError("dof", dof, "must be > 0");
  if (x <= 0.0) return 0.0;
  return RegularizedGammaP(0.5 * dof, 0.5 * x);
}

double NormalQuantile(double p) {
  if (!(p > 0.0 && p < 1.0)) ThrowFieldError("p", p, "must be in (0, 1)");
  // Acklam's coefficients.
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                 -2.759285104469687e+02, 1.383577518672690e+02,
                                 -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                 -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                 -2.400758277161838e+00, -2.549732539343734e+00,
                                 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                                 2.445134137142996e+00, 3.754408661907416e+00};
  constexpr double kLow = 0.02425;
  double x = 0.0;
  if (p < kLow) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p <= 1.0 - kLow) {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    const double q = std::sqrt(-2.0 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  // One Halley step on Φ(x) − p, Φ(x) = erfc(−x/√2)/2.
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2.0 * std::numbers::pi) * std::exp(0.5 * x * x);
  return x - u / (1.0 + 0.5 * x * u);
}

double ChiSquaredQuantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0)) ThrowFieldError("p", p, "must be in (0, 1)");
  if (!(dof > 0.0) || !std::isfinite(dof)) ThrowFieldError("dof", dof, "must be > 0");
  // Wilson–Hilferty start.
  const double z = NormalQuantile(p);
  const double h = 2.0 / (9.0 * dof);
  double x = dof * std::pow(std::max(1.0 - h + z * std::sqrt(h), 1e-3), 3.0);
  // Bracket [lo, hi] with F(lo) < p < F(hi).
  double lo = 0.0;
  double hi = std::max(2.0 * x, 1.0);
  while (ChiSquaredCdf(hi, dof) < p) {
    lo = hi;
    hi *= 2.0;
  }
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double f = ChiSquaredCdf(x, dof) - p;
    if (f == 0.0) return x;
    if (f < 0.0) {
      lo = x;
    } else {
      hi = x;
    }
    const double density = ChiSquaredPdf(x, dof);
    double next = density > 0.0 ? x - f / density : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - x) <= 1e-14 * std::max(1.0, x) || hi - lo <= 1e-14 * hi) return next;
    x = next;
  }
  return x;
}

NeesBand AverageNeesBand(int runs, int dof, double confidence) {
  if (runs < 1) ThrowFieldError("runs", runs, "must be >= 1");
  if (dof < 1) ThrowFieldError("dof", dof, "must be >= 1");
  if (!(confidence > 0.0 && confidence < 1.0))
    ThrowFieldError("confidence", confidence, "must be in (0, 1)");
  const double n = static_cast<double>(runs) * dof;
  return {ChiSquaredQuantile(0.5 * (1.0 - confidence), n) / runs,
          ChiSquaredQuantile(0.5 * (1.0 + confidence), n) / runs};
}

}  // namespace oat::estimation
