#include "oat/estimation/state.h"

#include <cmath>
#include <string>

#include "oat/common/error.h"
#include "oat/common/so3.h"

namespace oat::estimation {

State::State(const InitialState& initial, const PriorStdDevs& prior, double prior_std_p_IC,
             double prior_std_q_IC, bool calibrate_extrinsics, const TimeOffsetSetup& time_offset)
    : t(initial.t),
      t_d(time_offset.value),
      calibrate_extrinsics_(calibrate_extrinsics),
      calibrate_time_offset_(time_offset.calibrate) {
  // The rig's validation refuses these already; a state built by hand is checked too, since
  // a non-finite t_d would move every frame's time.
  if (!(std::abs(time_offset.value) <= sensor::kMaxTimeOffset)) {
    ThrowFieldError("camera.timeshift_cam_imu", time_offset.value,
                    "must be a finite number in [-" + ToString(sensor::kMaxTimeOffset) + ", " +
                        ToString(sensor::kMaxTimeOffset) + "] s");
  }
  if (time_offset.calibrate && !(time_offset.prior_std >= sensor::kMinTimeOffsetStd &&
                                 time_offset.prior_std <= sensor::kMaxTimeOffset)) {
    ThrowFieldError("camera.timeshift_prior_std", time_offset.prior_std,
                    "must be in [" + ToString(sensor::kMinTimeOffsetStd) + ", " +
                        ToString(sensor::kMaxTimeOffset) +
                        "] s to calibrate the time offset (to hold it fixed, leave "
                        "calibrate_time_offset off)");
  }
  if (calibrate_extrinsics) {
    // A zero σ fixes T_IC: the filter would refuse every correction of it and report a NEES
    // of 0 (docs/estimation.md); fixing it is --fixed-extrinsics' job.
    for (const auto& [field, value] : {std::pair{"extrinsics.prior_std_p_IC", prior_std_p_IC},
                                       std::pair{"extrinsics.prior_std_q_IC", prior_std_q_IC}}) {
      if (!(value > 0.0 && std::isfinite(value))) {
        ThrowFieldError(field, value,
                        "must be > 0 to calibrate the extrinsics (to hold them fixed, use "
                        "calibrate_extrinsics: false / --fixed-extrinsics)");
      }
    }
  }
  imu = initial.imu;
  imu.q_WI.normalize();
  imu_fej = imu;
  T_IC = initial.T_IC;
  T_IC.q.normalize();
  const int n = kImuDim + (calibrate_extrinsics ? kExtrinsicDim : 0);
  Eigen::VectorXd sigma(clones_offset());
  sigma.head(n) = prior.WithExtrinsics(prior_std_p_IC, prior_std_q_IC).head(n);
  if (calibrate_time_offset_) sigma[time_offset_offset()] = time_offset.prior_std;
  P = sigma.array().square().matrix().asDiagonal();
}

void State::AugmentClone(std::uint64_t frame, const Eigen::Vector3d& omega_I) {
  Clone c;
  c.t = t;
  c.frame = frame;
  c.p_WI = imu.p_WI;
  c.q_WI = imu.q_WI;
  c.p_WI_fej = imu_fej.p_WI;
  c.q_WI_fej = imu_fej.q_WI;
  c.v_W = imu.v_W;
  c.omega_I = omega_I;
  clones.push_back(c);
  const int n = dim();
  P.conservativeResize(n + kCloneDim, n + kCloneDim);
  // The clone's rows are the IMU pose rows (δp, δθ are the first 6 of the IMU block).
  P.block(n, 0, kCloneDim, n) = P.block(0, 0, kCloneDim, n);
  P.block(0, n, n, kCloneDim) = P.block(0, 0, n, kCloneDim);
  P.block<kCloneDim, kCloneDim>(n, n) = P.block<kCloneDim, kCloneDim>(0, 0);
  if (calibrate_time_offset_) {
    // The clone's error gains J δt_d (header): first its columns, P_·c += P_·td Jᵀ over all
    // n + 6 rows, then its rows, P_c· += J P_td·, with P_td,c already updated, which adds
    // J P_td,pose + J σ_td² Jᵀ to P_cc: together A P Aᵀ for A = [I_pose | J on t_d].
    Eigen::Matrix<double, kCloneDim, 1> J;
    J << imu.v_W, omega_I;
    const int o = time_offset_offset();
    P.block(0, n, n + kCloneDim, kCloneDim) += P.block(0, o, n + kCloneDim, 1) * J.transpose();
    P.block(n, 0, kCloneDim, n + kCloneDim) += J * P.block(o, 0, 1, n + kCloneDim);
    // P_cc's two halves summed in different orders: equal to rounding, made equal bit for bit.
    const Eigen::Matrix<double, kCloneDim, kCloneDim> P_cc = P.block<kCloneDim, kCloneDim>(n, n);
    P.block<kCloneDim, kCloneDim>(n, n) = 0.5 * (P_cc + P_cc.transpose());
  }
}

void State::MarginalizeOldestClone() {
  if (clones.empty()) return;
  const int n = dim();
  const int c = clones_offset();
  const int tail = n - c - kCloneDim;
  // Shift the rows and columns after the oldest clone up and left by 6.
  P.block(c, 0, tail, n) = P.block(c + kCloneDim, 0, tail, n).eval();
  P.block(0, c, n, tail) = P.block(0, c + kCloneDim, n, tail).eval();
  P.conservativeResize(n - kCloneDim, n - kCloneDim);
  clones.pop_front();
}

void State::Correct(const Eigen::Ref<const Eigen::VectorXd>& dx) {
  imu.p_WI += dx.segment<3>(kImuP);
  imu.q_WI = (imu.q_WI * QuaternionExp<double>(dx.segment<3>(kImuTheta))).normalized();
  imu.v_W += dx.segment<3>(kImuV);
  imu.b_g += dx.segment<3>(kImuBg);
  imu.b_a += dx.segment<3>(kImuBa);
  if (calibrate_extrinsics_) {
    T_IC.p += dx.segment<3>(kImuDim);
    T_IC.q = (T_IC.q * QuaternionExp<double>(dx.segment<3>(kImuDim + 3))).normalized();
  }
  if (calibrate_time_offset_) t_d += dx[time_offset_offset()];
  for (int i = 0; i < num_clones(); ++i) {
    const int o = clone_offset(i);
    clones[i].p_WI += dx.segment<3>(o);
    clones[i].q_WI = (clones[i].q_WI * QuaternionExp<double>(dx.segment<3>(o + 3))).normalized();
  }
}

void State::Symmetrize() { P = 0.5 * (P + P.transpose()).eval(); }

bool State::IsFinite() const {
  const auto finite = [](const auto& m) { return m.allFinite(); };
  if (!finite(imu.p_WI) || !finite(imu.q_WI.coeffs()) || !finite(imu.v_W) || !finite(imu.b_g) ||
      !finite(imu.b_a) || !finite(T_IC.p) || !finite(T_IC.q.coeffs()) || !std::isfinite(t_d) ||
      !finite(P)) {
    return false;
  }
  for (const Clone& c : clones) {
    if (!finite(c.p_WI) || !finite(c.q_WI.coeffs())) return false;
  }
  return true;
}

EstimateCovariance State::MarginalCovariance() const {
  EstimateCovariance C = EstimateCovariance::Zero();
  const int n = calibrate_extrinsics_ ? kImuDim + kExtrinsicDim : kImuDim;
  C.topLeftCorner(n, n) = P.topLeftCorner(n, n);
  if (calibrate_time_offset_) {
    const int o = time_offset_offset();  // 21, or 15 without the extrinsic
    C(kOffsetTimeOffset, kOffsetTimeOffset) = P(o, o);
    C.block(kOffsetTimeOffset, 0, 1, n) = P.block(o, 0, 1, n);
    C.block(0, kOffsetTimeOffset, n, 1) = P.block(0, o, n, 1);
  }
  return C;
}

EstimateSample State::Estimate() const {
  EstimateSample e;
  e.t = t;
  e.p_WI = imu.p_WI;
  e.q_WI = imu.q_WI;
  e.v_W = imu.v_W;
  e.b_g = imu.b_g;
  e.b_a = imu.b_a;
  e.p_IC = T_IC.p;
  e.q_IC = T_IC.q;
  e.t_d = t_d;
  e.covariance = MarginalCovariance();
  return e;
}

}  // namespace oat::estimation
