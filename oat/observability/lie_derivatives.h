#pragma once

/// Lie derivatives of a system model's output (paper eqs. 15–16; docs/math.md §2):
///
///     L⁰ = h(z),   L^i = (∂L^{i−1}/∂z) f(z, u),   u held at its value.
///
/// With u constant the dynamics are autonomous, and L^i(z) = d^i/dt^i h(φ_t(z)) at t = 0,
/// where φ_t is the flow of f(·, u). GenericLieDerivatives() computes exactly that by
/// Taylor-mode automatic differentiation: the flow's Taylor series z(t) = Σ z_k t^k is
/// built by r Picard steps z ← z₀ + ∫ f(z, u) dt on truncated series (each step fixes one
/// more coefficient), then L^i = i! [h(z(t))]_i. The scalar T may itself be a Jet, which
/// is how the observability matrix ∂L/∂z and its derivatives are obtained.

#include <Eigen/Core>

#include "oat/common/archive.h"
#include "oat/common/error.h"
#include "oat/common/taylor.h"
#include "oat/model/system_model.h"

namespace oat {

/// Which implementation computes L⁰ … L^r.
enum class LieMethod {
  kAuto,        ///< the model's closed form if it has one, else generic
  kGeneric,     ///< Taylor-mode automatic differentiation of f and h
  kClosedForm,  ///< the model's LieDerivatives() (Error if it has none)
};
template <>
struct EnumNames<LieMethod> {
  static constexpr std::array<std::pair<LieMethod, std::string_view>, 3> kValues{
      {{LieMethod::kAuto, "auto"},
       {LieMethod::kGeneric, "generic"},
       {LieMethod::kClosedForm, "closed_form"}}};
};

/// Largest Taylor-series state the generic path builds (bytes), below Eigen's fixed-size
/// stack limit.
inline constexpr size_t kMaxGenericStateBytes = 96 * 1024;

template <typename Model, typename T>
using LieMatrix = Eigen::Matrix<T, Model::kOutputDim, kMaxLieOrder + 1>;

namespace internal {

template <int R, typename Model, typename T>
void GenericLieDerivativesOfOrder(const Model& model,
                                  const Eigen::Matrix<T, Model::kStateDim, 1>& z,
                                  const Eigen::Matrix<T, Model::kInputDim, 1>& u,
                                  LieMatrix<Model, T>* L) {
  using S = Taylor<T, R>;
  Eigen::Matrix<S, Model::kStateDim, 1> zt;
  for (int i = 0; i < Model::kStateDim; ++i) zt(i) = S(z(i));
  Eigen::Matrix<S, Model::kInputDim, 1> ut;
  for (int i = 0; i < Model::kInputDim; ++i) ut(i) = S(u(i));
  // Picard: after step k the coefficients 0 … k of z(t) are exact.
  for (int step = 0; step < R; ++step) {
    const Eigen::Matrix<S, Model::kStateDim, 1> f = model.Dynamics(zt, ut);
    for (int i = 0; i < Model::kStateDim; ++i) {
      for (int k = R; k >= 1; --k) zt(i).c[k] = f(i).c[k - 1] / double(k);
    }
  }
  const Eigen::Matrix<S, Model::kOutputDim, 1> h = model.Measurement(zt);
  double factorial = 1.0;
  for (int k = 0; k <= R; ++k) {
    if (k > 0) factorial *= k;
    for (int a = 0; a < Model::kOutputDim; ++a) (*L)(a, k) = h(a).c[k] * factorial;
  }
}

}  // namespace internal

/// L⁰ … L^order (0 ≤ order ≤ kMaxLieOrder) as the first order + 1 columns of *L.
template <SystemModel Model, typename T>
void GenericLieDerivatives(const Model& model, const Eigen::Matrix<T, Model::kStateDim, 1>& z,
                           const Eigen::Matrix<T, Model::kInputDim, 1>& u, int order,
                           LieMatrix<Model, T>* L) {
  switch (order) {
    case 0:
      return internal::GenericLieDerivativesOfOrder<0>(model, z, u, L);
    case 1:
      return internal::GenericLieDerivativesOfOrder<1>(model, z, u, L);
    case 2:
      return internal::GenericLieDerivativesOfOrder<2>(model, z, u, L);
    case 3:
      return internal::GenericLieDerivativesOfOrder<3>(model, z, u, L);
    case 4:
      return internal::GenericLieDerivativesOfOrder<4>(model, z, u, L);
    default:
      ThrowFieldError("order", order, "Lie derivative order must be in [0, 4]");
  }
}

/// L⁰ … L^order by `method`.
template <SystemModel Model, typename T>
void LieDerivatives(const Model& model, const Eigen::Matrix<T, Model::kStateDim, 1>& z,
                    const Eigen::Matrix<T, Model::kInputDim, 1>& u, int order, LieMethod method,
                    LieMatrix<Model, T>* L) {
  if (order < 0 || order > kMaxLieOrder) {
    ThrowFieldError("order", order, "Lie derivative order must be in [0, 4]");
  }
  if constexpr (HasClosedFormLieDerivatives<Model>) {
    if (method != LieMethod::kGeneric) return model.LieDerivatives(z, u, order, L);
  } else if (method == LieMethod::kClosedForm) {
    throw Error("lie_method = closed_form: this model has no closed-form Lie derivatives");
  }
  // Taylor series of large (nested-jet) scalars would not fit on the stack.
  if constexpr (sizeof(Taylor<T, kMaxLieOrder>) * Model::kStateDim <= kMaxGenericStateBytes) {
    GenericLieDerivatives(model, z, u, order, L);
  } else {
    throw Error(
        "lie_method = generic: not available for nested derivatives (gradients) of this "
        "model; use its closed form (lie_method = auto)");
  }
}

}  // namespace oat
