#pragma once

/// Scalar metrics of an information matrix (docs/math.md §6), with their gradients.
///
/// On a symmetric positive-semidefinite information matrix M (n × n; A_Ξ of E²LOG or B_Ξ
/// of the stochastic filter) and a selection S of tangent indices (e.g. the three of
/// p_IC), the metric acts either on
///   - the sub-block   M_SS                          (the paper: J_obs = tr(M S)), or
///   - the marginal    M_SS − M_SR M_RR⁻¹ M_RS       (Schur complement, R = the rest),
///     the information about S once the other states are estimated too.
/// Kinds, on the selected matrix A (k × k) with eigenvalues λ₁ ≤ … ≤ λ_k:
///   trace         tr A
///   min_eig       λ₁
///   log_det       log det(A + ε I)                 (ε = MetricOptions::log_det_epsilon)
///   inverse_cond  λ₁ / λ_k
///   a_optimal     −tr((A + ε I)⁻¹)                 (the same ε)
/// Planning maximises the metric. a_optimal is minus the A-optimality criterion: −Σσ², the
/// negated sum of the marginal variances of the selected states (m² for p_IC), so that, like
/// every kind, larger is better.
///
/// A is ordered as the selection (A(p, q) couples selection[p] and selection[q]); the
/// selection may be in any order and non-contiguous, R is every other index, increasing.
/// If the selection covers every index the marginal is the sub-block. Only the symmetric
/// part ½(M + Mᵀ) of M is used.
///
/// Gradients are with respect to the full M, returned as a symmetric n × n matrix Ḡ with
/// dJ = ⟨Ḡ, dM⟩ for symmetric dM, from Ḡ_A = ∂J/∂A:
///   trace         I
///   min_eig       v₁ v₁ᵀ
///   log_det       (A + ε I)⁻¹
///   inverse_cond  (λ_k v₁ v₁ᵀ − λ₁ v_k v_kᵀ) / λ_k²
///   a_optimal     (A + ε I)⁻² = X X,  X = (A + ε I)⁻¹
/// scattered into rows and columns S for the sub-block. For the marginal, with
/// K = M_RR + δ I and F = M_SR K⁻¹, the envelope identity
/// d(M_SS − M_SR K⁻¹ M_RS) = E dM Eᵀ with E = [I, −F] gives Ḡ = Eᵀ Ḡ_A E; because δ
/// follows tr(M_RR), where tr(M_RR)/|R| > 1 also Ḡ_RR += (ρ/|R|) ⟨Ḡ_A, F Fᵀ⟩ I
/// (ρ = marginal_regularization, ∂A/∂δ = F Fᵀ).
///
/// Scales (issue 32). A selection may mix units (m, rad, s), which a sum of variances or a
/// determinant weighs arbitrarily. With per-coordinate scales s_p (selection order) every
/// metric acts instead on D M D, D = diag(s) on the selected coordinates and 1 elsewhere: the
/// marginal and the sub-block become D_S A D_S, so a_optimal = −Σ σ_p² / s_p². With s the prior
/// σ of each coordinate that is the share of each prior's variance left, in no unit. The
/// gradient is Ḡ_M = D Ḡ' D, Ḡ' that of the metric at D M D. MetricScale says how the objective
/// (oat/objective/trajectory_objective.h) chooses s.
///
/// min_eig and inverse_cond are not differentiable where the extreme eigenvalue is
/// repeated; there the gradient of one eigenvector's branch is returned. inverse_cond is
/// 0, with a zero gradient, where λ_k ≤ 0 (no information; the ratio has no limit there).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "oat/common/archive.h"

namespace oat {

enum class MetricKind { kTrace, kMinEig, kLogDet, kInverseCond, kAOptimal };
template <>
struct EnumNames<MetricKind> {
  static constexpr std::array<std::pair<MetricKind, std::string_view>, 5> kValues{
      {{MetricKind::kTrace, "trace"},
       {MetricKind::kMinEig, "min_eig"},
       {MetricKind::kLogDet, "log_det"},
       {MetricKind::kInverseCond, "inverse_cond"},
       {MetricKind::kAOptimal, "a_optimal"}}};
};

/// "trace", "min_eig", "log_det", "inverse_cond", "a_optimal".
inline std::string_view MetricKindName(MetricKind kind) { return EnumName(kind); }
/// Inverse of MetricKindName; throws Error naming `field` and the value otherwise.
inline MetricKind ParseMetricKind(std::string_view text, std::string_view field = "metric") {
  return ParseEnum<MetricKind>(text, field);
}

/// The per-coordinate scales of a metric (header comment): none (s = 1), or each selected
/// coordinate's prior σ (the rig's extrinsic and time-offset σ, the estimator's IMU-state σ).
enum class MetricScale { kUnit, kPrior };
template <>
struct EnumNames<MetricScale> {
  static constexpr std::array<std::pair<MetricScale, std::string_view>, 2> kValues{
      {{MetricScale::kUnit, "unit"}, {MetricScale::kPrior, "prior"}}};
};

struct MetricOptions {
  /// Which scalar of the selected information.
  MetricKind kind = MetricKind::kTrace;
  /// Act on the Schur-complement (marginal) information instead of the sub-block.
  bool marginal = false;
  /// ε in log det(A + ε I) (log_det) and in −tr((A + ε I)⁻¹) (a_optimal): one ε serves
  /// both kinds, so that a singular selection gives a finite value. Absolute, so it should be
  /// small against the scale of M's eigenvalues. (The name predates a_optimal; it is a config
  /// key.)
  double log_det_epsilon = 1e-9;
  /// Relative regularisation of M_RR in the Schur complement: M_RR + δ I with
  /// δ = marginal_regularization · max(1, tr(M_RR) / |R|), so that states that are
  /// themselves unobservable do not make the marginal undefined.
  double marginal_regularization = 1e-10;
  /// unit | prior: the scales s of D M D (header comment). Absent (the default, and absent
  /// from a written configuration): prior when the selection includes the time offset t_d,
  /// whose seconds mix with metres and radians, else unit, the metric of before issue 32.
  std::optional<MetricScale> scale;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("kind", &kind);
    a->Visit("marginal", &marginal);
    a->Visit("log_det_epsilon", &log_det_epsilon, NonNegative());
    a->Visit("marginal_regularization", &marginal_regularization, NonNegative());
    a->Visit("scale", &scale);
  }
  void Validate() const { ValidateFields(*this); }
};

/// The selected information matrix A (sub-block or marginal), k × k, in selection order.
/// Throws Error for the input errors of EvaluateMetric.
Eigen::MatrixXd SelectedInformation(const Eigen::MatrixXd& M, const std::vector<int>& selection,
                                    const MetricOptions& options);

/// J(M); if `gradient` is not null, also Ḡ = ∂J/∂M (n × n, symmetric). Throws Error for an
/// empty, out-of-range or repeated selection, a non-square or non-finite M, a negative
/// option, a singular M_RR + δ I (marginal), log_det or a_optimal where A + ε I is not
/// positive definite, or a_optimal where it is so near singular that J or Ḡ overflows.
double EvaluateMetric(const Eigen::MatrixXd& M, const std::vector<int>& selection,
                      const MetricOptions& options, Eigen::MatrixXd* gradient = nullptr);

/// The metric of D M D (header comment), `scale` the s_p of the selection (selection order,
/// each finite and > 0); Ḡ = D Ḡ' D. An empty `scale` is EvaluateMetric(M, …) itself.
/// (options.scale is the objective's choice of s and is not read here.)
double EvaluateScaledMetric(const Eigen::MatrixXd& M, const std::vector<int>& selection,
                            const MetricOptions& options, const Eigen::VectorXd& scale,
                            Eigen::MatrixXd* gradient = nullptr);

}  // namespace oat
