#include "oat/sensor/calibration.h"

#include <cmath>

#include "oat/common/error.h"

namespace oat::sensor {

std::string SensorModeName(SensorMode mode) {
  return mode == SensorMode::kStereo ? "stereo" : "pose";
}

SensorMode ParseSensorMode(const std::string& text, const std::string& field) {
  if (text == "stereo") return SensorMode::kStereo;
  if (text == "pose") return SensorMode::kPose;
  throw Error(field + " = '" + text + "': expected 'stereo' or 'pose'");
}

namespace {

void CheckUnitQuaternion(const std::string& field, const Eigen::Quaterniond& q) {
  for (int i = 0; i < 4; ++i) CheckFinite(field, q.coeffs()[i]);
  if (std::abs(q.norm() - 1.0) > 1e-6) {
    ThrowFieldError(field + " norm", q.norm(), "must be a unit quaternion (within 1e-6)");
  }
}

void CheckTransform(const std::string& field, const RigidTransform& T) {
  for (int i = 0; i < 3; ++i) CheckFinite(field + ".p", T.p[i]);
  CheckUnitQuaternion(field + ".q", T.q);
}

}  // namespace

void Calibration::Validate() const {
  CheckPositive("imu.rate", imu_rate);
  CheckNonNegative("imu.gyro_noise_density", imu_noise.gyro_noise_density);
  CheckNonNegative("imu.gyro_random_walk", imu_noise.gyro_random_walk);
  CheckNonNegative("imu.accel_noise_density", imu_noise.accel_noise_density);
  CheckNonNegative("imu.accel_random_walk", imu_noise.accel_random_walk);
  CheckPositive("camera.rate", camera_rate);
  if (camera.width <= 0) ThrowFieldError("camera.width", camera.width, "must be > 0");
  if (camera.height <= 0) ThrowFieldError("camera.height", camera.height, "must be > 0");
  CheckPositive("camera.fx", camera.fx);
  CheckPositive("camera.fy", camera.fy);
  CheckFinite("camera.cx", camera.cx);
  CheckFinite("camera.cy", camera.cy);
  CheckNonNegative("camera.baseline", baseline);
  CheckNonNegative("camera.pixel_noise", pixel_noise);
  CheckNonNegative("pose_sensor.position_noise", pose_position_noise);
  CheckNonNegative("pose_sensor.orientation_noise", pose_orientation_noise);
  CheckTransform("extrinsics.true", T_IC_true);
  CheckTransform("extrinsics.initial", T_IC_initial);
  CheckNonNegative("extrinsics.prior_std_p_IC", prior_std_p_IC);
  CheckNonNegative("extrinsics.prior_std_q_IC", prior_std_q_IC);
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

void PriorStdDevs::Validate(const std::string& prefix) const {
  CheckPositive(prefix + ".position", position);
  CheckPositive(prefix + ".orientation", orientation);
  CheckPositive(prefix + ".velocity", velocity);
  CheckPositive(prefix + ".gyro_bias", gyro_bias);
  CheckPositive(prefix + ".accel_bias", accel_bias);
}

}  // namespace oat::sensor
