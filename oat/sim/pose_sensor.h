#pragma once

/// A simulated pose sensor (docs/math.md §9.5): the paper's measurement model h of
/// docs/math.md §1, the left camera's pose in W, with Gaussian noise,
///
///     p_WC = p_WI + R_WI p_IC + σ_p n_p,
///     q_WC = (q_WI ⊗ q_IC) ⊗ Exp(σ_θ n_θ),       n_p, n_θ ~ N(0, I₃),
///
/// the orientation noise a right (local, camera-frame) perturbation as everywhere in OAT
/// (docs/architecture.md §3). T_IC = (p_IC, q_IC) is the calibration's true extrinsic
/// T_IC_true; σ_p and σ_θ are its pose_position_noise [m] and pose_orientation_noise [rad]
/// per axis. Positions and
/// orientations draw from separate streams, DeriveSeed(seed, "pose/position") and
/// "pose/orientation". With zero noise the measurement is T_WI · T_IC exactly.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "oat/common/random.h"
#include "oat/sensor/calibration.h"
#include "oat/sensor/measurements.h"

namespace oat::sim {

class PoseSensorSimulator {
 public:
  /// Throws Error naming the field if `calibration` is invalid (Calibration::Validate).
  PoseSensorSimulator(const sensor::Calibration& calibration, std::uint64_t seed);

  /// The measurement at time t of the vehicle at (p_WI, q_WI); q_WI is normalised first.
  sensor::PoseMeasurement Measure(double t, const Eigen::Vector3d& p_WI,
                                  const Eigen::Quaterniond& q_WI);

 private:
  sensor::RigidTransform T_IC_;
  double position_std_;
  double orientation_std_;
  Random position_rng_;
  Random orientation_rng_;
};

}  // namespace oat::sim
