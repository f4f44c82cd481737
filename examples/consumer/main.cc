// Generates a random trajectory with an installed OAT and prints its hover thrust.
#include <cstdio>

#include "oat/trajectory/random_trajectory.h"

int main() {
  const oat::RandomTrajectory r = oat::GenerateRandomTrajectory(oat::RandomTrajectoryOptions{});
  const oat::FlatState<double> x = r.trajectory.StateAt(r.trajectory.t0());
  std::printf("installed OAT works: thrust at start %.2f m/s^2 over %.1f s\n", x.thrust,
              r.trajectory.duration());
  return x.thrust > 9.8 && x.thrust < 9.82 ? 0 : 1;
}
