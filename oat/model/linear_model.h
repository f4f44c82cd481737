#pragma once

/// A linear time-invariant system ż = A z + B u, y = C z, with process noise entering as
/// G w — the model with closed-form oracles: its Lie derivatives are L^i = C A^i z +
/// C A^{i−1} B u (i ≥ 1), its observability matrix is Kalman's [C; CA; …; CA^r], and its
/// error-state Jacobians are F = A and G.

#include <Eigen/Core>
#include <array>

#include "oat/model/manifold.h"
#include "oat/model/system_model.h"

namespace oat {

template <int N, int M, int P, int Q = N>
struct LinearModel {
  static constexpr int kStateDim = N;
  static constexpr int kTangentDim = N;
  static constexpr int kInputDim = M;
  static constexpr int kOutputDim = P;
  static constexpr int kNoiseDim = Q;
  static constexpr std::array<StateBlock, 1> kBlocks{EuclideanBlock("x", 0, 0, N)};

  Eigen::Matrix<double, N, N> A = Eigen::Matrix<double, N, N>::Zero();
  Eigen::Matrix<double, N, M> B = Eigen::Matrix<double, N, M>::Zero();
  Eigen::Matrix<double, P, N> C = Eigen::Matrix<double, P, N>::Zero();
  Eigen::Matrix<double, N, Q> G = Eigen::Matrix<double, N, Q>::Identity();

  template <typename T>
  Eigen::Matrix<T, N, 1> Dynamics(const Eigen::Matrix<T, N, 1>& z,
                                  const Eigen::Matrix<T, M, 1>& u) const {
    return A.template cast<T>() * z + B.template cast<T>() * u;
  }

  template <typename T>
  Eigen::Matrix<T, P, 1> Measurement(const Eigen::Matrix<T, N, 1>& z) const {
    return C.template cast<T>() * z;
  }

  template <typename T>
  void ErrorStateJacobians(const Eigen::Matrix<T, N, 1>& /*z*/, const Eigen::Matrix<T, M, 1>& /*u*/,
                           Eigen::Matrix<T, N, N>* F, Eigen::Matrix<T, N, Q>* G_out) const {
    *F = A.template cast<T>();
    *G_out = G.template cast<T>();
  }
};

}  // namespace oat
