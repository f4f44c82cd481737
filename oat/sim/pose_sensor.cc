#include "oat/sim/pose_sensor.h"

#include "oat/common/error.h"
#include "oat/common/so3.h"

namespace oat::sim {
PoseSensorSimulator::PoseSensorSimulator(const sensor::Calibration& calibration, std::uint64_t seed)
    : T_IC_(Validated(calibration).T_IC_true),
      position_std_(calibration.pose_position_noise),
      orientation_std_(calibration.pose_orientation_noise),
      position_rng_(DeriveSeed(seed, "pose/position")),
      orientation_rng_(DeriveSeed(seed, "pose/orientation")) {}

sensor::PoseMeasurement PoseSensorSimulator::Measure(double t, const Eigen::Vector3d& p_WI,
                                                     const Eigen::Quaterniond& q_WI) {
  const sensor::RigidTransform T_WC = sensor::RigidTransform{p_WI, q_WI.normalized()} * T_IC_;
  const Eigen::Vector3d n_p = position_rng_.Gaussian<3>();
  const Eigen::Vector3d n_theta = orientation_rng_.Gaussian<3>();
  sensor::PoseMeasurement measurement;
  measurement.t = t;
  measurement.p_WC = T_WC.p + position_std_ * n_p;
  measurement.q_WC = (T_WC.q * QuaternionExp<double>(orientation_std_ * n_theta)).normalized();
  return measurement;
}

}  // namespace oat::sim
