#include "oat/estimation/preintegration.h"

#include <algorithm>
#include <cmath>

#include "oat/common/constants.h"
#include "oat/common/error.h"
#include "oat/common/so3.h"

namespace oat::estimation {
namespace {

/// The derivative of (ΔR as a quaternion's coefficients, Δv) at bias-corrected inputs.
struct DeltaDerivative {
  Eigen::Vector4d q_dot;  ///< coefficients (x, y, z, w)
  Eigen::Vector3d v_dot;
};

DeltaDerivative DeltaDynamics(const Eigen::Vector4d& q_coeffs, const Eigen::Vector3d& omega_hat,
                              const Eigen::Vector3d& accel_hat) {
  const Eigen::Quaterniond q_raw(q_coeffs);
  const Eigen::Quaterniond w(0.0, 0.5 * omega_hat.x(), 0.5 * omega_hat.y(), 0.5 * omega_hat.z());
  return {(q_raw * w).coeffs(), q_raw.normalized().toRotationMatrix() * accel_hat};
}

}  // namespace

ImuPreintegration::ImuPreintegration(const Eigen::Vector3d& b_g, const Eigen::Vector3d& b_a,
                                     double gyro_noise_density, double accel_noise_density)
    : b_g_(b_g),
      b_a_(b_a),
      gyro_variance_(gyro_noise_density * gyro_noise_density),
      accel_variance_(accel_noise_density * accel_noise_density) {}

void ImuPreintegration::Integrate(const ImuInput& u0, const ImuInput& u1, double dt,
                                  double noise_inflation) {
  if (!(dt > 0.0)) return;
  const ImuInput um = Lerp(u0, u1, 0.5);
  const Eigen::Vector3d w0 = u0.gyro - b_g_, wm = um.gyro - b_g_, w1 = u1.gyro - b_g_;
  const Eigen::Vector3d a0 = u0.accel - b_a_, am = um.accel - b_a_, a1 = u1.accel - b_a_;

  // Covariance and bias Jacobians first, from the piece's start rotation and its mid-point
  // inputs; the covariance as Forster et al. 2017, eqs. 59–63.
  const Eigen::Matrix3d R = delta_q_.toRotationMatrix();
  const Eigen::Vector3d phi = wm * dt;
  const Eigen::Matrix3d dR = QuaternionExp(phi).toRotationMatrix();
  const Eigen::Matrix3d Jr = RightJacobian(phi);
  const Eigen::Matrix3d R_ax = R * Skew(am);
  Matrix9d A = Matrix9d::Identity();
  A.block<3, 3>(0, 0) = dR.transpose();
  A.block<3, 3>(3, 0) = -R_ax * dt;
  A.block<3, 3>(6, 0) = -0.5 * R_ax * dt * dt;
  A.block<3, 3>(6, 3) = Eigen::Matrix3d::Identity() * dt;
  Eigen::Matrix<double, 9, 6> B = Eigen::Matrix<double, 9, 6>::Zero();
  B.block<3, 3>(0, 0) = Jr * dt;
  B.block<3, 3>(3, 3) = R * dt;
  B.block<3, 3>(6, 3) = 0.5 * R * dt * dt;
  Eigen::Matrix<double, 6, 1> q;
  q << Eigen::Vector3d::Constant(gyro_variance_ * noise_inflation / dt),
      Eigen::Vector3d::Constant(accel_variance_ * noise_inflation / dt);
  const Matrix9d next = A * covariance_ * A.transpose() + B * q.asDiagonal() * B.transpose();
  covariance_ = 0.5 * (next + next.transpose());

  // The bias Jacobians: ∂ΔR/∂b_g in closed form for the piece (constant ω̂), then ∂Δv by
  // the mid-point rule (rotation and ∂ΔR at the piece's middle) and ∂Δp by the trapezoidal
  // rule, second order in the piece length. (Forster's left sums are first order: their
  // ∂Δv/∂b_g is off by about one piece in the number of pieces, 2.5 % over 0.1 s at 400 Hz.)
  const Eigen::Matrix3d dR_dbg_next = dR.transpose() * dR_dbg_ - Jr * dt;
  const Eigen::Matrix3d R_mid = R * QuaternionExp(Eigen::Vector3d(0.5 * phi)).toRotationMatrix();
  const Eigen::Matrix3d dv_dba_next = dv_dba_ - R_mid * dt;
  const Eigen::Matrix3d dv_dbg_next =
      dv_dbg_ - R_mid * Skew(am) * (0.5 * (dR_dbg_ + dR_dbg_next)) * dt;
  dp_dba_ += 0.5 * (dv_dba_ + dv_dba_next) * dt;
  dp_dbg_ += 0.5 * (dv_dbg_ + dv_dbg_next) * dt;
  dv_dba_ = dv_dba_next;
  dv_dbg_ = dv_dbg_next;
  dR_dbg_ = dR_dbg_next;

  // The means: one classical RK4 step, as Rk4Step, in the frame of i and without gravity.
  const Eigen::Vector4d q0 = delta_q_.coeffs();
  const Eigen::Vector3d& v0 = delta_v_;
  const DeltaDerivative k1 = DeltaDynamics(q0, w0, a0);
  const DeltaDerivative k2 = DeltaDynamics(q0 + 0.5 * dt * k1.q_dot, wm, am);
  const DeltaDerivative k3 = DeltaDynamics(q0 + 0.5 * dt * k2.q_dot, wm, am);
  const DeltaDerivative k4 = DeltaDynamics(q0 + dt * k3.q_dot, w1, a1);
  const Eigen::Vector3d v2 = v0 + 0.5 * dt * k1.v_dot;
  const Eigen::Vector3d v3 = v0 + 0.5 * dt * k2.v_dot;
  const Eigen::Vector3d v4 = v0 + dt * k3.v_dot;
  delta_p_ += dt / 6.0 * (v0 + 2.0 * v2 + 2.0 * v3 + v4);
  delta_v_ = v0 + dt / 6.0 * (k1.v_dot + 2.0 * k2.v_dot + 2.0 * k3.v_dot + k4.v_dot);
  delta_q_ =
      Eigen::Quaterniond(
          Eigen::Vector4d(q0 + dt / 6.0 * (k1.q_dot + 2.0 * k2.q_dot + 2.0 * k3.q_dot + k4.q_dot)))
          .normalized();
  dt_ += dt;
}

ImuState ImuPreintegration::Predict(const ImuState& x_i) const {
  const Eigen::Vector3d dbg = x_i.b_g - b_g_, dba = x_i.b_a - b_a_;
  const Eigen::Quaterniond dq = delta_q_ * QuaternionExp(Eigen::Vector3d(dR_dbg_ * dbg));
  const Eigen::Vector3d dv = delta_v_ + dv_dbg_ * dbg + dv_dba_ * dba;
  const Eigen::Vector3d dp = delta_p_ + dp_dbg_ * dbg + dp_dba_ * dba;
  const Eigen::Vector3d g = GravityW();
  ImuState x_j = x_i;
  x_j.q_WI = (x_i.q_WI * dq).normalized();
  x_j.v_W = x_i.v_W + g * dt_ + x_i.q_WI * dv;
  x_j.p_WI = x_i.p_WI + x_i.v_W * dt_ + 0.5 * g * dt_ * dt_ + x_i.q_WI * dp;
  return x_j;
}

ImuPreintegration PreintegrateInterval(const std::vector<sensor::ImuSample>& samples, double t_i,
                                       double t_j, const Eigen::Vector3d& b_g,
                                       const Eigen::Vector3d& b_a,
                                       const sensor::Calibration& calibration,
                                       const PropagatorOptions& options,
                                       PreintegrationStats* stats) {
  if (samples.empty()) throw Error("IMU preintegration: no IMU samples");
  if (!(t_j > t_i)) {
    throw Error("IMU preintegration: the interval [" + ToString(t_i) + ", " + ToString(t_j) +
                "] s is empty");
  }
  const double scale = options.noise_scale;
  ImuPreintegration result(b_g, b_a, calibration.imu_noise.gyro_noise_density * scale,
                           calibration.imu_noise.accel_noise_density * scale);
  const double period = 1.0 / calibration.imu_rate;
  const double max_gap = options.max_imu_gap_periods * period;
  PreintegrationStats local;
  PreintegrationStats& s = stats ? *stats : local;
  // One sample interval [a.t, b.t] (a = b: a held sample), cut to [t_i, t_j].
  const auto segment = [&](const sensor::ImuSample& a, const sensor::ImuSample& b, double from,
                           double to) {
    from = std::max(from, t_i);
    to = std::min(to, t_j);
    const double length = to - from;
    if (!(length > 0.0)) return;
    const double span = std::max(b.t - a.t, length);
    const bool gap = span > max_gap;
    if (gap) {
      if (options.gap_policy == ImuGapPolicy::kError) {
        throw Error("IMU gap: no sample between t = " + ToString(from) +
                    " s and t = " + ToString(to) + " s (more than max_imu_gap_periods · period = " +
                    ToString(max_gap) + " s); gap_policy is 'error'");
      }
      ++s.gaps;
      s.longest_gap = std::max(s.longest_gap, span);
    }
    const double inflation = gap ? options.gap_noise_inflation : 1.0;
    const int steps = std::max(1, static_cast<int>(std::ceil(length / period - 1e-6)));
    for (int k = 0; k < steps; ++k) {
      const double s0 = from + length * k / steps;
      const double s1 = k + 1 == steps ? to : from + length * (k + 1) / steps;
      result.Integrate(InputAt(a, b, s0), InputAt(a, b, s1), s1 - s0, inflation);
    }
  };
  // The samples bracketing [t_i, t_j]: from the last one at or before t_i.
  auto first = std::upper_bound(samples.begin(), samples.end(), t_i,
                                [](double t, const sensor::ImuSample& x) { return t < x.t; });
  if (first != samples.begin()) --first;
  if (t_i < samples.front().t) {
    ++s.extrapolations;
    segment(samples.front(), samples.front(), t_i, samples.front().t);
  }
  for (auto it = first; it + 1 != samples.end() && it->t < t_j; ++it) {
    segment(*it, *(it + 1), it->t, (it + 1)->t);
  }
  if (t_j > samples.back().t) {
    ++s.extrapolations;
    segment(samples.back(), samples.back(), std::max(t_i, samples.back().t), t_j);
  }
  return result;
}

}  // namespace oat::estimation
