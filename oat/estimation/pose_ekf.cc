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
         " rejected by chi2), " + BriefCounts();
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

PoseUpdater::PoseUpdater(const sensor::Calibration& calibration, const PoseEkfOptions& options)
    : sigma_p_(PositiveNoise("pose_sensor.position_noise", calibration.pose_position_noise,
                             options.noise_scale)),
      sigma_q_(PositiveNoise("pose_sensor.orientation_noise", calibration.pose_orientation_noise,
                             options.noise_scale)),
      chi2_gate_(options.chi2_gate),
      gate_(ChiSquaredQuantile(options.chi2_confidence, 6)) {}

void PoseUpdater::Check(const sensor::PoseMeasurement& pose, const std::string& where) const {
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
}

void PoseUpdater::Update(const sensor::PoseMeasurement& pose, State* state,
                         PoseEkfSummary* summary) {
  Eigen::Matrix<double, 6, 1> r;
  Eigen::Matrix<double, 6, kEstimateDim> H21;
  PoseResidual(state->imu, state->T_IC, pose, &r, &H21);
  const int n = state->dim();  // 15 or 21
  const Eigen::Matrix<double, 6, 1> inv_sigma =
      (Eigen::Matrix<double, 6, 1>() << Eigen::Vector3d::Constant(1.0 / sigma_p_),
       Eigen::Vector3d::Constant(1.0 / sigma_q_))
          .finished();
  const Eigen::MatrixXd H = inv_sigma.asDiagonal() * H21.leftCols(n);
  const Eigen::VectorXd rw = inv_sigma.asDiagonal() * r;
  if (chi2_gate_ && !(WhitenedChi2(H, rw, 0, *state) <= gate_)) {
    ++summary->rejected_chi2;
    return;
  }
  if (WhitenedEkfUpdate(H, rw, 0, state)) {
    ++summary->updates;
  } else {
    ++summary->updates_rejected;
    summary->Warn("pose at t = " + ToString(pose.t) +
                  ": update refused (non-finite or negative variance)");
  }
}

template class FilterDriver<PoseUpdater>;

std::vector<EstimateSample> RunPoseEkf(const sensor::Dataset& dataset,
                                       const PoseEkfOptions& options, const InitialState& initial,
                                       PoseEkfSummary* summary, const FilterProgress& progress) {
  CheckDatasetFor(dataset, sensor::SensorMode::kPose, "pose EKF", "RunPoseEkf",
                  "use RunMsckf for stereo data");
  return RunFilter<PoseEkf>(dataset, options, initial, dataset.poses, summary, progress);
}

}  // namespace oat::estimation
