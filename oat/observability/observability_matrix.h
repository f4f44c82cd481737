#pragma once

/// The observability matrix in tangent coordinates (paper eq. 17; docs/math.md §2):
///
///     O = [∂L⁰/∂z; ∂L¹/∂z; …; ∂L^r/∂z] · J_⊞,     m(r+1) × n_tangent,
///
/// row i·m + a holding ∂L^i_a. It is computed as ∂/∂δ of L(z ⊞ δ) at δ = 0 by forward-mode
/// automatic differentiation (a Jet per tangent direction), so J_⊞ is never formed.
/// `columns` selects tangent directions (all by default): the sub-block metrics need only
/// the selected ones, and cost scales with their number.
///
/// The scalar S of z and u may be double or a Jet carrying derivatives with respect to
/// trajectory parameters; O then carries the same derivatives (used for exact gradients of
/// the metrics).

#include <Eigen/Core>
#include <vector>

#include "oat/common/jet.h"
#include "oat/model/manifold.h"
#include "oat/observability/lie_derivatives.h"

namespace oat {

/// All tangent columns 0 … n − 1.
inline std::vector<int> AllColumns(int n) {
  std::vector<int> c(n);
  for (int i = 0; i < n; ++i) c[i] = i;
  return c;
}

template <SystemModel Model, typename S>
Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> ObservabilityMatrix(
    const Model& model, const Eigen::Matrix<S, Model::kStateDim, 1>& z,
    const Eigen::Matrix<S, Model::kInputDim, 1>& u, int order, const std::vector<int>& columns,
    LieMethod method = LieMethod::kAuto) {
  constexpr int kN = Model::kTangentDim;
  using J = Jet<S, kN>;
  const int n_cols = static_cast<int>(columns.size());
  if (n_cols < 1 || n_cols > kN) {
    ThrowFieldError("columns (count)", n_cols, "must select 1 … tangent dimension columns");
  }
  Eigen::Matrix<J, kN, 1> delta;
  for (int i = 0; i < kN; ++i) delta(i) = J(0.0);
  for (int c = 0; c < n_cols; ++c) {
    if (columns[c] < 0 || columns[c] >= kN) {
      ThrowFieldError("columns", columns[c], "tangent column out of range");
    }
    for (int d = 0; d < c; ++d) {
      if (columns[d] == columns[c]) ThrowFieldError("columns", columns[c], "selected twice");
    }
    delta(columns[c]) = J::Variable(S(0.0), c, n_cols);
  }
  Eigen::Matrix<J, Model::kStateDim, 1> zj;
  for (int i = 0; i < Model::kStateDim; ++i) zj(i) = J(z(i));
  zj = Plus<J, Model::kStateDim, kN>(Model::kBlocks, zj, delta);
  Eigen::Matrix<J, Model::kInputDim, 1> uj;
  for (int i = 0; i < Model::kInputDim; ++i) uj(i) = J(u(i));

  LieMatrix<Model, J> L;
  LieDerivatives(model, zj, uj, order, method, &L);
  constexpr int m = Model::kOutputDim;
  Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> O(m * (order + 1), n_cols);
  for (int i = 0; i <= order; ++i) {
    for (int a = 0; a < m; ++a) {
      // An output that does not depend on the selected directions is a constant jet.
      for (int c = 0; c < n_cols; ++c) O(i * m + a, c) = L(a, i).derivative(c);
    }
  }
  return O;
}

/// All columns, for double states.
template <SystemModel Model>
Eigen::MatrixXd ObservabilityMatrix(const Model& model, const StateVector<Model>& z,
                                    const InputVector<Model>& u, int order,
                                    LieMethod method = LieMethod::kAuto) {
  return ObservabilityMatrix<Model, double>(model, z, u, order, AllColumns(Model::kTangentDim),
                                            method);
}

}  // namespace oat
