#include "oat/spline/uniform_bspline.h"

#include <string>

#include "oat/common/numeric.h"

namespace oat {
namespace {

double Binomial(int n, int k) {
  if (k < 0 || k > n) return 0.0;
  return Factorial(n) / (Factorial(k) * Factorial(n - k));
}

/// n!/(n−d)!, the coefficient of u^{n−d} in d^d/du^d u^n.
double FallingFactorial(int n, int d) {
  double f = 1.0;
  for (int i = 0; i < d; ++i) f *= n - i;
  return f;
}

}  // namespace

BlendingMatrix UniformBlendingMatrix(int order) {
  if (order < 1 || order > kMaxSplineOrder) {
    ThrowFieldError("order", order, "must be in [1, " + std::to_string(kMaxSplineOrder) + "]");
  }
  const int k = order;
  BlendingMatrix M(k, k);
  for (int s = 0; s < k; ++s) {
    for (int n = 0; n < k; ++n) {
      double sum = 0.0;
      for (int l = s; l < k; ++l) {
        const double sign = ((l - s) % 2 == 0) ? 1.0 : -1.0;
        sum += sign * Binomial(k, l - s) * std::pow(k - 1 - l, k - 1 - n);  // pow(0, 0) = 1
      }
      M(s, n) = Binomial(k - 1, n) / Factorial(k - 1) * sum;
    }
  }
  return M;
}

namespace internal {

BasisVector SegmentWeights(const BlendingMatrix& M, double u, int derivative, double dt) {
  const int k = static_cast<int>(M.rows());
  BasisVector powers = BasisVector::Zero(k);
  if (derivative < k) {
    double u_power = 1.0;
    for (int n = derivative; n < k; ++n) {
      powers(n) = FallingFactorial(n, derivative) * u_power;
      u_power *= u;
    }
    powers /= std::pow(dt, derivative);
  }
  return M.lazyProduct(powers);
}

WeightMatrix SegmentWeightsUpTo(const BlendingMatrix& M, double u, int max_derivative, double dt) {
  const int k = static_cast<int>(M.rows());
  // P(n, d) = d^d/dt^d of u^n = n!/(n−d)! u^(n−d) / Δt^d.
  WeightMatrix P = WeightMatrix::Zero(k, max_derivative + 1);
  double u_power[kMaxSplineOrder];
  u_power[0] = 1.0;
  for (int n = 1; n < k; ++n) u_power[n] = u_power[n - 1] * u;
  double inv_dt_power = 1.0;
  for (int d = 0; d <= max_derivative && d < k; ++d, inv_dt_power /= dt) {
    for (int n = d; n < k; ++n) P(n, d) = FallingFactorial(n, d) * u_power[n - d] * inv_dt_power;
  }
  return M.lazyProduct(P);
}

Eigen::MatrixXd DerivativeGramian(const BlendingMatrix& M, int num_control_points, int derivative,
                                  double dt) {
  const int k = static_cast<int>(M.rows());
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(num_control_points, num_control_points);
  if (derivative >= k) return G;
  // Segment basis d-th derivative in u: M D ū with D mapping ū to its d-th derivative;
  // ∫₀¹ ū ūᵀ du is the Hilbert matrix 1/(a + b + 1).
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(k, k);
  for (int n = derivative; n < k; ++n) D(n, n - derivative) = FallingFactorial(n, derivative);
  Eigen::MatrixXd hilbert(k, k);
  for (int a = 0; a < k; ++a) {
    for (int b = 0; b < k; ++b) hilbert(a, b) = 1.0 / (a + b + 1);
  }
  const Eigen::MatrixXd B = Eigen::MatrixXd(M) * D;
  // dt from dt du, 1/dt^(2d) from the chain rule applied twice.
  const Eigen::MatrixXd Q = B * hilbert * B.transpose() * std::pow(dt, 1 - 2 * derivative);
  for (int segment = 0; segment + k <= num_control_points; ++segment) {
    G.block(segment, segment, k, k) += Q;
  }
  return G;
}

}  // namespace internal

Eigen::MatrixXd DifferenceMatrix(int num_control_points, int derivative, double dt) {
  if (derivative < 0 || derivative >= num_control_points) {
    ThrowFieldError("derivative", derivative,
                    "must be in [0, " + std::to_string(num_control_points - 1) + "]");
  }
  CheckPositive("knot_spacing", dt);
  Eigen::MatrixXd D = Eigen::MatrixXd::Identity(num_control_points, num_control_points);
  for (int d = 0; d < derivative; ++d) {
    const Eigen::Index n = D.rows() - 1;
    D = ((D.bottomRows(n) - D.topRows(n)) / dt).eval();
  }
  return D;
}

}  // namespace oat
