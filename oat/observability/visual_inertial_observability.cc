#include "oat/observability/visual_inertial_observability.h"

namespace oat {

template void LieDerivatives<VisualInertialModel, double>(
    const VisualInertialModel& model, const Eigen::Matrix<double, 23, 1>& z,
    const Eigen::Matrix<double, 6, 1>& u, int order, LieMethod method,
    LieMatrix<VisualInertialModel, double>* L);

template Eigen::MatrixXd ObservabilityMatrix<VisualInertialModel, double>(
    const VisualInertialModel& model, const Eigen::Matrix<double, 23, 1>& z,
    const Eigen::Matrix<double, 6, 1>& u, int order, const std::vector<int>& columns,
    LieMethod method);

}  // namespace oat
