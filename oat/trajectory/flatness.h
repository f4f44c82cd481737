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
#include <array>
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

namespace internal {
/// The flatness map's two conditions, shared by FlatnessMap and FlatAttitude: Error unless
/// the collective thrust c and the heading sine ‖z_B × x_C‖ are large enough.
inline void CheckThrust(double t, double c) {
  if (!(c >= kMinThrustAcceleration)) {
    throw Error("flatness at t = " + ToString(t) + ": collective thrust ‖a − g_W‖ = " +
                ToString(c) + " m/s² vanishes (free fall); the attitude is undefined");
  }
}
inline void CheckHeading(double t, double yaw, double heading_sine) {
  if (!(heading_sine >= kMinHeadingSine)) {
    throw Error("flatness at t = " + ToString(t) +
                ": the thrust axis is parallel to the heading (yaw = " + ToString(yaw) +
                " rad); the attitude is undefined");
  }
}
}  // namespace internal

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
  internal::CheckThrust(y.t, ScalarValue(c));
  const Vec3 z_B = thrust_vector / c;
  const Vec3 x_C(cos(y.yaw), sin(y.yaw), T(0));
  const Vec3 y_C(-sin(y.yaw), cos(y.yaw), T(0));
  const Vec3 z_cross_x = z_B.cross(x_C);
  const T heading_sine = z_cross_x.norm();  // = x_B·x_C
  internal::CheckHeading(y.t, ScalarValue(y.yaw), ScalarValue(heading_sine));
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

/// The part of FlatnessMap that the IMU error dynamics need, R_WI, ω_I and c (a_m =
/// (0, 0, c)), from a, jerk, ψ and ψ̇ in doubles, with its reverse pass: Adjoint() gives
/// the vector-Jacobian product ∂⟨(R̄, ω̄, c̄), (R_WI, ω_I, c)⟩/∂(a, jerk, ψ, ψ̇), written out
/// from the expressions of the header comment (the planners' gradients evaluate it at every
/// IMU step, docs/benchmarks.md). The forward pass repeats FlatnessMap's expressions and
/// checks; the tests hold both halves to FlatnessMap through jets.
class FlatAttitude {
 public:
  using Vec3 = Eigen::Vector3d;
  using Mat3 = Eigen::Matrix3d;

  /// Throws Error as FlatnessMap does (free fall, thrust axis along the heading).
  explicit FlatAttitude(const FlatOutputDerivatives<double>& y) : j_(y.j), yaw_rate_(y.yaw_rate) {
    const Vec3 thrust_vector = y.a - GravityW();
    c_ = thrust_vector.norm();
    internal::CheckThrust(y.t, c_);
    z_ = thrust_vector / c_;
    x_C_ = Vec3(std::cos(y.yaw), std::sin(y.yaw), 0.0);
    y_C_ = Vec3(-std::sin(y.yaw), std::cos(y.yaw), 0.0);
    const Vec3 z_cross_x = z_.cross(x_C_);
    s_ = z_cross_x.norm();
    internal::CheckHeading(y.t, y.yaw, s_);
    y_B_ = z_cross_x / s_;
    x_B_ = y_B_.cross(z_);
    R_.col(0) = x_B_;
    R_.col(1) = y_B_;
    R_.col(2) = z_;
    c_dot_ = z_.dot(y.j);
    z_dot_ = (y.j - c_dot_ * z_) / c_;
    const double w_x = -z_dot_.dot(y_B_);
    const double w_y = z_dot_.dot(x_B_);
    z_dot_xc_ = z_.dot(x_C_);
    yb_dot_yc_ = y_B_.dot(y_C_);
    const double w_z = (w_x * z_dot_xc_ + y.yaw_rate * yb_dot_yc_) / s_;
    omega_ = Vec3(w_x, w_y, w_z);
  }

  const Mat3& R() const { return R_; }
  const Vec3& omega() const { return omega_; }
  double thrust() const { return c_; }

  /// (ā, j̄, ψ̄, ψ̇̄) as 8 numbers in that order.
  std::array<double, 8> Adjoint(const Mat3& R_bar, const Vec3& omega_bar, double c_bar) const {
    Vec3 x_bar = R_bar.col(0), y_bar = R_bar.col(1), z_bar = R_bar.col(2);
    Vec3 x_C_bar = Vec3::Zero(), y_C_bar = Vec3::Zero(), z_dot_bar = Vec3::Zero();
    double yaw_rate_bar = 0.0, s_bar = 0.0;
    // ω_z = (ω_x (z·x_C) + ψ̇ (y_B·y_C)) / s
    const double wz_bar = omega_bar(2);
    const double wx_bar = omega_bar(0) + wz_bar * z_dot_xc_ / s_;
    const double z_dot_xc_bar = wz_bar * omega_(0) / s_;
    yaw_rate_bar += wz_bar * yb_dot_yc_ / s_;
    const double yb_dot_yc_bar = wz_bar * yaw_rate_ / s_;
    s_bar -= wz_bar * omega_(2) / s_;
    y_bar += yb_dot_yc_bar * y_C_;
    y_C_bar += yb_dot_yc_bar * y_B_;
    z_bar += z_dot_xc_bar * x_C_;
    x_C_bar += z_dot_xc_bar * z_;
    // ω_y = ż·x_B,  ω_x = −ż·y_B
    z_dot_bar += omega_bar(1) * x_B_ - wx_bar * y_B_;
    x_bar += omega_bar(1) * z_dot_;
    y_bar -= wx_bar * z_dot_;
    // ż = (j − ċ z) / c,  ċ = z·j
    Vec3 j_bar = z_dot_bar / c_;
    const double c_dot_bar = -z_dot_bar.dot(z_) / c_;
    z_bar -= (c_dot_ / c_) * z_dot_bar;
    double thrust_bar = c_bar - z_dot_bar.dot(z_dot_) / c_;
    z_bar += c_dot_bar * j_;
    j_bar += c_dot_bar * z_;
    // x_B = y_B × z
    y_bar += z_.cross(x_bar);
    z_bar += x_bar.cross(y_B_);
    // y_B = (z × x_C) / s,  s = ‖z × x_C‖
    s_bar -= y_bar.dot(y_B_) / s_;
    const Vec3 zx_bar = y_bar / s_ + s_bar * y_B_;
    z_bar += x_C_.cross(zx_bar);
    x_C_bar += zx_bar.cross(z_);
    // x_C = (cos ψ, sin ψ, 0),  y_C = (−sin ψ, cos ψ, 0)
    const double yaw_bar = x_C_bar.dot(y_C_) - y_C_bar.dot(x_C_);
    // z = t / c,  c = ‖t‖,  t = a − g
    thrust_bar -= z_bar.dot(z_) / c_;
    const Vec3 a_bar = z_bar / c_ + thrust_bar * z_;
    return {a_bar(0), a_bar(1), a_bar(2), j_bar(0), j_bar(1), j_bar(2), yaw_bar, yaw_rate_bar};
  }

 private:
  Vec3 j_;
  double yaw_rate_;
  double c_ = 0, s_ = 0, c_dot_ = 0, z_dot_xc_ = 0, yb_dot_yc_ = 0;
  Vec3 z_, x_C_, y_C_, y_B_, x_B_, z_dot_, omega_;
  Mat3 R_;
};

}  // namespace oat
