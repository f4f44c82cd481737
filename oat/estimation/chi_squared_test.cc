#include "oat/estimation/chi_squared.h"

#include <gtest/gtest.h>

#include <cmath>

#include "oat/common/error.h"

namespace oat::estimation {
namespace {

TEST(ChiSquaredTest, QuantileMatchesPublishedTables) {
  // NIST/SEMATECH e-Handbook §1.3.6.7.4 (three decimals).
  EXPECT_NEAR(ChiSquaredQuantile(0.975, 120), 152.211, 5e-4);
  EXPECT_NEAR(ChiSquaredQuantile(0.025, 120), 91.573, 5e-4);
  EXPECT_NEAR(ChiSquaredQuantile(0.95, 1), 3.841, 5e-4);
  EXPECT_NEAR(ChiSquaredQuantile(0.95, 2), 5.991, 5e-4);
  EXPECT_NEAR(ChiSquaredQuantile(0.95, 10), 18.307, 5e-4);
  EXPECT_NEAR(ChiSquaredQuantile(0.99, 100), 135.807, 5e-4);
  EXPECT_NEAR(ChiSquaredQuantile(0.05, 2), 0.103, 5e-4);
  EXPECT_NEAR(ChiSquaredQuantile(0.95, 41), 56.942, 5e-4);
}

TEST(ChiSquaredTest, QuantileIsTheExactInverseNotTheApproximation) {
  // Closed forms: dof 2 is exponential, F = 1 − e^{−x/2}; dof 1: F = erf(√(x/2)).
  for (const double p : {1e-6, 0.01, 0.3, 0.5, 0.9, 0.999999}) {
    EXPECT_NEAR(ChiSquaredQuantile(p, 2), -2.0 * std::log1p(-p), 1e-11 * (1 - 2 * std::log1p(-p)));
    EXPECT_NEAR(std::erf(std::sqrt(ChiSquaredQuantile(p, 1) / 2)), p, 1e-12);
  }
  for (const double dof : {1.0, 3.0, 6.0, 41.0, 120.0, 1000.0}) {
    for (const double p : {0.001, 0.025, 0.5, 0.95, 0.975, 0.999}) {
      EXPECT_NEAR(ChiSquaredCdf(ChiSquaredQuantile(p, dof), dof), p, 1e-12)
          << "dof " << dof << " p " << p;
    }
  }
}

TEST(ChiSquaredTest, CdfMatchesClosedForms) {
  for (const double x : {0.01, 0.5, 2.0, 7.0, 30.0}) {
    EXPECT_NEAR(ChiSquaredCdf(x, 2), 1.0 - std::exp(-x / 2), 1e-14);
    EXPECT_NEAR(ChiSquaredCdf(x, 1), std::erf(std::sqrt(x / 2)), 1e-14);
    // dof 4: 1 − e^{−x/2} (1 + x/2).
    EXPECT_NEAR(ChiSquaredCdf(x, 4), 1.0 - std::exp(-x / 2) * (1 + x / 2), 1e-14);
  }
}

TEST(ChiSquaredTest, NormalQuantileMatchesKnownValues) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-14);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(NormalQuantile(1e-10), -6.361340902404056, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.01), -2.326347874040841, 1e-13);
}

TEST(ChiSquaredTest, AverageNeesBandIsTheScaledChiSquaredQuantiles) {
  const NeesBand band = AverageNeesBand(20, 6);
  EXPECT_NEAR(band.lower, 91.573 / 20, 5e-4 / 20);
  EXPECT_NEAR(band.upper, 152.211 / 20, 5e-4 / 20);
  EXPECT_TRUE(band.Contains(6.0));
  EXPECT_FALSE(band.Contains(8.0));
}

TEST(ChiSquaredTest, InvalidArgumentsThrow) {
  EXPECT_THROW(ChiSquaredQuantile(0.0, 3), Error);
  EXPECT_THROW(ChiSquaredQuantile(1.0, 3), Error);
  EXPECT_THROW(ChiSquaredQuantile(0.5, 0), Error);
  EXPECT_THROW(AverageNeesBand(0, 6), Error);
}

}  // namespace
}  // namespace oat::estimation
