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

#include "oat/common/random.h"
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

/// Cost-matched random trajectories: the study's control "is it the metric, or just the
/// motion?" (docs/experiment.md). A draw is uniform over the feasible trajectories of a
/// given knot acceleration cost,
///
///     S = { x ∈ motion polytope (start, end, limits) : (1 − τ) J* ≤ J_knot(x) ≤ (1 + τ) J* },
///
/// by hit-and-run (Smith 1984): from x, a random direction d, then a point uniform on the
/// chord {x + t d} ∩ S, which is an interval of the linear constraints cut by the quadratic
/// shell into at most two pieces. The polytope is long in smooth directions and thin in
/// rough ones (the acceleration rows) and in the ε boxes, so directions are d = F z, z
/// standard normal, with F Fᵀ = M⁻¹ and M = Σ_r a_r a_rᵀ / w_r² over every row and bound of
/// width w_r: hit-and-run in the coordinates where the polytope is round (any fixed F keeps
/// the target uniform). This cuts the chain's autocorrelation time in the control points
/// from about 12 000 steps to about 1 700 (docs/experiment.md). The chain starts at `from`:
/// if its cost is outside the shell it first climbs (or descends) by hit-and-run within
/// {J_knot ≥ J(x)} (or ≤) until it enters, then takes `burn_in` steps inside S. The
/// experiment starts it at the planner's own trajectory when it matches a planner's cost
/// (already in S), and at the trial's random trajectory when it matches a multiple of its
/// cost; the climb is slow near the largest cost the limits allow.
/// The random generator's trajectories sit at a small fraction of the motion envelope; this
/// one reaches any cost the limits allow.
struct CostMatchedOptions {
  /// J* [m²/s⁴]; set by the caller (the experiment: a planner's cost on the same trial).
  double target_cost = 0.0;
  /// τ: the accepted relative deviation from J*.
  double tolerance = 0.1;
  /// Hit-and-run steps inside S after it is reached.
  int burn_in = 20000;
  /// Steps allowed to reach S from the start before giving up.
  int max_approach_steps = 200000;
  /// Seed of the chain's random stream; set by the caller.
  std::uint64_t seed = 0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("tolerance", &tolerance);
    a->Visit("burn_in", &burn_in);
    a->Visit("max_approach_steps", &max_approach_steps);
  }
  /// Throws Error naming the first invalid field.
  void Validate() const;
};

struct CostMatchedTrajectory {
  FlatTrajectory<double> trajectory;
  double cost = 0.0;       ///< its J_knot [m²/s⁴]
  int approach_steps = 0;  ///< steps taken to reach S
};

/// A draw from S for the layout of `from`, which must satisfy `limits` between `y_start`
/// and `y_end` (the centres of the ε boxes, as in CheckMotionConstraints) to 1e-6, a
/// planner's tolerance. A plan sits on many of its constraints at once, where almost every
/// chord is a single point, so the chain starts a little inside, at (1 − λ) from + λ
/// interior for the smallest λ of 10⁻³, 10⁻², 0.05, 0.2, 0.5 that is strictly feasible; `interior`
/// (the trial's random trajectory) must be strictly inside the limits. Throws Error if there is no
/// such λ, or if S is not reached within max_approach_steps (the target is then beyond what the
/// limits allow, or nearly so).
CostMatchedTrajectory SampleCostMatchedTrajectory(const FlatTrajectory<double>& from,
                                                  const FlatTrajectory<double>& interior,
                                                  const Eigen::Vector4d& y_start,
                                                  const Eigen::Vector4d& y_end,
                                                  const MotionLimits& limits,
                                                  const CostMatchedOptions& options);

namespace internal {

/// The hit-and-run chain of SampleCostMatchedTrajectory over {x ∈ polytope :
/// L ≤ ‖D x‖² ≤ U}, exposed for tests on shapes of known area.
class ShellHitAndRun {
 public:
  /// `x` must lie in the polytope; directions are d = F z, z standard normal (F: n × n; a
  /// zero row keeps a coordinate fixed).
  ShellHitAndRun(const MotionPolytope& polytope, Eigen::MatrixXd D, Eigen::MatrixXd F,
                 Eigen::VectorXd x, std::uint64_t seed);
  /// One step within L ≤ ‖D x‖² ≤ U (the current x must satisfy them).
  void Step(double lower, double upper);
  const Eigen::VectorXd& x() const { return x_; }
  double cost() const { return Dx_.squaredNorm(); }

 private:
  void Refresh();
  const MotionPolytope& polytope_;
  Eigen::MatrixXd D_, F_;
  Eigen::VectorXd x_, Ax_, Dx_, z_, d_, Ad_, Dd_;
  Random rng_;
  int steps_since_refresh_ = 0;
};

/// F of the header comment: F Fᵀ = M⁻¹ over the coordinates of non-zero width (the rows of
/// the others are zero).
Eigen::MatrixXd PolytopeDirectionFactor(const MotionPolytope& polytope);

}  // namespace internal

}  // namespace oat
