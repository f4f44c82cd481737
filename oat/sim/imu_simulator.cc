#include "oat/sim/imu_simulator.h"

#include <cmath>
#include <string>

#include "oat/common/error.h"

namespace oat::sim {
namespace {

void CheckFiniteVector(const std::string& field, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) CheckFinite(field + "[" + std::to_string(i) + "]", v[i]);
}

}  // namespace

ImuSimulator::ImuSimulator(const sensor::ImuNoise& noise, double rate_hz, std::uint64_t seed,
                           const Eigen::Vector3d& b_g0, const Eigen::Vector3d& b_a0)
    : noise_(noise),
      rate_hz_(rate_hz),
      b_g_(b_g0),
      b_a_(b_a0),
      gyro_rng_(DeriveSeed(seed, "imu/gyro")),
      accel_rng_(DeriveSeed(seed, "imu/accel")),
      gyro_bias_rng_(DeriveSeed(seed, "imu/gyro_bias")),
      accel_bias_rng_(DeriveSeed(seed, "imu/accel_bias")) {
  CheckPositive("imu.rate", rate_hz);
  CheckNonNegative("imu.gyro_noise_density", noise.gyro_noise_density);
  CheckNonNegative("imu.gyro_random_walk", noise.gyro_random_walk);
  CheckNonNegative("imu.accel_noise_density", noise.accel_noise_density);
  CheckNonNegative("imu.accel_random_walk", noise.accel_random_walk);
  CheckFiniteVector("imu.initial_gyro_bias", b_g0);
  CheckFiniteVector("imu.initial_accel_bias", b_a0);
  const double dt = 1.0 / rate_hz;
  const double sqrt_dt = std::sqrt(dt);
  gyro_white_std_ = noise.gyro_noise_density / sqrt_dt;
  accel_white_std_ = noise.accel_noise_density / sqrt_dt;
  gyro_walk_std_ = noise.gyro_random_walk * sqrt_dt;
  accel_walk_std_ = noise.accel_random_walk * sqrt_dt;
}

sensor::ImuSample ImuSimulator::Measure(double t, const Eigen::Vector3d& omega_I,
                                        const Eigen::Vector3d& specific_force_I) {
  sensor::ImuSample sample;
  sample.t = t;
  sample.gyro = omega_I + b_g_ + gyro_white_std_ * gyro_rng_.Gaussian<3>();
  sample.accel = specific_force_I + b_a_ + accel_white_std_ * accel_rng_.Gaussian<3>();
  b_g_ += gyro_walk_std_ * gyro_bias_rng_.Gaussian<3>();
  b_a_ += accel_walk_std_ * accel_bias_rng_.Gaussian<3>();
  ++num_samples_;
  return sample;
}

}  // namespace oat::sim
