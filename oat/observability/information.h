#pragma once

/// Information matrices over a trajectory's windows (docs/math.md §3–5).
///
/// Deterministic, E²LOG (Preiss et al.; paper §V-A):
///     A_Ξ = Σ_n O_nᵀ W1 O_n,   O_n at the window start t̄_n.
///
/// Stochastic, the interval information filter (Frey et al.; paper §V-B), per window n with
/// transition Φ_n = Π_k (I + Δt F(t_k)), noise S_n = G Q_c Gᵀ at t̄_n and interval weight W2:
///     P⁺_n    = B_n⁻¹ + H Φ_n S_n Φ_nᵀ            (noise injected at the window start)
///     Y_n     = (P⁺_n)⁻¹ + O_nᵀ W2 O_n             (measurements in the window)
///     B_{n+1} = Φ_n⁻ᵀ Y_n Φ_n⁻¹,   B_0 = P_0⁻¹,   B_Ξ = B_N.
/// This is the paper's joint [e; w] update with E_n = [I, √H Φ_n G Q_c^{1/2}] and w
/// marginalised. It runs in covariance form (P_{n+1} = Φ_n Y_n⁻¹ Φ_nᵀ): the symmetric
/// positive-definite P⁺_n and Y_n are inverted through their Cholesky factors (an Error if
/// either is not positive definite), and B_Ξ = Φ⁻ᵀ Y Φ⁻¹ is formed by LU solves with Φ,
/// so Φ and B_Ξ are never inverted. Y_n can be ill-conditioned when the information is
/// very large. For the VI error state, imu_interval_filter.h runs the same recursion in
/// information form without inverting Y or P⁺; this generic form is its reference.

#include <Eigen/Core>
#include <vector>

#include "oat/model/system_model.h"
#include "oat/observability/observability_matrix.h"

namespace oat {

/// What the stochastic recursion needs of one window.
struct StochasticWindow {
  Eigen::MatrixXd Phi;    ///< n × n window transition Φ_n
  Eigen::MatrixXd noise;  ///< n × n, G Q_c Gᵀ at the window start
  Eigen::MatrixXd O;      ///< m(r+1) × n observability matrix at the window start
  Eigen::MatrixXd W2;     ///< m(r+1) × m(r+1) interval weight
};

/// B_Ξ. If `history` is given it receives B_1 … B_N (the information after each window).
/// Throws Error if P0 or a window's P⁺ or Y is not positive definite, or Φ is singular.
Eigen::MatrixXd StochasticInformation(const std::vector<StochasticWindow>& windows,
                                      const Eigen::MatrixXd& P0, double window,
                                      std::vector<Eigen::MatrixXd>* history = nullptr);

/// Reverse-mode derivative of StochasticInformation: given B̄ = ∂J/∂B_Ξ (symmetric), the
/// gradients of J with respect to each window's Φ_n, noise S_n and O_n.
struct StochasticAdjoint {
  std::vector<Eigen::MatrixXd> Phi;
  std::vector<Eigen::MatrixXd> noise;
  std::vector<Eigen::MatrixXd> O;
};
StochasticAdjoint StochasticInformationAdjoint(const std::vector<StochasticWindow>& windows,
                                               const Eigen::MatrixXd& P0, double window,
                                               const Eigen::MatrixXd& B_bar);

/// Π_k (I + Δt F(z_k, u_k)) over the given samples, the first one applied first.
template <SystemModel Model>
requires HasErrorStateJacobians<Model> FMatrix<Model> WindowTransition(
    const Model& model, const std::vector<StateVector<Model>>& z,
    const std::vector<InputVector<Model>>& u, double dt) {
  FMatrix<Model> Phi = FMatrix<Model>::Identity();
  FMatrix<Model> F;
  GMatrix<Model> G;
  for (size_t k = 0; k < z.size(); ++k) {
    model.ErrorStateJacobians(z[k], u[k], &F, &G);
    Phi = (FMatrix<Model>::Identity() + dt * F) * Phi;
  }
  return Phi;
}

/// A_Ξ = Σ_n O_nᵀ W1 O_n over window-start states z_n and inputs u_n; `per_window`, if
/// given, receives each Ã_n.
template <SystemModel Model>
Eigen::MatrixXd E2logInformation(const Model& model, const std::vector<StateVector<Model>>& z,
                                 const std::vector<InputVector<Model>>& u, int order,
                                 const Eigen::MatrixXd& W1,
                                 std::vector<Eigen::MatrixXd>* per_window = nullptr,
                                 LieMethod method = LieMethod::kAuto) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(Model::kTangentDim, Model::kTangentDim);
  if (per_window != nullptr) per_window->clear();
  for (size_t n = 0; n < z.size(); ++n) {
    const Eigen::MatrixXd O = ObservabilityMatrix(model, z[n], u[n], order, method);
    const Eigen::MatrixXd A_n = O.transpose() * W1 * O;
    A += A_n;
    if (per_window != nullptr) per_window->push_back(A_n);
  }
  return A;
}

}  // namespace oat
