#include "oat/common/random.h"

#include <gtest/gtest.h>

#include <vector>

namespace oat {
namespace {

TEST(Random, SameSeedSameStreamAndStreamsDiffer) {
  Random a(DeriveSeed(7, "imu")), b(DeriveSeed(7, "imu")), c(DeriveSeed(7, "camera")),
      d(DeriveSeed(8, "imu"));
  const double xa = a.Gaussian();
  EXPECT_EQ(xa, b.Gaussian());
  EXPECT_NE(xa, c.Gaussian());
  EXPECT_NE(xa, d.Gaussian());
}

TEST(Random, GaussianHasUnitMomentsAndUniformIsInRange) {
  Random rng(1);
  const int n = 200000;
  double sum = 0.0, sum2 = 0.0, sum4 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Gaussian();
    sum += x;
    sum2 += x * x;
    sum4 += x * x * x * x;
  }
  // Standard errors: mean 1/√n ≈ 0.0022, variance √(2/n) ≈ 0.0032, 4th moment √(96/n) ≈ 0.022.
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.015);
  EXPECT_NEAR(sum4 / n, 3.0, 0.1);
  std::vector<int> counts(10, 0);
  for (int i = 0; i < 100000; ++i) {
    const double u = rng.Uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ++counts[static_cast<size_t>(u * 10)];
    ASSERT_LT(rng.UniformIndex(3), 3u);
  }
  for (const int count : counts) EXPECT_NEAR(count, 10000, 500);
}

}  // namespace
}  // namespace oat
