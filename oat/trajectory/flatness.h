#pragma once

/// Quadrotor differential flatness (Mellinger & Kumar, ICRA 2011; docs/math.md §7), z-up,
/// templated on the scalar so that automatic differentiation passes through.
///
/// From the flat outputs y = (x, y, z, ψ) and their derivatives:
///
///     t = ÿ_xyz − g_W,  c = ‖t‖,  z_B = t / c,  x_C = (cos ψ, sin ψ, 0),
///     y_B = z_B × x_C / ‖z_B × x_C‖,  x_B = y_B × z_B,  R_WI = [x_B y_B z_B],
///     h_ω = ż_B = (j − (z_B·j) z_B) / c,  ω_x = −h_ω·y_B,  ω_y = h_ω·x_B,
///     ω_z = (ω_x (z_B·x_C) + ψ̇ (y_B·y_C)) / (x_B·x_C),   y_C = (−sin ψ, cos ψ, 0),
///     a_m = R_WIᵀ (ÿ_xyz − g_W) = (0, 0, c).
///
/// ω_z is the exact yaw rate of this construction, obtained by differentiating y_B·x_C = 0.
/// Mellinger's ψ̇ (z_W·z_B) (quoted in docs/math.md §7) is exact only when the body is level
/// or the tilt is about x_C; tilted towards the heading with the thrust direction fixed it is
/// off by a factor cos²θ, which breaks
/// dR_WI/dt = R_WI [ω]× (see docs/decisions.md). The angular acceleration α = dω/dt is the
/// analytic time derivative of the same expressions and needs the snap.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "oat/common/constants.h"
#include "oat/common/error.h"
#include "oat/common/scalar.h"

namespace oat {

/// Collective thrust per unit mass below which the attitude is undefined (free fall) [m/s²].
inline constexpr double kMinThrustAcceleration = 1e-6;
/// ‖z_B × x_C‖ below which the yaw is undefined (thrust axis along the heading).
inline constexpr double kMinHeadingSine = 1e-6;

/// Flat outputs and their time derivatives at one time.
template <typename T>
struct FlatOutputDerivatives {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  double t = 0.0;         ///< time, for error messages only
  Vec3 p = Vec3::Zero();  ///< position p_WI [m]
  Vec3 v = Vec3::Zero();  ///< velocity [m/s]
  Vec3 a = Vec3::Zero();  ///< acceleration [m/s²]
  Vec3 j = Vec3::Zero();  ///< jerk [m/s³]
  Vec3 s = Vec3::Zero();  ///< snap [m/s⁴]
  T yaw = T(0), yaw_rate = T(0), yaw_acceleration = T(0);
};

/// The full state and IMU input of the vehicle implied by the flat outputs.
template <typename T>
struct FlatState {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  Vec3 p_WI, v_W, a_W, j_W;
  Eigen::Matrix<T, 3, 3> R_WI;
  Eigen::Quaternion<T> q_WI;
  Vec3 omega_I;  ///< body angular velocity in I [rad/s]; the ideal gyroscope reading
  Vec3 alpha_I;  ///< body angular acceleration dω_I/dt [rad/s²]
  Vec3 a_m;      ///< specific force in I, R_WIᵀ (a_W − g_W) [m/s²]; the ideal accelerometer
  T thrust;      ///< collective thrust per unit mass c = ‖a_W − g_W‖ [m/s²]
};

/// Whether FlatnessMap also computes the angular acceleration (it needs the snap and is
/// the costliest part; the observability models need only attitude and rates).
enum class AngularAcceleration { kCompute, kSkip };

/// The flatness map of the header comment. Throws Error in free fall (c below
/// kMinThrustAcceleration) and when the thrust axis is along the heading x_C. With
/// AngularAcceleration::kSkip, alpha_I is left zero.
template <typename T>
FlatState<T> FlatnessMap(const FlatOutputDerivatives<T>& y,
                         AngularAcceleration angular_acceleration = AngularAcceleration::kCompute) {
  using std::cos;
  using std::sin;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  FlatState<T> out;
  out.p_WI = y.p;
  out.v_W = y.v;
  out.a_W = y.a;
  out.j_W = y.j;

  const Vec3 thrust_vector = y.a - GravityW().cast<T>();
  const T c = thrust_vector.norm();
  if (!(ScalarValue(c) >= kMinThrustAcceleration)) {
    throw Error("flatness at t = " + ToString(y.t) + ": collective thrust ‖a − g_W‖ = " +
                ToString(ScalarValue(c)) + " m/s² vanishes (free fall); the attitude is undefined");
  }
  const Vec3 z_B = thrust_vector / c;
  const Vec3 x_C(cos(y.yaw), sin(y.yaw), T(0));
  const Vec3 y_C(-sin(y.yaw), cos(y.yaw), T(0));
  const Vec3 z_cross_x = z_B.cross(x_C);
  const T heading_sine = z_cross_x.norm();  // = x_B·x_C
  if (!(ScalarValue(heading_sine) >= kMinHeadingSine)) {
    throw Error("flatness at t = " + ToString(y.t) +
                ": the thrust axis is parallel to the heading (yaw = " +
                ToString(ScalarValue(y.yaw)) + " rad); the attitude is undefined");
  }
  const Vec3 y_B = z_cross_x / heading_sine;
  const Vec3 x_B = y_B.cross(z_B);
  out.R_WI.col(0) = x_B;
  out.R_WI.col(1) = y_B;
  out.R_WI.col(2) = z_B;
  out.q_WI = Eigen::Quaternion<T>(out.R_WI);

  // Angular velocity.
  const T c_dot = z_B.dot(y.j);
  const Vec3 z_B_dot = (y.j - c_dot * z_B) / c;  // h_ω
  const T w_x = -z_B_dot.dot(y_B);
  const T w_y = z_B_dot.dot(x_B);
  const T z_dot_xc = z_B.dot(x_C);
  const T yb_dot_yc = y_B.dot(y_C);
  const T w_z = (w_x * z_dot_xc + y.yaw_rate * yb_dot_yc) / heading_sine;
  out.omega_I = Vec3(w_x, w_y, w_z);
  out.a_m = Vec3(T(0), T(0), c);
  out.thrust = c;
  if (angular_acceleration == AngularAcceleration::kSkip) {
    out.alpha_I = Vec3(T(0), T(0), T(0));
    return out;
  }

  // Angular acceleration: the time derivative of the expressions above.
  const T c_ddot = z_B_dot.dot(y.j) + z_B.dot(y.s);
  const Vec3 z_B_ddot = (y.s - c_ddot * z_B - T(2) * c_dot * z_B_dot) / c;
  const T a_x = -z_B_ddot.dot(y_B) + w_z * w_y;
  const T a_y = z_B_ddot.dot(x_B) - w_z * w_x;
  const Vec3 x_B_dot = w_z * y_B - w_y * z_B;
  const Vec3 y_B_dot = -w_z * x_B + w_x * z_B;
  const Vec3 x_C_dot = y.yaw_rate * y_C;
  const Vec3 y_C_dot = -y.yaw_rate * x_C;
  const T numerator_dot = a_x * z_dot_xc + w_x * (z_B_dot.dot(x_C) + z_B.dot(x_C_dot)) +
                          y.yaw_acceleration * yb_dot_yc +
                          y.yaw_rate * (y_B_dot.dot(y_C) + y_B.dot(y_C_dot));
  const T denominator_dot = x_B_dot.dot(x_C) + x_B.dot(x_C_dot);
  const T a_z = (numerator_dot - w_z * denominator_dot) / heading_sine;
  out.alpha_I = Vec3(a_x, a_y, a_z);
  return out;
}

}  // namespace oat
