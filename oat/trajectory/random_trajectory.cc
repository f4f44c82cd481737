#include "oat/trajectory/random_trajectory.h"

#include <cmath>
#include <random>

#include "oat/common/constants.h"

namespace oat {
namespace {

/// Uniform in [0, 1) from the top 53 bits, so the stream is the same on every platform
/// (std::uniform_real_distribution is implementation-defined).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

Eigen::Vector4d UniformBox(std::mt19937_64& rng, const Eigen::Vector4d& lo,
                           const Eigen::Vector4d& hi) {
  Eigen::Vector4d v;
  for (int i = 0; i < 4; ++i) v(i) = lo(i) + (hi(i) - lo(i)) * Uniform01(rng);
  return v;
}

}  // namespace

void RandomTrajectoryOptions::Validate() const {
  if (order < 2 || order > kMaxSplineOrder) {
    throw Error("order = " + std::to_string(order) + ": must be in [2, " +
                std::to_string(kMaxSplineOrder) + "]");
  }
  if (num_control_points < 2 * order) {
    throw Error("num_control_points = " + std::to_string(num_control_points) +
                ": must be at least 2 * order = " + std::to_string(2 * order) +
                " (k start and k end control points)");
  }
  if (!(std::isfinite(knot_spacing) && knot_spacing > 0.0)) {
    throw Error("knot_spacing = " + ToString(knot_spacing) + ": must be > 0");
  }
  if (!std::isfinite(t0)) throw Error("t0 = " + ToString(t0) + ": must be finite");
  for (int i = 0; i < 4; ++i) {
    const std::string axis = std::string("[") + FlatAxisName(i) + "]";
    if (!std::isfinite(start(i))) {
      throw Error("start" + axis + " = " + ToString(start(i)) + ": must be finite");
    }
    if (!(std::isfinite(end_min(i)) && std::isfinite(end_max(i)) && end_min(i) <= end_max(i))) {
      throw Error("end_min" + axis + " = " + ToString(end_min(i)) + ", end_max" + axis + " = " +
                  ToString(end_max(i)) + ": must be finite with end_min <= end_max");
    }
    if (!(std::isfinite(excursion(i)) && excursion(i) >= 0.0)) {
      throw Error("excursion" + axis + " = " + ToString(excursion(i)) + ": must be >= 0");
    }
  }
  if (!(shrink > 0.0 && shrink < 1.0)) {
    throw Error("shrink = " + ToString(shrink) + ": must be in (0, 1)");
  }
  if (max_attempts < 1 || max_attempts > kMaxRandomAttempts) {
    throw Error("max_attempts = " + std::to_string(max_attempts) + ": must be in [1, " +
                std::to_string(kMaxRandomAttempts) + "]");
  }
  try {
    limits.Validate();
  } catch (const Error& e) {
    throw Error(std::string("limits.") + e.what());
  }
  if (limits.a_max(kZ) >= kGravity) {
    throw Error("limits.a_max[z] = " + ToString(limits.a_max(kZ)) +
                ": must be below g = 9.81 m/s², or the vehicle could be asked "
                "to fall freely (zero thrust)");
  }
}

RandomTrajectory GenerateRandomTrajectory(const RandomTrajectoryOptions& options) {
  try {
    options.Validate();
  } catch (const Error& e) {
    throw Error(std::string("random trajectory: ") + e.what());
  }
  std::mt19937_64 rng(options.seed);
  const int n = options.num_control_points;
  const int k = options.order;
  // Free control points are k … n − k − 1; the smoothstep runs from the last start point
  // (index k − 1) to the first end point (index n − k).
  const int span = n - 2 * k + 1;
  const auto make = [&](const Eigen::Vector4d& end, const Eigen::Matrix4Xd& noise, double scale) {
    Eigen::Matrix4Xd c(4, n);
    for (int i = 0; i < n; ++i) {
      if (i < k) {
        c.col(i) = options.start;
      } else if (i >= n - k) {
        c.col(i) = end;
      } else {
        const double s = static_cast<double>(i - (k - 1)) / span;
        const double blend = s * s * (3.0 - 2.0 * s);
        c.col(i) = options.start + blend * (end - options.start) +
                   scale * options.excursion.cwiseProduct(noise.col(i - k));
      }
    }
    return FlatTrajectory<double>(k, options.t0, options.knot_spacing, c);
  };
  const auto feasible = [&](const FlatTrajectory<double>& trajectory, const Eigen::Vector4d& end) {
    return CheckMotionConstraints(trajectory, options.limits, options.start, end).Satisfied();
  };

  const int num_free = n - 2 * k;
  for (int end_attempt = 0; end_attempt < options.max_attempts; ++end_attempt) {
    const Eigen::Vector4d end = UniformBox(rng, options.end_min, options.end_max);
    if (!feasible(make(end, Eigen::Matrix4Xd::Zero(4, num_free), 0.0), end)) continue;
    double scale = 1.0;
    for (int draw = 1; draw <= options.max_attempts; ++draw, scale *= options.shrink) {
      Eigen::Matrix4Xd noise(4, num_free);
      for (int i = 0; i < noise.size(); ++i) noise.data()[i] = 2.0 * Uniform01(rng) - 1.0;
      FlatTrajectory<double> trajectory = make(end, noise, scale);
      if (feasible(trajectory, end)) {
        return {std::move(trajectory), options.start, end, draw, scale};
      }
    }
    // Unreachable in practice (the perturbation shrinks towards the feasible base path),
    // but keep the base path rather than fail.
    return {make(end, Eigen::Matrix4Xd::Zero(4, num_free), 0.0), options.start, end,
            options.max_attempts, 0.0};
  }
  throw Error(
      "random trajectory: no end in the box end_min = " + ToString(options.end_min.transpose()) +
      ", end_max = " + ToString(options.end_max.transpose()) +
      " is reachable from start = " + ToString(options.start.transpose()) +
      " within limits.v_max = " + ToString(options.limits.v_max.transpose()) +
      " and limits.a_max = " + ToString(options.limits.a_max.transpose()) + " using " +
      std::to_string(n) + " control points " + ToString(options.knot_spacing) +
      " s apart; raise the limits, add control points or shrink the box");
}

}  // namespace oat
