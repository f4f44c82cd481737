#pragma once

/// Random feasible trajectories (the paper's §VI-A): a fixed start, an end drawn uniformly
/// in a box, and randomly perturbed free control points, satisfying the motion constraints
/// of motion_constraints.h. Deterministic given the seed.
///
/// Construction: the first k control points sit at y_start and the last k at y_end (so the
/// vehicle starts and ends at rest, and the ε boxes hold with margin); the free control
/// points in between follow a smoothstep from start to end plus a uniform perturbation of
/// half-width `excursion`. A draw that violates v_max or a_max is redrawn with the
/// perturbation scaled by `shrink` (at most max_attempts draws); if even the unperturbed
/// path is infeasible, the end is redrawn, and after max_attempts ends the generator fails
/// with an Error naming the limits.

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "oat/trajectory/flat_trajectory.h"
#include "oat/trajectory/motion_constraints.h"

namespace oat {

/// Upper bound on RandomTrajectoryOptions::max_attempts, so that an unreachable end box
/// fails in milliseconds rather than appearing to hang.
inline constexpr int kMaxRandomAttempts = 10000;

struct RandomTrajectoryOptions {
  /// Seed of the only random stream used.
  std::uint64_t seed = 0;
  /// Spline order k (degree k − 1); 5 as in the paper's basalt splines.
  int order = 5;
  /// Number of control points (the paper's fifteen "knots").
  int num_control_points = 15;
  /// Time between control points [s] (the paper's 0.5 s).
  double knot_spacing = 0.5;
  /// Start time [s].
  double t0 = 0.0;
  /// The fixed start (x, y, z [m], yaw [rad]).
  Eigen::Vector4d start{0.0, 0.0, 2.0, 0.0};
  /// Corners of the box the end is drawn from.
  Eigen::Vector4d end_min{-3.0, -3.0, 1.0, -1.5};
  Eigen::Vector4d end_max{3.0, 3.0, 3.0, 1.5};
  /// Half-width of the uniform perturbation of each free control point.
  Eigen::Vector4d excursion{1.0, 1.0, 0.5, 0.5};
  /// Factor applied to the perturbation after each infeasible draw.
  double shrink = 0.85;
  /// Draws per end (and ends) before giving up; at most kMaxRandomAttempts.
  int max_attempts = 100;
  /// v_max, a_max and ε.
  MotionLimits limits;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("seed", &seed);
    a->Visit("order", &order);
    a->Visit("num_control_points", &num_control_points);
    a->Visit("knot_spacing", &knot_spacing);
    a->Visit("t0", &t0);
    a->Visit("start", &start);
    a->Visit("end_min", &end_min);
    a->Visit("end_max", &end_max);
    a->Visit("excursion", &excursion);
    a->Visit("shrink", &shrink);
    a->Visit("max_attempts", &max_attempts);
    a->Visit("limits", &limits);
  }
  /// Throws Error naming the first invalid field.
  void Validate() const;
};

struct RandomTrajectory {
  FlatTrajectory<double> trajectory;
  Eigen::Vector4d start;
  Eigen::Vector4d end;
  int draws = 0;               ///< perturbation draws used
  double excursion_scale = 1;  ///< scale of the perturbation that was accepted
};

/// Throws Error if the options are invalid or no feasible trajectory is found.
RandomTrajectory GenerateRandomTrajectory(const RandomTrajectoryOptions& options);

}  // namespace oat
