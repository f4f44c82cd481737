#pragma once

/// Lie derivatives and the observability matrix of the paper's visual-inertial model
/// (oat/model/visual_inertial_model.h) for double states, compiled once, in the library.
///
/// These are the costliest templates OAT has to compile: ObservabilityMatrix carries a Jet
/// per tangent direction through the Taylor-mode Lie derivatives of every order 0 … 4.
/// Including this header instead of instantiating them again saves 10–20 s of compile time
/// in each translation unit that uses them (docs/building.md); the results are the same.

#include <Eigen/Core>
#include <vector>

#include "oat/model/visual_inertial_model.h"
#include "oat/observability/lie_derivatives.h"
#include "oat/observability/observability_matrix.h"

namespace oat {

extern template void LieDerivatives<VisualInertialModel, double>(
    const VisualInertialModel& model, const Eigen::Matrix<double, 23, 1>& z,
    const Eigen::Matrix<double, 6, 1>& u, int order, LieMethod method,
    LieMatrix<VisualInertialModel, double>* L);

extern template Eigen::MatrixXd ObservabilityMatrix<VisualInertialModel, double>(
    const VisualInertialModel& model, const Eigen::Matrix<double, 23, 1>& z,
    const Eigen::Matrix<double, 6, 1>& u, int order, const std::vector<int>& columns,
    LieMethod method);

}  // namespace oat
