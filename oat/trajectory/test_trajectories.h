#pragma once

// Trajectories shared by the trajectory tests.

#include <random>

#include "oat/trajectory/flat_trajectory.h"

namespace oat::testing {

/// A smooth, aggressive trajectory: tilted up to ~35°, yawing, of the given order.
inline FlatTrajectory<double> WigglyTrajectory(int order = 5, unsigned seed = 11) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const int n = 15;
  Eigen::Matrix4Xd c(4, n);
  for (int i = 0; i < n; ++i) {
    c.col(i) << 0.4 * uniform(rng), 0.4 * uniform(rng), 2.0 + 0.2 * uniform(rng),
        0.3 * i + 0.3 * uniform(rng);
  }
  return FlatTrajectory<double>(order, 0.25, 0.5, c);
}

}  // namespace oat::testing
