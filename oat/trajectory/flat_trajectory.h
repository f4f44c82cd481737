#pragma once

/// A flat-output trajectory: a uniform B-spline in R^4 over y = (x, y, z, ψ) with its start
/// time and knot spacing (docs/math.md §7; the paper's §V-C), and the state and IMU input
/// implied by it through the quadrotor flatness map. Templated on the scalar of the control
/// points so that gradients with respect to them can be taken by automatic differentiation.

#include <utility>

#include "oat/spline/uniform_bspline.h"
#include "oat/trajectory/flatness.h"

namespace oat {

/// Index of each flat output in a control point.
enum FlatAxis : int { kX = 0, kY = 1, kZ = 2, kYaw = 3 };

template <typename T>
class FlatTrajectory {
 public:
  using Spline = UniformBSpline<T, 4>;
  using ControlPoints = typename Spline::ControlPoints;

  explicit FlatTrajectory(Spline spline) : spline_(std::move(spline)) {}
  FlatTrajectory(int order, double t0, double knot_spacing, ControlPoints control_points)
      : spline_(order, t0, knot_spacing, std::move(control_points)) {}

  const Spline& spline() const { return spline_; }
  int order() const { return spline_.order(); }
  double t0() const { return spline_.t0(); }
  double t_end() const { return spline_.t_end(); }
  double duration() const { return spline_.duration(); }
  double knot_spacing() const { return spline_.dt(); }
  int num_control_points() const { return spline_.num_control_points(); }
  const ControlPoints& control_points() const { return spline_.control_points(); }

  /// Flat outputs and derivatives up to snap at t (Error outside [t0, t_end]).
  FlatOutputDerivatives<T> FlatOutputsAt(double t) const {
    const Eigen::Matrix<T, 4, Eigen::Dynamic> d = spline_.EvaluateUpTo(t, 4);
    FlatOutputDerivatives<T> y;
    y.t = t;
    y.p = d.col(0).template head<3>();
    y.v = d.col(1).template head<3>();
    y.a = d.col(2).template head<3>();
    y.j = d.col(3).template head<3>();
    y.s = d.col(4).template head<3>();
    y.yaw = d(kYaw, 0);
    y.yaw_rate = d(kYaw, 1);
    y.yaw_acceleration = d(kYaw, 2);
    return y;
  }

  /// State and ideal IMU input at t (Error outside the range, in free fall, or when the
  /// heading is along the thrust axis).
  FlatState<T> StateAt(double t) const { return FlatnessMap(FlatOutputsAt(t)); }

 private:
  Spline spline_;
};

}  // namespace oat
