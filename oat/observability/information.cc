#include "oat/observability/information.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <string>

#include "oat/common/error.h"

namespace oat {
namespace {

Eigen::MatrixXd Symmetrized(const Eigen::MatrixXd& M) { return 0.5 * (M + M.transpose()); }

/// The inverse of SPD `M` by Cholesky; throws Error naming `what` otherwise.
Eigen::MatrixXd SpdInverse(const Eigen::MatrixXd& M, const std::string& what) {
  const Eigen::LLT<Eigen::MatrixXd> llt(Symmetrized(M));
  if (llt.info() != Eigen::Success) {
    throw Error(what + ": not positive definite (check the prior covariance and noise)");
  }
  return Symmetrized(llt.solve(Eigen::MatrixXd::Identity(M.rows(), M.cols())));
}

/// Φ⁻ᵀ Y Φ⁻¹ by LU solves.
Eigen::MatrixXd Congruence(const Eigen::PartialPivLU<Eigen::MatrixXd>& lu_transpose,
                           const Eigen::MatrixXd& Y) {
  const Eigen::MatrixXd Z = lu_transpose.solve(Y).transpose();  // Y Φ⁻¹ (Y symmetric)
  return Symmetrized(lu_transpose.solve(Z));
}

void Validate(const std::vector<StochasticWindow>& windows, const Eigen::MatrixXd& P0) {
  if (P0.rows() != P0.cols() || !P0.allFinite()) {
    throw Error("prior covariance P0: must be a finite square matrix");
  }
  const Eigen::Index n = P0.rows();
  for (size_t i = 0; i < windows.size(); ++i) {
    const StochasticWindow& w = windows[i];
    const std::string where = "stochastic window " + std::to_string(i);
    if (w.Phi.rows() != n || w.Phi.cols() != n || w.noise.rows() != n || w.noise.cols() != n ||
        w.O.cols() != n || w.W2.rows() != w.O.rows() || w.W2.cols() != w.O.rows()) {
      throw Error(where + ": inconsistent matrix sizes");
    }
    if (!w.Phi.allFinite() || !w.noise.allFinite() || !w.O.allFinite() || !w.W2.allFinite()) {
      throw Error(where + ": non-finite entries (NaN or inf)");
    }
  }
}

struct ForwardStep {
  Eigen::MatrixXd P_plus_inv;                         // (P⁺)⁻¹
  Eigen::MatrixXd C;                                  // Y⁻¹ (all but the last window)
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_transpose;  // LU of Φᵀ (last window)
};

}  // namespace

Eigen::MatrixXd StochasticInformation(const std::vector<StochasticWindow>& windows,
                                      const Eigen::MatrixXd& P0, double window,
                                      std::vector<Eigen::MatrixXd>* history) {
  Validate(windows, P0);
  CheckPositive("window", window);
  if (history != nullptr) history->clear();
  if (windows.empty()) return SpdInverse(P0, "prior covariance P0");
  Eigen::MatrixXd P = Symmetrized(P0);
  Eigen::MatrixXd B;
  for (size_t n = 0; n < windows.size(); ++n) {
    const StochasticWindow& w = windows[n];
    const std::string where = "stochastic window " + std::to_string(n);
    const Eigen::MatrixXd P_plus = P + window * w.Phi * w.noise * w.Phi.transpose();
    const Eigen::MatrixXd Y = SpdInverse(P_plus, where + ": P+") + w.O.transpose() * w.W2 * w.O;
    const bool last = n + 1 == windows.size();
    if (last || history != nullptr) {
      const Eigen::PartialPivLU<Eigen::MatrixXd> lu(w.Phi.transpose());
      if (!(std::abs(lu.determinant()) > 0.0)) throw Error(where + ": transition Φ is singular");
      B = Congruence(lu, Y);
      if (history != nullptr) history->push_back(B);
    }
    if (!last) {
      const Eigen::MatrixXd PhiC = w.Phi.lazyProduct(SpdInverse(Y, where + ": Y"));
      P = Symmetrized(PhiC.lazyProduct(w.Phi.transpose()));
    }
  }
  return B;
}

StochasticAdjoint StochasticInformationAdjoint(const std::vector<StochasticWindow>& windows,
                                               const Eigen::MatrixXd& P0, double window,
                                               const Eigen::MatrixXd& B_bar_in) {
  Validate(windows, P0);
  CheckPositive("window", window);
  const size_t N = windows.size();
  StochasticAdjoint adjoint;
  adjoint.Phi.resize(N);
  adjoint.noise.resize(N);
  adjoint.O.resize(N);
  if (N == 0) return adjoint;

  // Forward pass, keeping what the backward pass needs.
  std::vector<ForwardStep> steps(N);
  Eigen::MatrixXd P = Symmetrized(P0);
  Eigen::MatrixXd B;
  for (size_t n = 0; n < N; ++n) {
    const StochasticWindow& w = windows[n];
    const std::string where = "stochastic window " + std::to_string(n);
    const Eigen::MatrixXd P_plus = P + window * w.Phi * w.noise * w.Phi.transpose();
    steps[n].P_plus_inv = SpdInverse(P_plus, where + ": P+");
    const Eigen::MatrixXd Y = steps[n].P_plus_inv + w.O.transpose() * w.W2 * w.O;
    if (n + 1 < N) {
      steps[n].C = SpdInverse(Y, where + ": Y");
      P = Symmetrized(w.Phi * steps[n].C * w.Phi.transpose());
    } else {
      steps[n].lu_transpose.compute(w.Phi.transpose());
      if (!(std::abs(steps[n].lu_transpose.determinant()) > 0.0)) {
        throw Error(where + ": transition Φ is singular");
      }
      B = Congruence(steps[n].lu_transpose, Y);
    }
  }

  // Backward pass.
  const Eigen::MatrixXd B_bar = Symmetrized(B_bar_in);
  Eigen::MatrixXd P_next_bar;  // ∂J/∂P_{n+1}
  for (size_t i = N; i-- > 0;) {
    const StochasticWindow& w = windows[i];
    Eigen::MatrixXd Y_bar;
    if (i + 1 == N) {
      // B = Φ⁻ᵀ Y Φ⁻¹:  Ȳ = Φ⁻¹ B̄ Φ⁻ᵀ,  Φ̄ = −2 B B̄ Φ⁻ᵀ  (B̄ Φ⁻ᵀ = (Φ⁻¹ B̄)ᵀ).
      const Eigen::PartialPivLU<Eigen::MatrixXd> lu(w.Phi);
      const Eigen::MatrixXd Phi_inv_B_bar = lu.solve(B_bar);
      Y_bar = Symmetrized(lu.solve(Phi_inv_B_bar.transpose()));
      adjoint.Phi[i] = -2.0 * B * Phi_inv_B_bar.transpose();
    } else {
      // P_{n+1} = Φ C Φᵀ:  Φ̄ = 2 P̄ Φ C,  C̄ = Φᵀ P̄ Φ,  Ȳ = −C C̄ C.
      const Eigen::MatrixXd& C = steps[i].C;
      adjoint.Phi[i] = 2.0 * P_next_bar * w.Phi * C;
      const Eigen::MatrixXd C_bar = w.Phi.transpose() * P_next_bar * w.Phi;
      Y_bar = Symmetrized(-C * C_bar * C);
    }
    // Y = (P⁺)⁻¹ + Oᵀ W2 O.
    adjoint.O[i] = 2.0 * w.W2 * w.O * Y_bar;
    const Eigen::MatrixXd& Pp_inv = steps[i].P_plus_inv;
    const Eigen::MatrixXd P_plus_bar = Symmetrized(-Pp_inv * Y_bar * Pp_inv);
    // P⁺ = P_n + H Φ S Φᵀ.
    adjoint.Phi[i] += 2.0 * window * P_plus_bar * w.Phi * w.noise;
    adjoint.noise[i] = window * w.Phi.transpose() * P_plus_bar * w.Phi;
    P_next_bar = P_plus_bar;
  }
  return adjoint;
}

}  // namespace oat
