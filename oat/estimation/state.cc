#include "oat/estimation/state.h"

#include <string>

#include "oat/common/error.h"
#include "oat/common/so3.h"

namespace oat::estimation {

State::State(const InitialState& initial, const PriorStdDevs& prior, double prior_std_p_IC,
             double prior_std_q_IC, bool calibrate_extrinsics)
    : t(initial.t), calibrate_extrinsics_(calibrate_extrinsics) {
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
  const Eigen::VectorXd sigma = prior.WithExtrinsics(prior_std_p_IC, prior_std_q_IC).head(n);
  P = sigma.array().square().matrix().asDiagonal();
}

void State::AugmentClone(std::uint64_t frame) {
  Clone c;
  c.t = t;
  c.frame = frame;
  c.p_WI = imu.p_WI;
  c.q_WI = imu.q_WI;
  c.p_WI_fej = imu_fej.p_WI;
  c.q_WI_fej = imu_fej.q_WI;
  clones.push_back(c);
  const int n = dim();
  P.conservativeResize(n + kCloneDim, n + kCloneDim);
  // The clone's rows are the IMU pose rows (δp, δθ are the first 6 of the IMU block).
  P.block(n, 0, kCloneDim, n) = P.block(0, 0, kCloneDim, n);
  P.block(0, n, n, kCloneDim) = P.block(0, 0, n, kCloneDim);
  P.block<kCloneDim, kCloneDim>(n, n) = P.block<kCloneDim, kCloneDim>(0, 0);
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
      !finite(imu.b_a) || !finite(T_IC.p) || !finite(T_IC.q.coeffs()) || !finite(P)) {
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
  e.covariance = MarginalCovariance();
  return e;
}

}  // namespace oat::estimation
