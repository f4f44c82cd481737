#pragma once

// Test helper: a derivative against central differences, in one place instead of a loop in
// every test (in the manner of Ceres's GradientChecker and basalt's test_jacobian).
//
//     // ∂f/∂x of f: Rⁿ → Rᵐ at x, every entry within 1e-8 + 1e-6 · its magnitude:
//     EXPECT_TRUE(oat::testing::CheckJacobian(f, x, J, {.absolute = 1e-8, .relative = 1e-6}));
//     // On a manifold, with x ⊞ δ = plus(x, δ), e.g. q ⊗ Exp(δθ), and J = ∂f(x ⊞ δ)/∂δ at 0:
//     EXPECT_TRUE(oat::testing::CheckJacobianOnManifold(f, q, plus, J, {.absolute = 1e-9}));
//
// Column j of the numeric Jacobian is (f(x + h e_j) − f(x − h e_j)) / 2h, whose error is
// O(h²) from truncation plus O(ε/h) from round-off; h = ∛ε · max(1, |x_j|) balances the two
// (Nocedal & Wright, Numerical Optimization, 2nd ed., §8.1). A function's value may be a
// double or any Eigen matrix (a matrix counts as its entries in storage order, column-major
// by default); so may its argument in the Euclidean case.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "oat/common/format.h"

namespace oat::testing {

/// ∛ε, the central-difference step for a variable of order 1.
inline const double kCentralDifferenceStep = std::cbrt(std::numeric_limits<double>::epsilon());

struct NumericDiffOptions {
  /// The step h. 0 picks ∛ε · max(1, |x_j|) for each coordinate x_j (∛ε on a manifold, whose
  /// tangent starts at δ = 0); a positive step is used as given, for every coordinate — for a
  /// variable whose scale is not 1, or a function smooth only on a coarser scale.
  double step = 0.0;
};

/// An entry passes if |analytic − numeric| ≤ absolute + relative · min(|analytic|, |numeric|):
/// relative to the smaller magnitude, so the check is symmetric and never looser than one
/// relative to either side.
struct JacobianTolerance {
  double absolute = 0.0;
  double relative = 0.0;
};

namespace internal {

inline Eigen::VectorXd AsVector(double y) { return Eigen::VectorXd::Constant(1, y); }

template <typename Derived>
Eigen::VectorXd AsVector(const Eigen::MatrixBase<Derived>& y) {
  const typename Derived::PlainObject value = y;
  return Eigen::Map<const Eigen::VectorXd>(value.data(), value.size());
}

inline double Step(const NumericDiffOptions& options, double x) {
  return options.step > 0.0 ? options.step : kCentralDifferenceStep * std::max(1.0, std::abs(x));
}

}  // namespace internal

/// The central-difference Jacobian of `f` at `x` (a vector, or a matrix whose entries are
/// the variables in storage order): one column per entry of x, one row per entry of f(x).
template <typename F, typename Derived>
Eigen::MatrixXd NumericJacobian(const F& f, const Eigen::MatrixBase<Derived>& x,
                                const NumericDiffOptions& options = {}) {
  using X = typename Derived::PlainObject;
  const X x0 = x;
  Eigen::MatrixXd J;
  for (Eigen::Index j = 0; j < x0.size(); ++j) {
    const double h = internal::Step(options, x0.data()[j]);
    X plus = x0, minus = x0;
    plus.data()[j] += h;
    minus.data()[j] -= h;
    // The step as represented, not as intended: x_j ± h rounds.
    const double width = plus.data()[j] - minus.data()[j];
    const Eigen::VectorXd column =
        (internal::AsVector(f(plus)) - internal::AsVector(f(minus))) / width;
    if (j == 0) J.resize(column.size(), x0.size());
    J.col(j) = column;
  }
  return J;
}

/// The central-difference Jacobian of δ ↦ f(plus(x, δ)) at δ = 0, δ ∈ R^tangent_dim: the
/// derivative on a manifold, e.g. plus(q, δθ) = q ⊗ Exp(δθ). `plus` takes an
/// Eigen::VectorXd (or anything it converts to, such as a fixed-size vector).
template <typename F, typename X, typename Plus>
Eigen::MatrixXd NumericJacobianOnManifold(const F& f, const X& x, const Plus& plus, int tangent_dim,
                                          const NumericDiffOptions& options = {}) {
  Eigen::MatrixXd J;
  for (int j = 0; j < tangent_dim; ++j) {
    const double h = internal::Step(options, 0.0);
    const Eigen::VectorXd delta = h * Eigen::VectorXd::Unit(tangent_dim, j);
    const Eigen::VectorXd minus_delta = -delta;
    const Eigen::VectorXd column =
        (internal::AsVector(f(plus(x, delta))) - internal::AsVector(f(plus(x, minus_delta)))) /
        (2 * h);
    if (j == 0) J.resize(column.size(), tangent_dim);
    J.col(j) = column;
  }
  return J;
}

/// The central-difference derivative of t ↦ f(t) at `t` (a column, one row per entry of
/// f(t)): time derivatives, directional derivatives along a curve.
template <typename F>
Eigen::VectorXd NumericDerivative(const F& f, double t, const NumericDiffOptions& options = {}) {
  const double h = internal::Step(options, t);
  const double plus = t + h, minus = t - h;
  return (internal::AsVector(f(plus)) - internal::AsVector(f(minus))) / (plus - minus);
}

/// Success if `analytic` and `numeric` have the same shape and every entry agrees within
/// `tolerance`; otherwise a failure naming the worst entry — row, column, both values, their
/// difference and the tolerance there — and how many entries fail.
inline ::testing::AssertionResult JacobiansAgree(const Eigen::MatrixXd& analytic,
                                                 const Eigen::MatrixXd& numeric,
                                                 const JacobianTolerance& tolerance) {
  if (analytic.rows() != numeric.rows() || analytic.cols() != numeric.cols()) {
    return ::testing::AssertionFailure()
           << "analytic Jacobian is " << analytic.rows() << " × " << analytic.cols() << ", numeric "
           << numeric.rows() << " × " << numeric.cols();
  }
  Eigen::Index worst_row = 0, worst_col = 0, failures = 0;
  double worst = 0.0;  // the largest difference / tolerance among the failing entries
  for (Eigen::Index c = 0; c < analytic.cols(); ++c) {
    for (Eigen::Index r = 0; r < analytic.rows(); ++r) {
      const double a = analytic(r, c), n = numeric(r, c);
      const double error = std::abs(a - n);
      const double allowed =
          tolerance.absolute + tolerance.relative * std::min(std::abs(a), std::abs(n));
      if (error <= allowed) continue;  // NaN fails here
      const double ratio = allowed > 0.0 && !std::isnan(error)
                               ? error / allowed
                               : std::numeric_limits<double>::infinity();
      if (failures++ == 0 || ratio > worst) {
        worst = ratio;
        worst_row = r;
        worst_col = c;
      }
    }
  }
  if (failures == 0) return ::testing::AssertionSuccess();
  const double a = analytic(worst_row, worst_col), n = numeric(worst_row, worst_col);
  return ::testing::AssertionFailure()
         << failures << " of " << analytic.size() << " entries outside the tolerance; worst ("
         << worst_row << ", " << worst_col << "): analytic " << FormatShortest(a) << ", numeric "
         << FormatShortest(n) << ", |difference| " << FormatShortest(std::abs(a - n))
         << " > tolerance "
         << FormatShortest(tolerance.absolute +
                           tolerance.relative * std::min(std::abs(a), std::abs(n)))
         << " (absolute " << FormatShortest(tolerance.absolute) << " + relative "
         << FormatShortest(tolerance.relative) << ")";
}

/// JacobiansAgree(analytic, NumericJacobian(f, x, options), tolerance).
template <typename F, typename Derived>
::testing::AssertionResult CheckJacobian(const F& f, const Eigen::MatrixBase<Derived>& x,
                                         const Eigen::MatrixXd& analytic,
                                         const JacobianTolerance& tolerance,
                                         const NumericDiffOptions& options = {}) {
  return JacobiansAgree(analytic, NumericJacobian(f, x, options), tolerance);
}

/// JacobiansAgree(analytic, NumericJacobianOnManifold(f, x, plus, analytic.cols(), options),
/// tolerance).
template <typename F, typename X, typename Plus>
::testing::AssertionResult CheckJacobianOnManifold(const F& f, const X& x, const Plus& plus,
                                                   const Eigen::MatrixXd& analytic,
                                                   const JacobianTolerance& tolerance,
                                                   const NumericDiffOptions& options = {}) {
  return JacobiansAgree(
      analytic, NumericJacobianOnManifold(f, x, plus, static_cast<int>(analytic.cols()), options),
      tolerance);
}

}  // namespace oat::testing
