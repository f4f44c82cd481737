#pragma once

/// The χ² distribution, for the estimator's Mahalanobis gate and the evaluation's NEES band.
///
///     F(x; k) = P(k/2, x/2),   P(a, x) = γ(a, x) / Γ(a)   (regularised lower incomplete gamma)
///
/// P is evaluated by its power series for x < a + 1 and by the Lentz continued fraction of
/// the upper function otherwise (Numerical Recipes §6.2), to ~1e-15 relative. The quantile
/// F⁻¹(p; k) starts from the Wilson–Hilferty approximation
/// k (1 − 2/(9k) + z √(2/(9k)))³, z = Φ⁻¹(p), and is refined by safeguarded Newton steps on
/// F(x) − p (bisection whenever a step leaves the bracket), so it is the exact quantile to
/// ~1e-12 relative, not the approximation.

namespace oat::estimation {

/// P(a, x) for a > 0, x ≥ 0 (Error otherwise).
double RegularizedGammaP(double a, double x);

/// F(x; dof), the χ² cumulative distribution with dof > 0 degrees of freedom.
double ChiSquaredCdf(double x, double dof);

/// x with F(x; dof) = p, for p in (0, 1) and dof > 0 (Error otherwise).
double ChiSquaredQuantile(double p, double dof);

/// Φ⁻¹(p), the standard normal quantile, p in (0, 1) (Acklam's rational approximation
/// refined by one Halley step on erfc, ~1e-15 relative).
double NormalQuantile(double p);

/// The two-sided band for the average NEES of M independent runs of a d-dof error: if each
/// run's NEES is χ²(d), then M · NEES_avg ~ χ²(M d), so with probability `confidence`
///
///     NEES_avg ∈ [χ²_{(1−c)/2}(M d) / M,  χ²_{(1+c)/2}(M d) / M].
///
/// For M = 20, d = 6, c = 0.95: [91.573 / 20, 152.211 / 20] = [4.579, 7.611].
struct NeesBand {
  double lower = 0.0;
  double upper = 0.0;
  bool Contains(double nees) const { return nees >= lower && nees <= upper; }
};
NeesBand AverageNeesBand(int runs, int dof, double confidence = 0.95);

}  // namespace oat::estimation
