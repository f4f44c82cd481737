// Tests of the forward-mode Jet and the truncated Taylor series against closed forms.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "oat/common/jet.h"
#include "oat/common/so3.h"
#include "oat/common/taylor.h"

namespace oat {
namespace {

using J2 = Jet<double, 2>;

TEST(JetTest, DerivativesOfElementaryFunctionsMatchClosedForms) {
  const double x0 = 0.7, y0 = 1.9;
  const J2 x = J2::Variable(x0, 0, 2), y = J2::Variable(y0, 1, 2);
  const J2 f = sin(x) * sqrt(y) / x + exp(x * y) - cos(y) * 3.0 + log(y) - atan2(y, x);
  const double r2 = x0 * x0 + y0 * y0;
  const double dfdx = (std::cos(x0) * x0 - std::sin(x0)) / (x0 * x0) * std::sqrt(y0) +
                      y0 * std::exp(x0 * y0) + y0 / r2;
  const double dfdy = std::sin(x0) / x0 * 0.5 / std::sqrt(y0) + x0 * std::exp(x0 * y0) +
                      3.0 * std::sin(y0) + 1.0 / y0 - x0 / r2;
  EXPECT_NEAR(f.a,
              std::sin(x0) * std::sqrt(y0) / x0 + std::exp(x0 * y0) - 3 * std::cos(y0) +
                  std::log(y0) - std::atan2(y0, x0),
              1e-14);
  EXPECT_NEAR(f.v[0], dfdx, 1e-13);
  EXPECT_NEAR(f.v[1], dfdy, 1e-13);
}

TEST(JetTest, ActiveCountLimitsWorkAndConstantsCarryNoDerivatives) {
  Jet<double, 8> x = Jet<double, 8>::Variable(2.0, 1, 3);
  const Jet<double, 8> c = 5.0;
  EXPECT_EQ(c.n, 0);
  const Jet<double, 8> y = x * c + c;
  EXPECT_EQ(y.n, 3);
  EXPECT_EQ(y.v[1], 5.0);
  EXPECT_EQ(y.v[0], 0.0);
  EXPECT_EQ(y.v[2], 0.0);
}

TEST(JetTest, NestedJetsGiveMixedSecondDerivatives) {
  // f(x, y) = x² y³: ∂²f/∂x∂y = 6 x y².
  using Inner = Jet<double, 1>;
  using Outer = Jet<Inner, 1>;
  const double x0 = 1.3, y0 = -0.4;
  const Outer x{Inner::Variable(x0, 0, 1)};          // x varies in the inner jet
  const Outer y = Outer::Variable(Inner(y0), 0, 1);  // y varies in the outer jet
  const Outer f = x * x * y * y * y;
  EXPECT_NEAR(f.v[0].v[0], 6 * x0 * y0 * y0, 1e-13);
  EXPECT_NEAR(f.v[0].a, 3 * x0 * x0 * y0 * y0, 1e-13);
  EXPECT_NEAR(f.a.v[0], 2 * x0 * y0 * y0 * y0, 1e-13);
}

TEST(JetTest, WorksInsideEigenQuaternions) {
  // d/dθ of R(q ⊗ Exp(θ)) v at θ = 0 is −R(q) [v]×.
  using J3 = Jet<double, 3>;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, -1).normalized()));
  const Eigen::Vector3d v(0.3, -1.0, 2.0);
  Eigen::Matrix<J3, 3, 1> theta;
  for (int i = 0; i < 3; ++i) theta(i) = J3::Variable(0.0, i, 3);
  const Eigen::Quaternion<J3> qj = q.cast<J3>() * QuaternionExp<J3>(theta);
  const Eigen::Matrix<J3, 3, 1> rotated = qj * v.cast<J3>();
  const Eigen::Matrix3d expected = -q.toRotationMatrix() * Skew(v);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(rotated(r).v[c], expected(r, c), 1e-14);
  }
}

using T4 = Taylor<double, 4>;

T4 Variable(double x0) {
  T4 t(x0);
  t.c[1] = 1.0;  // x(t) = x0 + t
  return t;
}

TEST(TaylorTest, SeriesOfElementaryFunctionsMatchClosedForms) {
  const T4 t = Variable(0.0);
  const T4 e = exp(t), s = sin(t), c = cos(t), g = 1.0 / (1.0 - t), r = sqrt(1.0 + t);
  const double fact[] = {1, 1, 2, 6, 24};
  for (int k = 0; k <= 4; ++k) {
    EXPECT_NEAR(e.c[k], 1.0 / fact[k], 1e-15);
    EXPECT_NEAR(g.c[k], 1.0, 1e-15);
  }
  EXPECT_NEAR(s.c[1], 1.0, 1e-15);
  EXPECT_NEAR(s.c[3], -1.0 / 6, 1e-15);
  EXPECT_NEAR(s.c[2], 0.0, 1e-15);
  EXPECT_NEAR(c.c[2], -0.5, 1e-15);
  EXPECT_NEAR(c.c[4], 1.0 / 24, 1e-15);
  // √(1 + t) = 1 + t/2 − t²/8 + t³/16 − 5t⁴/128
  EXPECT_NEAR(r.c[2], -1.0 / 8, 1e-15);
  EXPECT_NEAR(r.c[4], -5.0 / 128, 1e-15);
}

TEST(TaylorTest, ProductAndQuotientAreTruncatedPolynomialArithmetic) {
  T4 a, b;
  a.c = {1.0, 2.0, -1.0, 0.5, 3.0};
  b.c = {2.0, -1.0, 0.25, 1.0, -2.0};
  const T4 p = a * b;
  // Cauchy product coefficient 3: a0b3 + a1b2 + a2b1 + a3b0.
  EXPECT_NEAR(p.c[3], 1.0 * 1.0 + 2.0 * 0.25 + (-1.0) * (-1.0) + 0.5 * 2.0, 1e-15);
  const T4 q = p / b;
  for (int k = 0; k <= 4; ++k) EXPECT_NEAR(q.c[k], a.c[k], 1e-13);
}

TEST(TaylorTest, JetCoefficientsCarryParameterDerivatives) {
  // x(t) = exp(λ t): coefficient k is λ^k / k!, with d/dλ = λ^{k−1} / (k−1)!.
  using TJ = Taylor<Jet<double, 1>, 3>;
  const double lambda = 0.6;
  TJ t;
  t.c[1] = Jet<double, 1>::Variable(lambda, 0, 1);
  const TJ e = exp(t);
  EXPECT_NEAR(e.c[3].a, lambda * lambda * lambda / 6, 1e-15);
  EXPECT_NEAR(e.c[3].v[0], lambda * lambda / 2, 1e-15);
  EXPECT_NEAR(e.c[2].v[0], lambda, 1e-15);
}

}  // namespace
}  // namespace oat
