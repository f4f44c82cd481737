#pragma once

/// The residuals of the batch estimator (batch_estimator.h), as Ceres automatic-differentiation
/// functors over its parameter blocks:
///
///     pose        double[7]  p_WI (3), q_WI (x, y, z, w)   tangent [δp, δθ], q ⊞ δθ = q ⊗ Exp(δθ)
///     speed_bias  double[9]  v_W, b_g, b_a                 tangent the same
///     extrinsic   double[7]  p_IC, q_IC                    as pose
///     landmark    double[3]  p_W
///     time_offset double[1]  t_d [s]                       (estimated, or held at a non-zero
///     value)
///
/// Every residual is whitened (divided by its σ, or multiplied by the square root of its
/// information matrix), so that the cost is ½ Σ ‖r‖² of the negative log-likelihood.
/// A separate header so that the tests check each one's Jacobian (ceres::GradientChecker).

#include <ceres/autodiff_manifold.h>
#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>

#include "oat/common/constants.h"
#include "oat/common/so3.h"
#include "oat/estimation/preintegration.h"
#include "oat/sensor/calibration.h"

namespace oat::estimation::batch {

inline constexpr int kPoseSize = 7, kSpeedBiasSize = 9, kLandmarkSize = 3, kTimeOffsetSize = 1;

/// The unit quaternion (x, y, z, w) with OAT's right perturbation q ⊞ δθ = q ⊗ Exp(δθ)
/// (Ceres's own quaternion manifolds perturb on the left).
struct RightQuaternionPlusMinus {
  template <typename T>
  bool Plus(const T* x, const T* delta, T* x_plus_delta) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(x);
    Eigen::Map<Eigen::Quaternion<T>> out(x_plus_delta);
    out = (q * QuaternionExp(Eigen::Matrix<T, 3, 1>(delta[0], delta[1], delta[2]))).normalized();
    return true;
  }
  template <typename T>
  bool Minus(const T* y, const T* x, T* y_minus_x) const {
    const Eigen::Map<const Eigen::Quaternion<T>> qy(y), qx(x);
    Eigen::Map<Eigen::Matrix<T, 3, 1>>{y_minus_x} = QuaternionLog<T>(qx.conjugate() * qy);
    return true;
  }
};
using RightQuaternionManifold = ceres::AutoDiffManifold<RightQuaternionPlusMinus, 4, 3>;
/// A pose block (p, q) with the right perturbation on q.
using PoseManifold = ceres::ProductManifold<ceres::EuclideanManifold<3>, RightQuaternionManifold>;

template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;

/// The IMU preintegration factor between frames i and j (preintegration.h), 9-dof:
///
///     r_θ = Log((ΔR Exp(J_R^g δb_g))ᵀ R_iᵀ R_j)
///     r_v = R_iᵀ (v_j − v_i − g Δt) − (Δv + J_v^g δb_g + J_v^a δb_a)
///     r_p = R_iᵀ (p_j − p_i − v_i Δt − ½ g Δt²) − (Δp + J_p^g δb_g + J_p^a δb_a)
///
/// with δb the biases of i minus the preintegration's, whitened by S with SᵀS = Σ⁻¹.
/// Blocks: pose_i, speed_bias_i, pose_j, speed_bias_j.
class ImuFactor {
 public:
  explicit ImuFactor(const ImuPreintegration& preintegration);

  template <typename T>
  bool operator()(const T* pose_i, const T* sb_i, const T* pose_j, const T* sb_j,
                  T* residual) const {
    const Eigen::Map<const Vector3<T>> p_i(pose_i), p_j(pose_j), v_i(sb_i), v_j(sb_j);
    const Eigen::Map<const Eigen::Quaternion<T>> q_i(pose_i + 3), q_j(pose_j + 3);
    const Eigen::Map<const Vector3<T>> bg_i(sb_i + 3), ba_i(sb_i + 6);
    const Vector3<T> dbg = bg_i - b_g_.cast<T>(), dba = ba_i - b_a_.cast<T>();
    const Eigen::Quaternion<T> dq =
        delta_q_.cast<T>() * QuaternionExp(Vector3<T>(dR_dbg_.cast<T>() * dbg));
    const Vector3<T> dv = delta_v_.cast<T>() + dv_dbg_.cast<T>() * dbg + dv_dba_.cast<T>() * dba;
    const Vector3<T> dp = delta_p_.cast<T>() + dp_dbg_.cast<T>() * dbg + dp_dba_.cast<T>() * dba;
    const Eigen::Quaternion<T> q_i_inv = q_i.conjugate();
    const Vector3<T> g = GravityW().cast<T>();
    const T dt(dt_);
    Eigen::Matrix<T, 9, 1> r;
    r.template head<3>() = QuaternionLog<T>(dq.conjugate() * q_i_inv * q_j);
    r.template segment<3>(3) = q_i_inv * Vector3<T>(v_j - v_i - g * dt) - dv;
    r.template tail<3>() = q_i_inv * Vector3<T>(p_j - p_i - v_i * dt - T(0.5) * g * dt * dt) - dp;
    Eigen::Map<Eigen::Matrix<T, 9, 1>>{residual} = sqrt_information_.cast<T>() * r;
    return true;
  }

  /// The autodiff cost function (defined in batch_estimator.cc, where it is instantiated once).
  static ceres::CostFunction* Create(const ImuPreintegration& preintegration);

 private:
  double dt_;
  Eigen::Quaterniond delta_q_;
  Eigen::Vector3d delta_v_, delta_p_, b_g_, b_a_;
  Eigen::Matrix3d dR_dbg_, dv_dbg_, dv_dba_, dp_dbg_, dp_dba_;
  Eigen::Matrix<double, 9, 9> sqrt_information_;
};

/// The bias random walk from frame i to j over Δt, 6-dof: (b_j − b_i) / (σ_b √Δt) per axis.
/// Blocks: speed_bias_i, speed_bias_j.
class BiasRandomWalkFactor {
 public:
  BiasRandomWalkFactor(double dt, double gyro_random_walk, double accel_random_walk);

  template <typename T>
  bool operator()(const T* sb_i, const T* sb_j, T* residual) const {
    for (int k = 0; k < 3; ++k) {
      residual[k] = (sb_j[3 + k] - sb_i[3 + k]) * inv_sigma_g_;
      residual[3 + k] = (sb_j[6 + k] - sb_i[6 + k]) * inv_sigma_a_;
    }
    return true;
  }

  /// The autodiff cost function (defined in batch_estimator.cc, where it is instantiated once).
  static ceres::CostFunction* Create(double dt, double gyro_random_walk, double accel_random_walk);

 private:
  double inv_sigma_g_, inv_sigma_a_;
};

/// One feature's pixel in camera `camera` (0 left, 1 right at T_C0C1 = (baseline, 0, 0)):
///
///     p_C0 = R_ICᵀ (R_WIᵀ (p_W − p_WI) − p_IC),   p_C1 = p_C0 − (baseline, 0, 0),
///     r = (π(p_Cc) − pixel) / σ,   or r = W (π(p_Cc) − pixel) with a 2 × 2 whitening W
///     (WᵀW = Σ⁻¹: a distorted lens's pixel, feature_model.h).
///
/// Blocks: pose, extrinsic, landmark. A point at depth ≤ 1 mm makes the evaluation fail
/// (Ceres then shortens the step).
class ReprojectionFactor {
 public:
  ReprojectionFactor(const sensor::PinholeCamera& camera, double baseline, int camera_index,
                     const Eigen::Vector2d& pixel, double sigma,
                     const std::optional<Eigen::Matrix2d>& whitening = std::nullopt);

  template <typename T>
  bool operator()(const T* pose, const T* extrinsic, const T* landmark, T* residual) const {
    return Project(Eigen::Map<const Vector3<T>>(pose),
                   Eigen::Map<const Eigen::Quaternion<T>>(pose + 3), extrinsic, landmark, residual);
  }

  /// The residual at the IMU pose (p_WI, q_WI) of the pixel's capture time (Eigen vector
  /// and quaternion expressions: a pose block's maps, as operator() passes, or values).
  template <typename Position, typename Rotation, typename T>
  bool Project(const Position& p_WI, const Rotation& q_WI, const T* extrinsic, const T* landmark,
               T* residual) const {
    const Eigen::Map<const Vector3<T>> p_IC(extrinsic), p_W(landmark);
    const Eigen::Map<const Eigen::Quaternion<T>> q_IC(extrinsic + 3);
    Vector3<T> p_C =
        q_IC.conjugate() * Vector3<T>(q_WI.conjugate() * Vector3<T>(p_W - p_WI) - p_IC);
    p_C.x() -= T(offset_x_);
    if (!(p_C.z() > T(1e-3))) return false;
    const T e0 = T(fx_) * p_C.x() / p_C.z() + T(cx_) - T(pixel_.x());
    const T e1 = T(fy_) * p_C.y() / p_C.z() + T(cy_) - T(pixel_.y());
    if (anisotropic_) {
      residual[0] = T(whitening_(0, 0)) * e0 + T(whitening_(0, 1)) * e1;
      residual[1] = T(whitening_(1, 0)) * e0 + T(whitening_(1, 1)) * e1;
    } else {
      residual[0] = e0 * T(inv_sigma_);
      residual[1] = e1 * T(inv_sigma_);
    }
    return true;
  }

  /// The autodiff cost function (defined in batch_estimator.cc, where it is instantiated once).
  static ceres::CostFunction* Create(
      const sensor::PinholeCamera& camera, double baseline, int camera_index,
      const Eigen::Vector2d& pixel, double sigma,
      const std::optional<Eigen::Matrix2d>& whitening = std::nullopt);

 private:
  double fx_, fy_, cx_, cy_, offset_x_, inv_sigma_;
  Eigen::Vector2d pixel_;
  bool anisotropic_;
  Eigen::Matrix2d whitening_;
};

/// The reprojection of a pixel taken at t_k + t_d, its frame stamped t_k (docs/math.md
/// §10): frame k's IMU pose carried to the capture time with the frame's velocity and
/// bias-corrected gyroscope reading ω_m (at t_k), to first order in t_d,
///
///     p_WI(t_k + t_d) ≈ p_WI + v_W t_d,   R_WI(t_k + t_d) ≈ R_WI Exp((ω_m − b_g) t_d),
///
/// then ReprojectionFactor's residual there. Exp, not I + [ω t_d]×, whose (ω t_d)²/2 is
/// 1.1e-4 rad (0.05 px) at 3 rad/s and 5 ms. Neglected: ½ a_W t_d² (0.18 mm at 14 m/s²,
/// 0.013 px at 6 m), ½ ω̇ t_d² (6e-5 rad at 5 rad/s², 0.03 px) and the gyro's white noise
/// times t_d (3.4e-5 rad at the rig's σ_g and 400 Hz); on the tests' trajectory at most
/// 0.06 px at 5 ms, a quarter of it at 2.5 ms. Blocks: pose, speed_bias, extrinsic,
/// landmark, time_offset; at t_d = 0 the residual is ReprojectionFactor's.
///
/// A rolling shutter (rolling_shutter: true) exposes the pixel's row r at t_k + t_d + r t_r:
/// the shift is then s = t_d + row_shift, row_shift = r t_r a constant of the observation
/// (r the measured, distorted pixel's row: the sensor's row; docs/math.md §10.7), in place
/// of t_d above. row_shift = 0 (the default) adds an exact zero: the residual is the one
/// without it, bit for bit.
class TimeShiftedReprojectionFactor {
 public:
  TimeShiftedReprojectionFactor(const ReprojectionFactor& at_capture,
                                const Eigen::Vector3d& omega_m, double row_shift = 0.0)
      : at_capture_(at_capture), omega_m_(omega_m), row_shift_(row_shift) {}

  template <typename T>
  bool operator()(const T* pose, const T* sb, const T* extrinsic, const T* landmark,
                  const T* time_offset, T* residual) const {
    const Eigen::Map<const Vector3<T>> p_WI(pose), v_W(sb), b_g(sb + 3);
    const Eigen::Map<const Eigen::Quaternion<T>> q_WI(pose + 3);
    const T shift = time_offset[0] + T(row_shift_);
    const Vector3<T> p_capture = p_WI + v_W * shift;
    const Eigen::Quaternion<T> q_capture =
        q_WI * QuaternionExp(Vector3<T>((omega_m_.cast<T>() - b_g) * shift));
    return at_capture_.Project(p_capture, q_capture, extrinsic, landmark, residual);
  }

  /// The autodiff cost function (defined in batch_estimator.cc, where it is instantiated once).
  static ceres::CostFunction* Create(const ReprojectionFactor& at_capture,
                                     const Eigen::Vector3d& omega_m, double row_shift = 0.0);

 private:
  ReprojectionFactor at_capture_;
  Eigen::Vector3d omega_m_;  ///< [rad/s] the gyroscope's reading at the frame's stamp
  double row_shift_;         ///< [s] r t_r, the pixel's row's exposure after the first row's
};

/// The prior on the time offset, 1-dof: (t_d − t_d0) / σ.
class TimeOffsetPriorFactor {
 public:
  TimeOffsetPriorFactor(double t_d0, double sigma) : t_d0_(t_d0), inv_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* time_offset, T* residual) const {
    residual[0] = (time_offset[0] - T(t_d0_)) * T(inv_sigma_);
    return true;
  }

  /// The autodiff cost function (defined in batch_estimator.cc, where it is instantiated once).
  static ceres::CostFunction* Create(double t_d0, double sigma);

 private:
  double t_d0_, inv_sigma_;
};

/// A prior on a pose block, 6-dof: [(p − p₀)/σ_p, Log(q₀⁻¹ q)/σ_θ] (per axis).
class PosePriorFactor {
 public:
  PosePriorFactor(const Eigen::Vector3d& p0, const Eigen::Quaterniond& q0, double sigma_p,
                  double sigma_theta);

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    const Eigen::Map<const Vector3<T>> p(pose);
    const Eigen::Map<const Eigen::Quaternion<T>> q(pose + 3);
    const Vector3<T> dp = (p - p0_.cast<T>()) * T(inv_sigma_p_);
    const Vector3<T> dtheta = QuaternionLog<T>(q0_.conjugate().cast<T>() * q) * T(inv_sigma_theta_);
    for (int k = 0; k < 3; ++k) {
      residual[k] = dp[k];
      residual[3 + k] = dtheta[k];
    }
    return true;
  }

  /// The autodiff cost function (defined in batch_estimator.cc, where it is instantiated once).
  static ceres::CostFunction* Create(const Eigen::Vector3d& p0, const Eigen::Quaterniond& q0,
                                     double sigma_p, double sigma_theta);

 private:
  Eigen::Vector3d p0_;
  Eigen::Quaterniond q0_;
  double inv_sigma_p_, inv_sigma_theta_;
};

/// A prior on a speed-and-bias block, 9-dof: (x − x₀) / σ per coordinate.
class SpeedBiasPriorFactor {
 public:
  SpeedBiasPriorFactor(const Eigen::Matrix<double, 9, 1>& x0,
                       const Eigen::Matrix<double, 9, 1>& sigma);

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    for (int k = 0; k < 9; ++k) residual[k] = (x[k] - T(x0_[k])) * T(inv_sigma_[k]);
    return true;
  }

  /// The autodiff cost function (defined in batch_estimator.cc, where it is instantiated once).
  static ceres::CostFunction* Create(const Eigen::Matrix<double, 9, 1>& x0,
                                     const Eigen::Matrix<double, 9, 1>& sigma);

 private:
  Eigen::Matrix<double, 9, 1> x0_, inv_sigma_;
};

}  // namespace oat::estimation::batch
