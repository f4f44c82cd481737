#pragma once

/// Sampling a flat-output trajectory to tables of (t, state, ideal IMU input), and writing
/// them as CSV or as TUM pose files. Column layouts are documented in docs/file_formats.md.

#include <string>
#include <vector>

#include "oat/trajectory/flat_trajectory.h"

namespace oat {

struct TrajectorySample {
  double t = 0.0;
  FlatState<double> state;
};

/// Samples at t0 + i / rate_hz for i = 0, 1, … while within [t0, t_end] (the end itself is
/// included when it falls on the grid). Quaternion signs are kept continuous from sample to
/// sample (q and −q are the same rotation). Throws Error for a non-positive or non-finite
/// rate, or if the flatness map fails along the way.
std::vector<TrajectorySample> SampleTrajectory(const FlatTrajectory<double>& trajectory,
                                               double rate_hz);

/// Samples at the given times, each in [t0, t_end] (Error naming "times[i]" otherwise; at
/// most limits::kMaxTrajectorySamples of them), in the given order; quaternion signs are kept
/// continuous from one sample to the next, as in SampleTrajectory.
std::vector<TrajectorySample> SampleTrajectoryAt(const FlatTrajectory<double>& trajectory,
                                                 const std::vector<double>& times);

/// CSV with a header row: t, p_WI, q_WI (x y z w), v_W, a_W, omega_I, alpha_I, a_m, thrust.
std::string SamplesToCsv(const std::vector<TrajectorySample>& samples);

/// TUM trajectory format: "# t px py pz qx qy qz qw" then one space-separated line a pose.
std::string SamplesToTum(const std::vector<TrajectorySample>& samples);

}  // namespace oat
