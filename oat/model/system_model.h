#pragma once

/// The system-model concept: what the observability module needs of a model.
///
/// A model is a small struct in the style of a Ceres cost functor. It states its
/// dimensions and the blocks of its state manifold, and computes, for any scalar type T
/// (double, oat::Jet, oat::Taylor, nested), the dynamics ż = f(z, u) and the measurement
/// y = h(z). Adding a model is one header; a minimal example:
///
///     struct Pendulum {                      // z = (angle, rate), u = torque, y = angle
///       static constexpr int kStateDim = 2, kTangentDim = 2, kInputDim = 1,
///                            kOutputDim = 1, kNoiseDim = 1;
///       static constexpr std::array<oat::StateBlock, 2> kBlocks{
///           oat::EuclideanBlock("angle", 0, 0, 1), oat::EuclideanBlock("rate", 1, 1, 1)};
///       template <typename T>
///       Eigen::Matrix<T, 2, 1> Dynamics(const Eigen::Matrix<T, 2, 1>& z,
///                                       const Eigen::Matrix<T, 1, 1>& u) const {
///         using std::sin;
///         return {z(1), -9.81 * sin(z(0)) + u(0)};
///       }
///       template <typename T>
///       Eigen::Matrix<T, 1, 1> Measurement(const Eigen::Matrix<T, 2, 1>& z) const {
///         return z.template head<1>();
///       }
///     };
///
/// Optional members, detected at compile time:
/// - `ErrorStateJacobians(z, u, &F, &G)`: the continuous error-state Jacobians
///   (kTangentDim × kTangentDim and kTangentDim × kNoiseDim) that the stochastic metric
///   needs, δż = F δz + G w, with δz in the model's ⊞ tangent coordinates.
/// - `LieDerivatives(z, u, order, &L)`: closed-form Lie derivatives L⁰ … L^order as the
///   columns of L (kOutputDim × (kMaxLieOrder + 1)), used instead of the generic
///   Taylor-mode computation for speed; the tests check the two agree.

#include <Eigen/Core>
#include <array>
#include <concepts>

#include "oat/model/manifold.h"

namespace oat {

/// Highest Lie derivative order supported (docs/math.md §2: r = 0 … 4).
inline constexpr int kMaxLieOrder = 4;

template <typename M>
concept SystemModel = requires(const M& model, const Eigen::Matrix<double, M::kStateDim, 1>& z,
                               const Eigen::Matrix<double, M::kInputDim, 1>& u) {
  { M::kStateDim } -> std::convertible_to<int>;
  { M::kTangentDim } -> std::convertible_to<int>;
  { M::kInputDim } -> std::convertible_to<int>;
  { M::kOutputDim } -> std::convertible_to<int>;
  { M::kNoiseDim } -> std::convertible_to<int>;
  M::kBlocks;
  { model.Dynamics(z, u) } -> std::convertible_to<Eigen::Matrix<double, M::kStateDim, 1>>;
  { model.Measurement(z) } -> std::convertible_to<Eigen::Matrix<double, M::kOutputDim, 1>>;
};

template <typename M>
using StateVector = Eigen::Matrix<double, M::kStateDim, 1>;
template <typename M>
using InputVector = Eigen::Matrix<double, M::kInputDim, 1>;
template <typename M>
using FMatrix = Eigen::Matrix<double, M::kTangentDim, M::kTangentDim>;
template <typename M>
using GMatrix = Eigen::Matrix<double, M::kTangentDim, M::kNoiseDim>;

template <typename M>
concept HasErrorStateJacobians = SystemModel<M> &&
    requires(const M& model, const StateVector<M>& z, const InputVector<M>& u, FMatrix<M>* F,
             GMatrix<M>* G) {
  model.ErrorStateJacobians(z, u, F, G);
};

template <typename M>
concept HasClosedFormLieDerivatives = SystemModel<M> &&
    requires(const M& model, const StateVector<M>& z, const InputVector<M>& u,
             Eigen::Matrix<double, M::kOutputDim, kMaxLieOrder + 1>* L) {
  model.LieDerivatives(z, u, 2, L);
};

}  // namespace oat
