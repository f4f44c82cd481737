#include "oat/trajectory/motion_constraints.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace oat {
namespace {
constexpr double kInfinityGuard = std::numeric_limits<double>::infinity();
}  // namespace

const char* FlatAxisName(int axis) {
  static const char* const kNames[] = {"x", "y", "z", "yaw"};
  return (axis >= 0 && axis < 4) ? kNames[axis] : "?";
}

void MotionLimits::Validate() const {
  const auto check = [&](const Eigen::Vector4d& v, const char* name, bool allow_zero) {
    for (int i = 0; i < 4; ++i) {
      if (!std::isfinite(v(i)) || v(i) < 0.0 || (!allow_zero && v(i) == 0.0)) {
        std::string field(name);
        field += '[';
        field += FlatAxisName(i);
        field += ']';
        ThrowFieldError(field, v(i),
                        allow_zero ? "must be finite and >= 0" : "must be finite and > 0");
      }
    }
  };
  check(v_max, "v_max", false);
  check(a_max, "a_max", false);
  check(epsilon, "epsilon", true);
}

double ConstraintReport::max_violation() const {
  return std::max({velocity, acceleration, start, end});
}

ConstraintReport CheckMotionConstraints(const FlatTrajectory<double>& trajectory,
                                        const MotionLimits& limits, const Eigen::Vector4d& y_start,
                                        const Eigen::Vector4d& y_end) {
  ConstraintReport report;
  report.velocity = report.acceleration = report.start = report.end = -kInfinityGuard;
  double worst = -kInfinityGuard;
  // The label is built only when a constraint becomes the worst one.
  const auto consider = [&](double violation, double* family, const char* what, int axis,
                            int index) {
    *family = std::max(*family, violation);
    if (violation > worst) {
      worst = violation;
      report.worst = std::string(what) + "[" + FlatAxisName(axis) + "] at control point " +
                     std::to_string(index);
    }
  };
  const auto& c = trajectory.control_points();
  const int n = trajectory.num_control_points();
  const int k = trajectory.order();
  const double dt = trajectory.knot_spacing();
  for (int axis = 0; axis < 4; ++axis) {
    for (int i = 1; i < n; ++i) {
      const double v = std::abs(c(axis, i) - c(axis, i - 1)) / dt;
      consider(v - limits.v_max(axis), &report.velocity, "velocity", axis, i);
    }
    for (int i = 2; i < n; ++i) {
      const double a = std::abs(c(axis, i) - 2.0 * c(axis, i - 1) + c(axis, i - 2)) / (dt * dt);
      consider(a - limits.a_max(axis), &report.acceleration, "acceleration", axis, i);
    }
    for (int j = 0; j < std::min(k, n); ++j) {
      consider(std::abs(c(axis, j) - y_start(axis)) - limits.epsilon(axis), &report.start, "start",
               axis, j);
      const int e = n - 1 - j;
      consider(std::abs(c(axis, e) - y_end(axis)) - limits.epsilon(axis), &report.end, "end", axis,
               e);
    }
  }
  return report;
}

}  // namespace oat
