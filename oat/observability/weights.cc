#include "oat/observability/weights.h"

#include <cmath>

#include "oat/common/error.h"
#include "oat/common/numeric.h"

namespace oat {
namespace {

void CheckOrder(int order) {
  if (order < 0 || order > 4) ThrowFieldError("order", order, "must be in [0, 4]");
}

}  // namespace

Eigen::MatrixXd E2logCoefficients(int order, double window) {
  CheckOrder(order);
  CheckPositive("window", window);
  Eigen::MatrixXd w(order + 1, order + 1);
  for (int i = 0; i <= order; ++i) {
    for (int j = 0; j <= order; ++j) {
      w(i, j) = std::pow(window, i + j + 1) / ((i + j + 1) * Factorial(i) * Factorial(j));
    }
  }
  return w;
}

Eigen::MatrixXd IntervalCoefficients(int order, const std::vector<double>& taus) {
  CheckOrder(order);
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(order + 1, order + 1);
  for (const double tau : taus) {
    CheckFinite("tau", tau);
    for (int i = 0; i <= order; ++i) {
      for (int j = 0; j <= order; ++j) {
        // τ⁰ = 1 also for τ = 0 (the measurement at the window start).
        w(i, j) += std::pow(tau, i + j) / (Factorial(i) * Factorial(j));
      }
    }
  }
  return w;
}

Eigen::MatrixXd KroneckerWeight(const Eigen::MatrixXd& coefficients,
                                const Eigen::MatrixXd& output_weight) {
  const Eigen::Index m = output_weight.rows();
  Eigen::MatrixXd W(coefficients.rows() * m, coefficients.cols() * m);
  for (Eigen::Index i = 0; i < coefficients.rows(); ++i) {
    for (Eigen::Index j = 0; j < coefficients.cols(); ++j) {
      W.block(i * m, j * m, m, m) = coefficients(i, j) * output_weight;
    }
  }
  return W;
}

std::vector<double> WindowStarts(double t0, double duration, double window) {
  CheckFinite("t0", t0);
  CheckNonNegative("duration", duration);
  CheckPositive("window", window);
  const double count = std::floor(duration / window * (1.0 + 1e-9));
  if (count > 1e7) ThrowFieldError("window", window, "gives more than 1e7 windows");
  std::vector<double> starts(static_cast<size_t>(count));
  for (size_t n = 0; n < starts.size(); ++n) starts[n] = t0 + static_cast<double>(n) * window;
  return starts;
}

std::vector<double> MeasurementOffsets(double rate, int window_index, double window) {
  return MeasurementOffsets(rate, window_index, window, window);
}

std::vector<double> MeasurementOffsets(double rate, int window_index, double window,
                                       double length) {
  CheckPositive("camera_rate", rate);
  CheckPositive("window", window);
  CheckPositive("length", length);
  if (window_index < 0) ThrowFieldError("window_index", window_index, "must be >= 0");
  if (length * rate > 1e6) {
    ThrowFieldError("camera_rate", rate, "gives more than 1e6 measurements per window");
  }
  const double start = window_index * window;  // t̄_n − t0
  const double tolerance = 1e-9;               // in measurement periods
  // Integer measurement indices, the first at or after the window start.
  auto k = static_cast<long long>(std::ceil(start * rate - tolerance));
  std::vector<double> taus;
  for (;; ++k) {
    const double tau = static_cast<double>(k) / rate - start;
    if (tau * rate >= length * rate - tolerance) break;
    taus.push_back(std::max(tau, 0.0));
  }
  return taus;
}

}  // namespace oat
