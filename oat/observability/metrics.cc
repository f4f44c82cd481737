#include "oat/observability/metrics.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "oat/common/error.h"

namespace oat {
namespace {

void Validate(const Eigen::MatrixXd& M, const std::vector<int>& selection,
              const MetricOptions& options) {
  if (M.rows() != M.cols()) {
    ThrowFieldError("M", std::to_string(M.rows()) + " x " + std::to_string(M.cols()),
                    "must be square");
  }
  const int n = static_cast<int>(M.rows());
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(M(i, j))) {
        ThrowFieldError("M(" + std::to_string(i) + ", " + std::to_string(j) + ")", M(i, j),
                        "must be a finite number");
      }
    }
  }
  if (selection.empty()) ThrowFieldError("selection", "{}", "must not be empty");
  std::vector<int> first_position(n, -1);
  for (int p = 0; p < static_cast<int>(selection.size()); ++p) {
    const int index = selection[p];
    const std::string field = "selection[" + std::to_string(p) + "]";
    if (index < 0 || index >= n) {
      ThrowFieldError(field, index,
                      "must be in [0, " + std::to_string(n) + ") for M of size " +
                          std::to_string(n) + " x " + std::to_string(n));
    }
    if (first_position[index] >= 0) {
      ThrowFieldError(field, index,
                      "duplicates selection[" + std::to_string(first_position[index]) + "]");
    }
    first_position[index] = p;
  }
  options.Validate();
}

/// R: every index of 0..n−1 not in the selection, increasing.
std::vector<int> Rest(int n, const std::vector<int>& selection) {
  std::vector<bool> selected(n, false);
  for (const int index : selection) selected[index] = true;
  std::vector<int> rest;
  rest.reserve(n - selection.size());
  for (int i = 0; i < n; ++i) {
    if (!selected[i]) rest.push_back(i);
  }
  return rest;
}

/// A and, for the marginal, what its gradient needs.
struct Selection {
  Eigen::MatrixXd A;      ///< k × k, ordered as the selection.
  std::vector<int> rest;  ///< R, increasing; empty for the sub-block.
  Eigen::MatrixXd F;      ///< M_SR (M_RR + δI)⁻¹, k × |R|.
  /// ∂δ/∂tr(M_RR): marginal_regularization / |R| where tr(M_RR)/|R| > 1, else 0.
  double d_delta_d_trace = 0.0;
};

/// M_s = ½(M + Mᵀ) must already be symmetric and validated.
Selection Select(const Eigen::MatrixXd& M_s, const std::vector<int>& selection,
                 const MetricOptions& options) {
  Selection out;
  out.A = M_s(selection, selection);
  if (!options.marginal) return out;
  out.rest = Rest(static_cast<int>(M_s.rows()), selection);
  const auto& rest = out.rest;
  if (rest.empty()) return out;  // Nothing else to estimate: the marginal is the sub-block.

  const double r = static_cast<double>(rest.size());
  Eigen::MatrixXd K = M_s(rest, rest);
  const double mean_diagonal = K.trace() / r;
  const double delta = options.marginal_regularization * std::max(1.0, mean_diagonal);
  if (mean_diagonal > 1.0) out.d_delta_d_trace = options.marginal_regularization / r;
  K.diagonal().array() += delta;

  // Singular when a pivot of K = P L D Lᵀ Pᵀ is at rounding level (LDLT::rcond() misses
  // exact zeros: its solve treats zero pivots as a pseudo-inverse).
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(K);
  const Eigen::VectorXd abs_D = ldlt.vectorD().cwiseAbs();
  if (ldlt.info() != Eigen::Success ||
      !(abs_D.minCoeff() > r * std::numeric_limits<double>::epsilon() * abs_D.maxCoeff())) {
    throw Error("M: M_RR + delta I (delta = " + ToString(delta) +
                ") is singular, so the marginal is undefined; M must be positive semidefinite "
                "and marginal_regularization > 0 if some states are unobservable");
  }
  const Eigen::MatrixXd M_SR = M_s(selection, rest);
  out.F = ldlt.solve(M_SR.transpose()).transpose();
  out.A -= out.F * M_SR.transpose();
  out.A = (0.5 * (out.A + out.A.transpose())).eval();  // Exactly symmetric for the eigensolver.
  return out;
}

/// J(A) and, if G_A is not null, ∂J/∂A (k × k).
double MetricOfSelected(const Eigen::MatrixXd& A, const MetricOptions& options,
                        Eigen::MatrixXd* G_A) {
  const int k = static_cast<int>(A.rows());
  switch (options.kind) {
    case MetricKind::kTrace:
      if (G_A != nullptr) *G_A = Eigen::MatrixXd::Identity(k, k);
      return A.trace();

    case MetricKind::kLogDet: {
      // log det(A + εI) = 2 Σ log L_ii with A + εI = L Lᵀ; ∂/∂A = (A + εI)⁻¹.
      Eigen::MatrixXd A_eps = A;
      A_eps.diagonal().array() += options.log_det_epsilon;
      const Eigen::LLT<Eigen::MatrixXd> llt(A_eps);
      if (llt.info() != Eigen::Success) {
        ThrowFieldError("log_det_epsilon", options.log_det_epsilon,
                        "A + epsilon I is not positive definite (the selected information has "
                        "an eigenvalue below -epsilon), so log det is undefined");
      }
      if (G_A != nullptr) *G_A = llt.solve(Eigen::MatrixXd::Identity(k, k));
      return 2.0 * llt.matrixLLT().diagonal().array().log().sum();
    }

    case MetricKind::kAOptimal: {
      // −tr(X), X = (A + εI)⁻¹ = L⁻ᵀ L⁻¹ with A + εI = L Lᵀ, so tr X = ‖L⁻¹‖²_F ≥ 0;
      // dJ = tr(X dA X), so ∂/∂A = X X = (A + εI)⁻².
      Eigen::MatrixXd A_eps = A;
      A_eps.diagonal().array() += options.log_det_epsilon;
      const Eigen::LLT<Eigen::MatrixXd> llt(A_eps);
      if (llt.info() != Eigen::Success) {
        const double lambda_1 =
            Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A, Eigen::EigenvaluesOnly)
                .eigenvalues()(0);
        ThrowFieldError("log_det_epsilon", options.log_det_epsilon,
                        "A + epsilon I is not positive definite (the smallest eigenvalue of the "
                        "selected information is " +
                            ToString(lambda_1) +
                            ", not above -epsilon), so a_optimal, -tr((A + epsilon I)^-1), is "
                            "undefined");
      }
      const Eigen::MatrixXd L_inv = llt.matrixL().solve(Eigen::MatrixXd::Identity(k, k));
      const double J = -L_inv.squaredNorm();
      Eigen::MatrixXd X_squared;
      if (G_A != nullptr) {
        const Eigen::MatrixXd X = L_inv.transpose() * L_inv;
        X_squared = X * X;
        X_squared = (0.5 * (X_squared + X_squared.transpose())).eval();
      }
      if (!std::isfinite(J) || (G_A != nullptr && !X_squared.allFinite())) {
        ThrowFieldError("log_det_epsilon", options.log_det_epsilon,
                        "A + epsilon I is numerically singular, so a_optimal, "
                        "-tr((A + epsilon I)^-1), or its gradient overflows; increase "
                        "log_det_epsilon");
      }
      if (G_A != nullptr) *G_A = std::move(X_squared);
      return J;
    }

    case MetricKind::kMinEig:
    case MetricKind::kInverseCond: {
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(
          A, G_A != nullptr ? Eigen::ComputeEigenvectors : Eigen::EigenvaluesOnly);
      if (eig.info() != Eigen::Success) throw Error("M: eigendecomposition of A did not converge");
      const double lambda_1 = eig.eigenvalues()(0);
      if (options.kind == MetricKind::kMinEig) {
        if (G_A != nullptr) {
          const Eigen::VectorXd v_1 = eig.eigenvectors().col(0);
          *G_A = v_1 * v_1.transpose();
        }
        return lambda_1;
      }
      const double lambda_k = eig.eigenvalues()(k - 1);
      if (!(lambda_k > 0.0)) {
        // A = 0 (for PSD M): no information, the worst value; the ratio has no limit there.
        if (G_A != nullptr) *G_A = Eigen::MatrixXd::Zero(k, k);
        return 0.0;
      }
      if (G_A != nullptr) {
        const Eigen::VectorXd v_1 = eig.eigenvectors().col(0);
        const Eigen::VectorXd v_k = eig.eigenvectors().col(k - 1);
        *G_A = (lambda_k * v_1 * v_1.transpose() - lambda_1 * v_k * v_k.transpose()) /
               (lambda_k * lambda_k);
      }
      return lambda_1 / lambda_k;
    }
  }
  ThrowFieldError("kind", static_cast<int>(options.kind), "is not a MetricKind");
}

}  // namespace

Eigen::MatrixXd SelectedInformation(const Eigen::MatrixXd& M, const std::vector<int>& selection,
                                    const MetricOptions& options) {
  Validate(M, selection, options);
  const Eigen::MatrixXd M_s = 0.5 * (M + M.transpose());
  return Select(M_s, selection, options).A;
}

double EvaluateMetric(const Eigen::MatrixXd& M, const std::vector<int>& selection,
                      const MetricOptions& options, Eigen::MatrixXd* gradient) {
  Validate(M, selection, options);
  const Eigen::MatrixXd M_s = 0.5 * (M + M.transpose());
  const Selection s = Select(M_s, selection, options);
  Eigen::MatrixXd G_A;
  const double J = MetricOfSelected(s.A, options, gradient != nullptr ? &G_A : nullptr);
  if (gradient == nullptr) return J;

  const int n = static_cast<int>(M.rows());
  const int k = static_cast<int>(selection.size());
  Eigen::MatrixXd& G = *gradient;
  if (s.rest.empty() || !options.marginal) {
    G = Eigen::MatrixXd::Zero(n, n);
    G(selection, selection) = G_A;
  } else {
    // Ḡ = Eᵀ Ḡ_A E with E = [I, −F] in the original index order.
    Eigen::MatrixXd E = Eigen::MatrixXd::Zero(k, n);
    E(Eigen::all, selection) = Eigen::MatrixXd::Identity(k, k);
    E(Eigen::all, s.rest) = -s.F;
    G = E.transpose() * G_A * E;
    // δ follows tr(M_RR): ∂A/∂δ = M_SR (M_RR + δI)⁻² M_RS = F Fᵀ.
    if (s.d_delta_d_trace != 0.0) {
      const double dJ_d_delta = (G_A * s.F).cwiseProduct(s.F).sum();
      for (const int i : s.rest) G(i, i) += s.d_delta_d_trace * dJ_d_delta;
    }
  }
  G = (0.5 * (G + G.transpose())).eval();
  return J;
}

double EvaluateScaledMetric(const Eigen::MatrixXd& M, const std::vector<int>& selection,
                            const MetricOptions& options, const Eigen::VectorXd& scale,
                            Eigen::MatrixXd* gradient) {
  if (scale.size() == 0) return EvaluateMetric(M, selection, options, gradient);
  if (scale.size() != static_cast<Eigen::Index>(selection.size())) {
    ThrowFieldError(
        "scale (size)", scale.size(),
        "must be one per selected coordinate (" + std::to_string(selection.size()) + ")");
  }
  Eigen::VectorXd d = Eigen::VectorXd::Ones(M.rows());
  for (Eigen::Index p = 0; p < scale.size(); ++p) {
    if (!(scale(p) > 0.0) || !std::isfinite(scale(p))) {
      ThrowFieldError("scale[" + std::to_string(p) + "]", scale(p), "must be a finite number > 0");
    }
    const int index = selection[p];
    if (index >= 0 && index < M.rows()) d(index) = scale(p);
  }
  const Eigen::MatrixXd scaled = d.asDiagonal() * M * d.asDiagonal();
  const double J = EvaluateMetric(scaled, selection, options, gradient);
  if (gradient != nullptr) *gradient = d.asDiagonal() * *gradient * d.asDiagonal();
  return J;
}

}  // namespace oat
