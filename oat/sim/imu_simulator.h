#pragma once

/// A simulated IMU (docs/math.md §9): the true angular velocity and specific force plus a
/// slowly wandering bias and white noise, discretised at the IMU rate. The continuous model
///
///     ω_m(t) = ω(t) + b_g(t) + n_g(t),   ḃ_g = n_bg,   E[n_g(t) n_g(s)ᵀ] = σ_g² δ(t − s) I,
///     a_m(t) = f(t) + b_a(t) + n_a(t),   ḃ_a = n_ba,   E[n_bg(t) n_bg(s)ᵀ] = σ_bg² δ(t − s) I,
///
/// (σ_g, σ_a the noise densities, σ_bg, σ_ba the bias random walks of sensor::ImuNoise)
/// is sampled every Δt = 1/rate as (RotorS' and Kalibr's discretisation)
///
///     gyro_k  = ω_k + b_g,k + σ_g / √Δt · n_g,k,
///     accel_k = f_k + b_a,k + σ_a / √Δt · n_a,k,
///     b_g,k+1 = b_g,k + σ_bg √Δt · w_g,k,     b_g,0 = b_g0,
///     b_a,k+1 = b_a,k + σ_ba √Δt · w_a,k,     b_a,0 = b_a0,
///
/// with n_·,k, w_·,k ~ N(0, I₃) independent. Sample k (the k-th call of Measure, k = 0, 1,
/// ...) adds b_k, the bias *before* its step: the first sample contains the initial biases,
/// and each call steps the biases b_k -> b_k+1 after taking its sample. So gyro_bias() and
/// accel_bias() return the bias the *next* sample will contain: a ground-truth record of
/// sample k reads them just before calling Measure.
///
/// The four terms come from four random streams, DeriveSeed(seed, "imu/gyro"),
/// "imu/accel", "imu/gyro_bias" and "imu/accel_bias", so that changing one density (or
/// setting it to zero) leaves the numbers of the others unchanged. With all four densities
/// zero the IMU is exact: gyro_k = ω_k + b_g0, accel_k = f_k + b_a0, bit for bit.
///
///     oat::sim::ImuSimulator imu(calibration.imu_noise, calibration.imu_rate, seed);
///     truth.b_g = imu.gyro_bias();  // the bias of the sample about to be taken
///     const sensor::ImuSample s = imu.Measure(t, omega_I, R_WI.transpose() * (a_W - g_W));

#include <Eigen/Core>
#include <cstdint>

#include "oat/common/random.h"
#include "oat/sensor/calibration.h"
#include "oat/sensor/measurements.h"

namespace oat::sim {

class ImuSimulator {
 public:
  /// `noise` the densities, `rate_hz` the sample rate 1/Δt (the caller takes one sample
  /// per Δt; the noise scaling assumes it), `seed` the run's seed, b_g0 [rad/s] and b_a0
  /// [m/s²] the true biases of the first sample (zero by default: the estimator of
  /// docs/math.md §10 starts its biases at zero, so a non-zero value is an initial bias
  /// error). Throws Error naming the field ("imu.rate = -1: must be > 0",
  /// "imu.gyro_noise_density = ...: must be >= 0", "imu.initial_gyro_bias...") if invalid.
  ImuSimulator(const sensor::ImuNoise& noise, double rate_hz, std::uint64_t seed,
               const Eigen::Vector3d& b_g0 = Eigen::Vector3d::Zero(),
               const Eigen::Vector3d& b_a0 = Eigen::Vector3d::Zero());

  /// One sample at time t of the true body angular velocity ω_I [rad/s] and specific force
  /// f_I = R_WIᵀ (a_W − g_W) [m/s²], both in I, by the discrete model above; then steps the
  /// biases.
  sensor::ImuSample Measure(double t, const Eigen::Vector3d& omega_I,
                            const Eigen::Vector3d& specific_force_I);

  /// The true gyroscope bias b_g,k that the next sample, k = num_samples(), will contain
  /// (b_g0 before the first sample).
  const Eigen::Vector3d& gyro_bias() const { return b_g_; }
  /// The true accelerometer bias b_a,k that the next sample will contain (b_a0 first).
  const Eigen::Vector3d& accel_bias() const { return b_a_; }

  /// Samples taken so far.
  std::uint64_t num_samples() const { return num_samples_; }
  double rate() const { return rate_hz_; }
  const sensor::ImuNoise& noise() const { return noise_; }

 private:
  sensor::ImuNoise noise_;
  double rate_hz_;
  double gyro_white_std_ = 0.0;   ///< σ_g / √Δt
  double accel_white_std_ = 0.0;  ///< σ_a / √Δt
  double gyro_walk_std_ = 0.0;    ///< σ_bg √Δt
  double accel_walk_std_ = 0.0;   ///< σ_ba √Δt
  Eigen::Vector3d b_g_;
  Eigen::Vector3d b_a_;
  std::uint64_t num_samples_ = 0;
  Random gyro_rng_;
  Random accel_rng_;
  Random gyro_bias_rng_;
  Random accel_bias_rng_;
};

}  // namespace oat::sim
