#pragma once

/// Evaluation of estimates against ground truth, kept apart from the estimators (they
/// never see the truth). At each estimate time the truth is interpolated
/// (InterpolateGroundTruth: linear for positions, slerp for rotations) and compared:
///
///     position error     e_p = p̂_WI − p_WI                      [m]
///     orientation error  ‖Log(q_WIᵀ ⊗ q̂_WI)‖                    [rad]
///     extrinsic errors   e_pIC = p̂_IC − p_IC (per axis, norm),  ‖Log(q_ICᵀ ⊗ q̂_IC)‖
///
/// NEES with the estimator's own convention (truth = estimate ⊞ δ, right perturbation):
///
///     δ_pose = [p_WI − p̂_WI ; Log(q̂_WIᵀ ⊗ q_WI)],   NEES_pose = δᵀ P_pose⁻¹ δ   (6 dof)
///     δ_IC   = [p_IC − p̂_IC ; Log(q̂_ICᵀ ⊗ q_IC)],   NEES_IC   = δᵀ P_IC⁻¹ δ     (6 dof)
///
/// with P_pose, P_IC the (δp, δθ) and (δp_IC, δθ_IC) blocks of the reported covariance.
/// The time offset: e_td = t̂_d − t_d, with t_d the dataset's (camera_truth.csv's time_offset,
/// interpolated at the estimate's IMU time over t_true; 0 without that file, as the
/// simulator flies without one), and NEES_td = e_td² / P_td,td (1 dof) where t_d was
/// estimated (P_td,td > 0).
/// For a consistent filter each is χ²(6); over M independent runs the average lies in
/// AverageNeesBand(M, 6) (chi_squared.h) with 95 % probability.
///
/// The paper's Table I error is sum_squared_p_IC_error, Σ_k ‖e_pIC(t_k)‖² over the
/// estimates (at the camera rate).

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "oat/estimation/estimate.h"
#include "oat/sensor/dataset.h"

namespace oat::estimation {

struct ErrorSample {
  double t = 0.0;
  Eigen::Vector3d position_error = Eigen::Vector3d::Zero();  ///< p̂_WI − p_WI [m]
  double orientation_error = 0.0;                            ///< [rad]
  Eigen::Vector3d velocity_error = Eigen::Vector3d::Zero();  ///< v̂_W − v_W [m/s]
  Eigen::Vector3d p_IC_error = Eigen::Vector3d::Zero();      ///< p̂_IC − p_IC [m]
  double p_IC_error_norm = 0.0;                              ///< [m]
  double q_IC_error = 0.0;                                   ///< [rad]
  /// NaN when the estimate's covariance is not known (all NaN: the batch estimator's
  /// rank-deficient case); then has_nees_extrinsics is false too.
  double nees_pose = 0.0;
  /// False when the T_IC covariance block is not positive definite (T_IC not estimated).
  bool has_nees_extrinsics = false;
  double nees_extrinsics = 0.0;
  double t_d_error = 0.0;  ///< t̂_d − t_d [s]
  /// False when t_d was not estimated (its variance 0) or the covariance is not known.
  bool has_nees_t_d = false;
  double nees_t_d = 0.0;
};

struct EvaluationSummary {
  int samples = 0;
  double rms_position_error = 0.0;     ///< [m]
  double rms_orientation_error = 0.0;  ///< [rad]
  double final_position_error = 0.0;   ///< norm [m]
  Eigen::Vector3d final_p_IC_error = Eigen::Vector3d::Zero();
  double final_p_IC_error_norm = 0.0;   ///< [m]
  double final_q_IC_error = 0.0;        ///< [rad]
  double sum_squared_p_IC_error = 0.0;  ///< Σ_k ‖e_pIC‖² [m²] (the paper's Table I)
  double mean_nees_pose = 0.0;          ///< over the samples that have it (NaN if none)
  double mean_nees_extrinsics = 0.0;    ///< over the samples that have it
  double final_t_d_error = 0.0;         ///< t̂_d − t_d of the last estimate [s]
  /// Over the samples that have one; NaN when t_d was not estimated.
  double mean_nees_t_d = std::numeric_limits<double>::quiet_NaN();

  /// The record `oat.evaluate(...).summary` shows (Python's keys are these).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("samples", &samples);
    a->Visit("rms_position_error", &rms_position_error);
    a->Visit("rms_orientation_error", &rms_orientation_error);
    a->Visit("final_position_error", &final_position_error);
    a->Visit("final_p_IC_error", &final_p_IC_error);
    a->Visit("final_p_IC_error_norm", &final_p_IC_error_norm);
    a->Visit("final_q_IC_error", &final_q_IC_error);
    a->Visit("sum_squared_p_IC_error", &sum_squared_p_IC_error);
    a->Visit("mean_nees_pose", &mean_nees_pose);
    a->Visit("mean_nees_extrinsics", &mean_nees_extrinsics);
    a->Visit("final_t_d_error", &final_t_d_error);
    a->Visit("mean_nees_t_d", &mean_nees_t_d);
  }

  /// One line: RMS position and orientation error, final T_IC errors, Σ‖e_pIC‖², NEES; the
  /// final t_d error and its NEES where t_d was estimated.
  std::string BriefReport() const;
};

struct Evaluation {
  std::vector<ErrorSample> samples;
  EvaluationSummary summary;
};

/// δ with truth = estimate ⊞ δ for a pose: [p − p̂ ; Log(q̂ᵀ q)].
Eigen::Matrix<double, 6, 1> PoseTangentError(const Eigen::Vector3d& p_estimate,
                                             const Eigen::Quaterniond& q_estimate,
                                             const Eigen::Vector3d& p_true,
                                             const Eigen::Quaterniond& q_true);

/// δᵀ P⁻¹ δ (by LDLᵀ). Returns false if P is not positive definite.
bool Nees(const Eigen::Matrix<double, 6, 1>& error, const Eigen::Matrix<double, 6, 6>& covariance,
          double* nees);

/// The true time offset at IMU time t: `frame_truth`'s time_offset interpolated linearly over
/// t_true (the first's before it, the last's after it), 0 if `frame_truth` is empty.
double TrueTimeOffset(const std::vector<sensor::FrameTruth>& frame_truth, double t);

/// Errors of every estimate against `ground_truth`, the true extrinsic and the true time
/// offset of `frame_truth` (TrueTimeOffset). Throws Error if an estimate time lies outside
/// the ground truth's range.
Evaluation EvaluateEstimates(const std::vector<EstimateSample>& estimates,
                             const std::vector<sensor::GroundTruthSample>& ground_truth,
                             const sensor::RigidTransform& T_IC_true,
                             const std::vector<sensor::FrameTruth>& frame_truth = {});

/// The same, with the dataset's ground truth, calibration.T_IC_true and frame_truth (Error
/// without ground truth).
Evaluation EvaluateEstimates(const std::vector<EstimateSample>& estimates,
                             const sensor::Dataset& dataset);

/// CSV of the error samples: t,ex,ey,ez,e_theta,evx,evy,evz,epicx,epicy,epicz,epic,
/// e_theta_ic,nees_pose,nees_ic,etd,nees_td (the NEES empty when not available).
std::string ErrorsToCsv(const Evaluation& evaluation);
/// Writes ErrorsToCsv atomically.
void WriteErrors(const std::string& path, const Evaluation& evaluation);

}  // namespace oat::estimation
