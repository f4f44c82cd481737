#pragma once

/// On-manifold IMU preintegration between two camera frames (Forster, Carlone, Dellaert &
/// Scaramuzza 2017; docs/estimation.md, "The batch estimator"), the IMU factor of the batch
/// estimator (batch_estimator.h).
///
/// From frame i to frame j the IMU readings, corrected by the linearisation biases b̄_g, b̄_a
/// (ω̂ = ω − b̄_g, â = a − b̄_a, inputs linear between samples as in the propagator), are
/// integrated in the body frame of i, without gravity:
///
///     ΔṘ = ΔR [ω̂]×,   Δv̇ = ΔR â,   Δṗ = Δv,       from ΔR = I, Δv = Δp = 0,
///
/// with one classical RK4 step per piece (at most one nominal IMU period long, as
/// Rk4Step). The states then satisfy, up to the IMU noise,
///
///     R_j = R_i ΔR,   v_j = v_i + g Δt + R_i Δv,   p_j = p_i + v_i Δt + ½ g Δt² + R_i Δp.
///
/// Beside the means: the first-order Jacobians of (ΔR, Δv, Δp) in the biases, so that a
/// bias change δb is applied without integrating again (ΔR(b̄ + δb) ≈ ΔR Exp(J_R^g δb_g),
/// Δv(b̄ + δb) ≈ Δv + J_v^g δb_g + J_v^a δb_a, and the same for Δp), and the 9 × 9
/// covariance of the error [δθ, δv, δp] (ΔR_true = ΔR Exp(δθ)) from the rig's white-noise
/// densities, propagated per piece with the discrete noise σ²/Δt of a sample (Forster's
/// eqs. 59–63, right perturbations, the step's mid-point inputs). The bias Jacobians are
/// integrated to second order in the piece length (mid-point and trapezoidal rules), where
/// Forster's appendix sums are first order (preintegration.cc).
///
/// The bias random walk between i and j is a separate factor, with covariance
/// diag(σ_bg² I, σ_ba² I) Δt (batch_estimator.h).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "oat/estimation/propagator.h"
#include "oat/sensor/calibration.h"
#include "oat/sensor/measurements.h"

namespace oat::estimation {

using Matrix9d = Eigen::Matrix<double, 9, 9>;

class ImuPreintegration {
 public:
  /// An empty integration (Δt = 0) at the linearisation biases, with the white-noise
  /// densities σ_g [rad/s/√Hz] and σ_a [m/s²/√Hz].
  ImuPreintegration(const Eigen::Vector3d& b_g, const Eigen::Vector3d& b_a,
                    double gyro_noise_density, double accel_noise_density);

  /// Integrates one piece of length dt > 0 with the inputs linear from u0 to u1, the noise
  /// variances multiplied by `noise_inflation` (an IMU gap's, PropagatorOptions).
  void Integrate(const ImuInput& u0, const ImuInput& u1, double dt, double noise_inflation = 1.0);

  double dt() const { return dt_; }
  const Eigen::Quaterniond& delta_q() const { return delta_q_; }
  const Eigen::Vector3d& delta_v() const { return delta_v_; }
  const Eigen::Vector3d& delta_p() const { return delta_p_; }
  const Eigen::Vector3d& b_g() const { return b_g_; }
  const Eigen::Vector3d& b_a() const { return b_a_; }
  const Eigen::Matrix3d& dR_dbg() const { return dR_dbg_; }
  const Eigen::Matrix3d& dv_dbg() const { return dv_dbg_; }
  const Eigen::Matrix3d& dv_dba() const { return dv_dba_; }
  const Eigen::Matrix3d& dp_dbg() const { return dp_dbg_; }
  const Eigen::Matrix3d& dp_dba() const { return dp_dba_; }
  /// Covariance of [δθ, δv, δp].
  const Matrix9d& covariance() const { return covariance_; }

  /// The state at j predicted from `x_i` (the equations of the header comment, with the
  /// biases of x_i through the first-order correction); the biases are carried over.
  ImuState Predict(const ImuState& x_i) const;

 private:
  Eigen::Vector3d b_g_, b_a_;
  double gyro_variance_, accel_variance_;  ///< σ² densities
  double dt_ = 0.0;
  Eigen::Quaterniond delta_q_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d delta_v_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d delta_p_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d dR_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dv_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dv_dba_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dp_dbg_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dp_dba_ = Eigen::Matrix3d::Zero();
  Matrix9d covariance_ = Matrix9d::Zero();
};

/// What PreintegrateInterval saw, for the batch summary.
struct PreintegrationStats {
  long gaps = 0;             ///< sample intervals longer than max_imu_gap_periods periods
  double longest_gap = 0.0;  ///< [s]
  long extrapolations = 0;   ///< intervals reaching past the last (or before the first) sample
};

/// The preintegration of `samples` (sorted by time, finite) over [t_i, t_j], t_i < t_j: each
/// sample interval overlapping it is cut at t_i and t_j (inputs interpolated there), split
/// into pieces of at most one nominal period 1/calibration.imu_rate, and integrated; before
/// the first and after the last sample the nearest one is held. A sample interval longer
/// than options.max_imu_gap_periods periods is a gap: with ImuGapPolicy::kError it throws
/// Error, otherwise its noise is inflated by options.gap_noise_inflation and it is counted.
/// The noise densities are the calibration's times options.noise_scale.
ImuPreintegration PreintegrateInterval(const std::vector<sensor::ImuSample>& samples, double t_i,
                                       double t_j, const Eigen::Vector3d& b_g,
                                       const Eigen::Vector3d& b_a,
                                       const sensor::Calibration& calibration,
                                       const PropagatorOptions& options,
                                       PreintegrationStats* stats = nullptr);

}  // namespace oat::estimation
