#include "oat/sensor/calibration.h"

#include <cmath>

#include "oat/common/error.h"

namespace oat::sensor {

void CheckUnitQuaternion(const std::string& field, const Eigen::Quaterniond& q) {
  std::string message = field;
  message.append(" = (");
  for (int i = 0; i < 4; ++i) {
    message.append(ToString(q.coeffs()[i]));
    message.append(i < 3 ? " " : ") (x y z w)");
  }
  if (!q.coeffs().allFinite()) throw Error(message.append(": must be finite numbers"));
  // The norm without overflow: 1e300 squared is infinite.
  const double scale = q.coeffs().cwiseAbs().maxCoeff();
  const double norm = scale > 0.0 ? scale * (q.coeffs() / scale).norm() : 0.0;
  if (!(std::abs(norm - 1.0) <= kUnitQuaternionTolerance)) {
    message.append(" has norm ");
    message.append(ToString(norm));
    throw Error(message.append(": must be a unit quaternion (within 1e-6)"));
  }
}

RigidTransform DefaultExtrinsics() {
  return {Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5)};
}

void RigidTransform::Validate() const {
  for (int i = 0; i < 3; ++i) CheckFinite("p_IC[" + std::to_string(i) + "]", p[i]);
  CheckUnitQuaternion("q_IC", q);
}

void Calibration::Validate() const {
  ValidateFields(*this);
  CheckPositive("camera.fx", camera.fx);
  CheckPositive("camera.fy", camera.fy);
  // A stereo rig without a baseline sees no depth: every feature is refused by the
  // triangulation, silently (docs/file_formats.md).
  if (mode == SensorMode::kStereo && !(baseline > 0.0)) {
    ThrowFieldError("camera.baseline", baseline, "must be > 0 for a stereo rig");
  }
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
