#include "oat/common/test_jacobian.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <unsupported/Eigen/KroneckerProduct>

#include "oat/common/so3.h"

namespace oat::testing {
namespace {

using ::testing::HasSubstr;

// f(x) = (x₀² x₁, log x₂, e^{x₀} x₂): its Jacobian by hand.
Eigen::Vector3d Curve(const Eigen::Vector3d& x) {
  return {x(0) * x(0) * x(1), std::log(x(2)), std::exp(x(0)) * x(2)};
}

Eigen::Matrix3d CurveJacobian(const Eigen::Vector3d& x) {
  Eigen::Matrix3d J;
  J << 2 * x(0) * x(1), x(0) * x(0), 0,  //
      0, 0, 1 / x(2),                    //
      std::exp(x(0)) * x(2), 0, std::exp(x(0));
  return J;
}

TEST(TestJacobianTest, AKnownJacobianPasses) {
  const Eigen::Vector3d x(0.7, -1.3, 40.0);  // the last coordinate's step scales with |x₂|
  EXPECT_TRUE(CheckJacobian(Curve, x, CurveJacobian(x), {.absolute = 1e-9, .relative = 1e-9}));
}

TEST(TestJacobianTest, AWrongJacobianFailsNamingTheWorstEntry) {
  const Eigen::Vector3d x(0.7, -1.3, 0.4);
  Eigen::Matrix3d J = CurveJacobian(x);
  J(1, 2) += 1e-3;
  J(0, 0) += 1e-6;
  const ::testing::AssertionResult result = CheckJacobian(Curve, x, J, {.absolute = 1e-8});
  ASSERT_FALSE(result);
  EXPECT_THAT(result.message(), HasSubstr("2 of 9 entries outside the tolerance"));
  EXPECT_THAT(result.message(),
              HasSubstr("worst (1, 2): analytic " + FormatShortest(J(1, 2)) + ", numeric "));
  EXPECT_THAT(result.message(), HasSubstr("> tolerance 1e-08 (absolute 1e-08 + relative 0)"));
  // A missing sign, the commonest slip, fails at any sensible tolerance.
  EXPECT_FALSE(CheckJacobian(Curve, x, Eigen::Matrix3d(-CurveJacobian(x)), {.relative = 0.5}));
}

TEST(TestJacobianTest, ShapesAndNaNsAreFailures) {
  const Eigen::Vector3d x(0.7, -1.3, 0.4);
  const ::testing::AssertionResult shape =
      CheckJacobian(Curve, x, Eigen::MatrixXd::Zero(3, 2), {.absolute = 1.0});
  ASSERT_FALSE(shape);
  EXPECT_THAT(shape.message(), HasSubstr("analytic Jacobian is 3 × 2, numeric 3 × 3"));
  Eigen::Matrix3d J = CurveJacobian(x);
  J(2, 1) = std::numeric_limits<double>::quiet_NaN();
  const ::testing::AssertionResult nan = CheckJacobian(Curve, x, J, {.absolute = 1e300});
  ASSERT_FALSE(nan);
  EXPECT_THAT(nan.message(), HasSubstr("worst (2, 1): analytic nan"));
}

TEST(TestJacobianTest, RelativeToleranceUsesTheSmallerMagnitude) {
  const Eigen::MatrixXd a = Eigen::MatrixXd::Constant(1, 1, 1.0);
  const Eigen::MatrixXd n = Eigen::MatrixXd::Constant(1, 1, 1.5);
  EXPECT_FALSE(JacobiansAgree(a, n, {.relative = 0.49}));  // 0.49 · 1.5 would pass
  EXPECT_TRUE(JacobiansAgree(a, n, {.relative = 0.5}));
  EXPECT_TRUE(JacobiansAgree(n, a, {.relative = 0.5}));
}

TEST(TestJacobianTest, TheDefaultStepIsCbrtEpsilonTimesTheScale) {
  Eigen::Vector2d x(0.25, -3000.0);
  Eigen::Vector2d largest_step = Eigen::Vector2d::Zero();
  const auto spy = [&](const Eigen::Vector2d& y) {
    largest_step = largest_step.cwiseMax((y - x).cwiseAbs());
    return y.sum();
  };
  NumericJacobian(spy, x);
  const double h = std::cbrt(std::numeric_limits<double>::epsilon());
  EXPECT_NEAR(largest_step(0), h, 1e-15);
  EXPECT_NEAR(largest_step(1), 3000.0 * h, 1e-9);
  largest_step.setZero();
  NumericJacobian(spy, x, {.step = 1e-3});
  EXPECT_NEAR(largest_step(0), 1e-3, 1e-15);
  EXPECT_NEAR(largest_step(1), 1e-3, 1e-9);
}

TEST(TestJacobianTest, MatricesCountAsTheirEntriesInStorageOrder) {
  // d(M²) = dM M + M dM, so in column-major vec form J = Mᵀ ⊗ I + I ⊗ M.
  Eigen::Matrix2d M;
  M << 0.3, -1.2, 2.5, 0.8;
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
  const Eigen::Matrix4d J =
      Eigen::kroneckerProduct(M.transpose(), I).eval() + Eigen::kroneckerProduct(I, M).eval();
  const auto square = [](const Eigen::Matrix2d& A) { return Eigen::Matrix2d(A * A); };
  EXPECT_TRUE(CheckJacobian(square, M, J, {.absolute = 1e-9}));
  // A scalar function's Jacobian is its gradient as a row.
  const auto trace = [](const Eigen::Matrix2d& A) { return (A * A).trace(); };
  const Eigen::Matrix<double, 1, 4> gradient(2 * M(0, 0), 2 * M(0, 1), 2 * M(1, 0), 2 * M(1, 1));
  EXPECT_TRUE(CheckJacobian(trace, M, gradient, {.absolute = 1e-9}));
}

TEST(TestJacobianTest, OnTheRotationManifold) {
  // f(q) = R(q) v with q ⊞ δθ = q ⊗ Exp(δθ): ∂f/∂δθ = −R [v]×. Differences of the
  // quaternion's four coordinates could not give this 3-column Jacobian at all.
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, -2, 0.5).normalized()));
  const Eigen::Vector3d v(0.4, 1.1, -0.7);
  const auto rotate = [&](const Eigen::Quaterniond& r) { return Eigen::Vector3d(r * v); };
  const auto plus = [](const Eigen::Quaterniond& r, const Eigen::Vector3d& theta) {
    return Eigen::Quaterniond(r * QuaternionExp<double>(theta));
  };
  const Eigen::Matrix3d J = -q.toRotationMatrix() * Skew(v);
  EXPECT_TRUE(CheckJacobianOnManifold(rotate, q, plus, J, {.absolute = 1e-10}));
  // The left perturbation's Jacobian, −[R v]×, is a different matrix and fails.
  EXPECT_FALSE(CheckJacobianOnManifold(
      rotate, q, plus, Eigen::Matrix3d(-Skew(Eigen::Vector3d(q * v))), {.absolute = 1e-3}));
}

TEST(TestJacobianTest, TimeDerivatives) {
  const auto f = [](double t) { return Eigen::Vector2d(std::sin(t), t * t * t); };
  const double t = 1.7;
  EXPECT_TRUE(JacobiansAgree(Eigen::Vector2d(std::cos(t), 3 * t * t), NumericDerivative(f, t),
                             {.absolute = 1e-9, .relative = 1e-9}));
}

}  // namespace
}  // namespace oat::testing
