#pragma once

// ⊞ / ⊟ on the IMU state for the derivative tests (right perturbation, docs/architecture.md §3).

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "oat/common/so3.h"
#include "oat/estimation/state.h"

namespace oat::estimation::testing {

/// Central-difference step ∛ε (the states are of order 1).
inline const double kStep = std::cbrt(std::numeric_limits<double>::epsilon());

inline ImuState BoxPlus(const ImuState& x, const Eigen::Matrix<double, kImuDim, 1>& d) {
  ImuState y = x;
  y.p_WI += d.segment<3>(kImuP);
  y.q_WI = (x.q_WI * QuaternionExp<double>(Eigen::Vector3d(d.segment<3>(kImuTheta)))).normalized();
  y.v_W += d.segment<3>(kImuV);
  y.b_g += d.segment<3>(kImuBg);
  y.b_a += d.segment<3>(kImuBa);
  return y;
}

/// a ⊟ b: the δ with a = b ⊞ δ.
inline Eigen::Matrix<double, kImuDim, 1> BoxMinus(const ImuState& a, const ImuState& b) {
  Eigen::Matrix<double, kImuDim, 1> d;
  d.segment<3>(kImuP) = a.p_WI - b.p_WI;
  d.segment<3>(kImuTheta) = QuaternionLog<double>(b.q_WI.conjugate() * a.q_WI);
  d.segment<3>(kImuV) = a.v_W - b.v_W;
  d.segment<3>(kImuBg) = a.b_g - b.b_g;
  d.segment<3>(kImuBa) = a.b_a - b.b_a;
  return d;
}

/// A generic moving, biased IMU state.
inline ImuState ExampleImuState() {
  ImuState x;
  x.p_WI = {0.3, -1.2, 2.1};
  x.q_WI = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()));
  x.v_W = {1.1, -0.4, 0.3};
  x.b_g = {0.01, -0.02, 0.015};
  x.b_a = {0.05, 0.1, -0.08};
  return x;
}

}  // namespace oat::estimation::testing
