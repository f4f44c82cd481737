#include "oat/sensor/calibration.h"

#include <cmath>

#include "oat/common/error.h"

namespace oat::sensor {

namespace {

void CheckUnitQuaternion(const std::string& field, const Eigen::Quaterniond& q) {
  for (int i = 0; i < 4; ++i) CheckFinite(field, q.coeffs()[i]);
  if (std::abs(q.norm() - 1.0) > 1e-6) {
    ThrowFieldError(field + " norm", q.norm(), "must be a unit quaternion (within 1e-6)");
  }
}

}  // namespace

void RigidTransform::Validate() const {
  for (int i = 0; i < 3; ++i) CheckFinite("p_IC[" + std::to_string(i) + "]", p[i]);
  CheckUnitQuaternion("q_IC", q);
}

void Calibration::Validate() const {
  ValidateFields(*this);
  CheckPositive("camera.fx", camera.fx);
  CheckPositive("camera.fy", camera.fy);
}

Eigen::Matrix<double, 21, 1> PriorStdDevs::WithExtrinsics(double sigma_p_IC,
                                                          double sigma_q_IC) const {
  Eigen::Matrix<double, 21, 1> sigma;
  sigma << Eigen::Vector3d::Constant(position), Eigen::Vector3d::Constant(orientation),
      Eigen::Vector3d::Constant(velocity), Eigen::Vector3d::Constant(gyro_bias),
      Eigen::Vector3d::Constant(accel_bias), Eigen::Vector3d::Constant(sigma_p_IC),
      Eigen::Vector3d::Constant(sigma_q_IC);
  return sigma;
}

}  // namespace oat::sensor
