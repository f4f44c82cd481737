#include "oat/trajectory/acceleration_cost.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace oat {
namespace {

/// K, the number of knot intervals.
int NumKnotIntervals(const FlatTrajectory<double>& trajectory) {
  return static_cast<int>(std::lround(trajectory.duration() / trajectory.knot_spacing()));
}

/// t_i, clamped to the end against rounding.
double KnotTime(const FlatTrajectory<double>& trajectory, int i) {
  return std::min(trajectory.t0() + i * trajectory.knot_spacing(), trajectory.t_end());
}

}  // namespace

double KnotAccelerationCost(const FlatTrajectory<double>& trajectory) {
  const double dt = trajectory.knot_spacing();
  const int knots = NumKnotIntervals(trajectory);
  std::vector<Eigen::Vector3d> p(static_cast<size_t>(knots) + 1);
  for (int i = 0; i <= knots; ++i) {
    p[static_cast<size_t>(i)] = trajectory.spline().Evaluate(KnotTime(trajectory, i)).head<3>();
  }
  double cost = 0.0;
  for (size_t i = 1; i + 1 < p.size(); ++i) {
    cost += ((p[i + 1] - 2.0 * p[i] + p[i - 1]) / (dt * dt)).squaredNorm();
  }
  return cost;
}

Eigen::MatrixXd KnotAccelerationMatrix(const FlatTrajectory<double>& layout) {
  const double dt = layout.knot_spacing();
  const int knots = NumKnotIntervals(layout);
  const int n = layout.num_control_points();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(3 * std::max(knots - 1, 0), 4 * n);
  for (int i = 1; i < knots; ++i) {
    // a_i = Σ_s w_s p(t_{i+s}), s = −1, 0, 1, with w = (1, −2, 1) / Δt².
    for (int s = -1; s <= 1; ++s) {
      const double w = (s == 0 ? -2.0 : 1.0) / (dt * dt);
      const BasisWeights b = layout.spline().Weights(KnotTime(layout, i + s));
      for (int j = 0; j < b.weights.size(); ++j) {
        for (int axis = 0; axis < 3; ++axis) {
          D(3 * (i - 1) + axis, 4 * (b.first + j) + axis) += w * b.weights(j);
        }
      }
    }
  }
  return D;
}

double KnotAccelerationEnvelope(const FlatTrajectory<double>& layout, const MotionLimits& limits) {
  return std::max(NumKnotIntervals(layout) - 1, 0) * limits.a_max.head<3>().squaredNorm();
}

}  // namespace oat
