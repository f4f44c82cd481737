#include "oat/estimation/pose_ekf.h"

#include <cmath>

#include "oat/common/error.h"
#include "oat/common/so3.h"
#include "oat/estimation/chi_squared.h"
#include "oat/estimation/updater.h"

namespace oat::estimation {
namespace {

double PositiveNoise(const std::string& field, double value, double scale) {
  const double sigma = value * scale;
  if (!(sigma > 0.0)) ThrowFieldError(field, value, "the pose EKF needs a positive σ");
  return sigma;
}

const sensor::Calibration& Validated(const sensor::Calibration& calibration,
                                     const PoseEkfOptions& options) {
  calibration.Validate();
  options.Validate();
  return calibration;
}

}  // namespace

void PoseEkfOptions::Validate() const {
  if (!(chi2_confidence > 0.0 && chi2_confidence < 1.0))
    ThrowFieldError("chi2_confidence", chi2_confidence, "must be in (0, 1)");
  CheckPositive("noise_scale", noise_scale);
  prior.Validate("prior");
  propagation.Validate("propagation");
}

std::string PoseEkfSummary::BriefReport() const {
  return "pose EKF: " + std::to_string(measurements_processed) + " poses (" +
         std::to_string(measurements_skipped) + " skipped, " + std::to_string(rejected_chi2) +
         " rejected by chi2), " + std::to_string(updates) + " updates (" +
         std::to_string(updates_rejected) + " refused), " + std::to_string(imu_gaps) +
         " IMU gaps, " + std::to_string(warnings.size()) + " warnings";
}

Eigen::Matrix3d InverseLeftJacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d W = Skew(phi);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 12.0;
  const double c =
      1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W;
}

void PoseResidual(const ImuState& imu, const sensor::RigidTransform& T_IC,
                  const sensor::PoseMeasurement& z, Eigen::Matrix<double, 6, 1>* r,
                  Eigen::Matrix<double, 6, kEstimateDim>* H) {
  const Eigen::Matrix3d R_WI = imu.q_WI.toRotationMatrix();
  const Eigen::Quaterniond h_q = imu.q_WI * T_IC.q;
  r->head<3>() = z.p_WC - (imu.p_WI + R_WI * T_IC.p);
  r->tail<3>() = QuaternionLog<double>(h_q.conjugate() * z.q_WC);
  if (H == nullptr) return;
  const Eigen::Matrix3d Jinv = InverseLeftJacobian(r->tail<3>());
  H->setZero();
  H->block<3, 3>(0, kOffsetP) = Eigen::Matrix3d::Identity();
  H->block<3, 3>(0, kOffsetTheta) = -R_WI * Skew(T_IC.p);
  H->block<3, 3>(0, kOffsetPic) = R_WI;
  H->block<3, 3>(3, kOffsetTheta) = Jinv * T_IC.q.toRotationMatrix().transpose();
  H->block<3, 3>(3, kOffsetThetaIc) = Jinv;
}

PoseEkf::PoseEkf(const sensor::Calibration& calibration, const PoseEkfOptions& options,
                 const InitialState& initial)
    : options_(options),
      sigma_p_(PositiveNoise("pose_sensor.position_noise",
                             Validated(calibration, options).pose_position_noise,
                             options.noise_scale)),
      sigma_q_(PositiveNoise("pose_sensor.orientation_noise", calibration.pose_orientation_noise,
                             options.noise_scale)),
      state_(initial, options.prior, calibration.prior_std_p_IC, calibration.prior_std_q_IC,
             options.calibrate_extrinsics),
      propagator_(calibration, options.propagation, /*first_estimates_jacobians=*/false) {
  if (!state_.IsFinite()) throw Error("pose EKF: the initial state is not finite");
  gate_ = ChiSquaredQuantile(options.chi2_confidence, 6);
}

void PoseEkf::AddImu(const sensor::ImuSample& sample) {
  propagator_.AddImu(sample);
  ProcessReady(false);
}

void PoseEkf::AddPose(const sensor::PoseMeasurement& pose) {
  const std::string where =
      "pose " + std::to_string(poses_added_) + " (t = " + ToString(pose.t) + ")";
  if (!std::isfinite(pose.t)) ThrowFieldError(where + ": t", pose.t, "must be a finite number");
  if (!(pose.t > last_pose_t_)) {
    throw Error(where + ": timestamps out of order: t = " + ToString(pose.t) +
                " must be greater than the previous pose's t = " + ToString(last_pose_t_));
  }
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(pose.p_WC[i]))
      ThrowFieldError(where + ": p_WC." + "xyz"[i], pose.p_WC[i], "must be a finite number");
  }
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(pose.q_WC.coeffs()[i]))
      ThrowFieldError(where + ": q_WC." + "xyzw"[i], pose.q_WC.coeffs()[i],
                      "must be a finite number");
  }
  if (std::abs(pose.q_WC.norm() - 1.0) > 1e-6)
    ThrowFieldError(where + ": q_WC norm", pose.q_WC.norm(), "must be 1 (within 1e-6)");
  ++poses_added_;
  last_pose_t_ = pose.t;
  if (pose.t < state_.t) {
    ++summary_.measurements_skipped;
    return;
  }
  pending_.push_back(pose);
  ProcessReady(false);
}

void PoseEkf::Finish() { ProcessReady(true); }

void PoseEkf::ProcessReady(bool finishing) {
  while (pending_begin_ < pending_.size()) {
    const sensor::PoseMeasurement& pose = pending_[pending_begin_];
    if (!(finishing || pose.t <= state_.t || propagator_.Covers(pose.t))) break;
    propagator_.PropagateTo(pose.t, &state_);
    Process(pose);
    ++pending_begin_;
  }
  if (pending_begin_ == pending_.size()) {
    pending_.clear();
    pending_begin_ = 0;
  }
}

void PoseEkf::Process(const sensor::PoseMeasurement& pose) {
  Eigen::Matrix<double, 6, 1> r;
  Eigen::Matrix<double, 6, kEstimateDim> H21;
  PoseResidual(state_.imu, state_.T_IC, pose, &r, &H21);
  const int n = state_.dim();  // 15 or 21
  const Eigen::Matrix<double, 6, 1> inv_sigma =
      (Eigen::Matrix<double, 6, 1>() << Eigen::Vector3d::Constant(1.0 / sigma_p_),
       Eigen::Vector3d::Constant(1.0 / sigma_q_))
          .finished();
  const Eigen::MatrixXd H = inv_sigma.asDiagonal() * H21.leftCols(n);
  const Eigen::VectorXd rw = inv_sigma.asDiagonal() * r;
  bool accept = true;
  if (options_.chi2_gate) {
    accept = WhitenedChi2(H, rw, 0, state_) <= gate_;
    if (!accept) ++summary_.rejected_chi2;
  }
  if (accept) {
    if (WhitenedEkfUpdate(H, rw, 0, &state_)) {
      ++summary_.updates;
    } else {
      ++summary_.updates_rejected;
      if (summary_.warnings.size() < 100) {
        summary_.warnings.push_back("pose at t = " + ToString(pose.t) +
                                    ": update refused (non-finite or negative variance)");
      }
    }
  }
  ++summary_.measurements_processed;
  estimates_.push_back(state_.Estimate());
}

PoseEkfSummary PoseEkf::summary() const {
  PoseEkfSummary s = summary_;
  const PropagationStats& p = propagator_.stats();
  s.imu_samples = p.imu_samples;
  s.imu_gaps = p.gaps;
  s.longest_imu_gap = p.longest_gap;
  s.extrapolations = p.extrapolations;
  s.warnings.insert(s.warnings.begin(), p.warnings.begin(), p.warnings.end());
  return s;
}

std::vector<EstimateSample> RunPoseEkf(const sensor::Dataset& dataset,
                                       const PoseEkfOptions& options, const InitialState& initial,
                                       PoseEkfSummary* summary) {
  if (dataset.calibration.mode != sensor::SensorMode::kPose) {
    throw Error("RunPoseEkf: the dataset's sensor is '" +
                sensor::SensorModeName(dataset.calibration.mode) +
                "', the pose EKF needs 'pose' (use RunMsckf for stereo data)");
  }
  if (dataset.imu.empty()) throw Error("RunPoseEkf: the dataset has no IMU samples");
  PoseEkf filter(dataset.calibration, options, initial);
  std::size_t i = 0, k = 0;
  while (i < dataset.imu.size() || k < dataset.poses.size()) {
    if (k == dataset.poses.size() ||
        (i < dataset.imu.size() && dataset.imu[i].t <= dataset.poses[k].t)) {
      filter.AddImu(dataset.imu[i++]);
    } else {
      filter.AddPose(dataset.poses[k++]);
    }
  }
  filter.Finish();
  if (summary != nullptr) *summary = filter.summary();
  return filter.estimates();
}

}  // namespace oat::estimation
