#pragma once

// The starting points shared by the planning tests.

#include <cstdint>

#include "oat/sensor/calibration.h"
#include "oat/trajectory/random_trajectory.h"

namespace oat::testing {

/// The default random trajectory of `seed`.
inline FlatTrajectory<double> Initial(std::uint64_t seed = 2) {
  RandomTrajectoryOptions o;
  o.seed = seed;
  return GenerateRandomTrajectory(o).trajectory;
}

/// The default rig with the paper's nominal extrinsics.
inline sensor::Calibration Rig() {
  sensor::Calibration rig;
  rig.T_IC_initial.p = Eigen::Vector3d(0.1, 0.0, 0.0);
  rig.T_IC_initial.q = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5);
  return rig;
}

}  // namespace oat::testing
