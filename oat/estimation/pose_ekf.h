#pragma once

/// An EKF on the IMU state and T_IC with the paper's pose-sensor measurement (docs/math.md
/// §1): a sensor reporting the left camera's pose in W,
///
///     h(x) = [ p_WI + R_WI p_IC ;  q_WI ⊗ q_IC ],    z = (p_WC, q_WC),
///     q_WC = h_q ⊗ Exp(n_θ),  p_WC = h_p + n_p,  n_p ~ N(0, σ_p² I), n_θ ~ N(0, σ_θ² I),
///
/// with σ_p, σ_θ the calibration's pose_position_noise and pose_orientation_noise. The
/// residual lives on the manifold: r = [z_p − h_p ; Log(h_q⁻¹ ⊗ z_q)], and
///
///     r(x ⊞ δ) ≈ r − H δ,   H = [ I  −R_WI [p_IC]×  0 0 0  R_WI  0 ;
///                                 0  J_l⁻¹(r_θ) R_ICᵀ  0 0 0  0  J_l⁻¹(r_θ) ],
///
/// J_l⁻¹ the inverse left Jacobian of SO(3) (≈ I for small residuals). Propagation is the
/// MSCKF's (propagator.h), without FEJ (a pose sensor makes every direction observable).
/// The state has no clones; the streaming rules are the filter driver's (filter_driver.h).

#include <string>
#include <string_view>
#include <vector>

#include "oat/estimation/estimate.h"
#include "oat/estimation/filter_driver.h"
#include "oat/estimation/propagator.h"
#include "oat/estimation/state.h"
#include "oat/sensor/dataset.h"

namespace oat::estimation {

struct PoseEkfOptions {
  /// Estimate T_IC online; off: T_IC fixed at the initial value.
  bool calibrate_extrinsics = true;
  /// Mahalanobis gate on each 6-dof residual: a pose whose r Sᵀ⁻¹ r exceeds the χ²(6)
  /// quantile at chi2_confidence is rejected (counted in PoseEkfSummary::rejected_chi2). On
  /// by default since issue 28: one pose 50 m off, let in, left the filter 3.9 m wrong while
  /// it claimed σ = 2.6 mm. At 0.999 it drops one good pose in a thousand. Off: every pose
  /// is used.
  bool chi2_gate = true;
  double chi2_confidence = 0.999;
  /// The σ the filter assumes are the calibration's pose noise times this.
  double noise_scale = 1.0;
  PriorStdDevs prior;
  PropagatorOptions propagation;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("calibrate_extrinsics", &calibrate_extrinsics);
    a->Visit("chi2_gate", &chi2_gate);
    a->Visit("chi2_confidence", &chi2_confidence);
    a->Visit("noise_scale", &noise_scale);
    a->Visit("prior", &prior);
    a->Visit("propagation", &propagation);
  }
  void Validate() const;
};

struct PoseEkfSummary : FilterSummary {
  long rejected_chi2 = 0;

  std::string BriefReport() const;
};

/// The residual r and its Jacobian H (header comment) of a pose measurement, over the 21
/// tangent dimensions [IMU, T_IC].
void PoseResidual(const ImuState& imu, const sensor::RigidTransform& T_IC,
                  const sensor::PoseMeasurement& z, Eigen::Matrix<double, 6, 1>* r,
                  Eigen::Matrix<double, 6, kEstimateDim>* H);

/// The inverse of the left Jacobian of SO(3), J_l⁻¹(φ) = I − ½[φ]× + (1/θ² − (1 + cos θ) /
/// (2θ sin θ)) [φ]×², θ = ‖φ‖.
Eigen::Matrix3d InverseLeftJacobian(const Eigen::Vector3d& phi);

/// The filter driver's updater for pose measurements (filter_driver.h): the χ² gate (on by
/// default) and the EKF update of the header comment.
class PoseUpdater {
 public:
  using Options = PoseEkfOptions;
  using Measurement = sensor::PoseMeasurement;
  using Summary = PoseEkfSummary;
  static constexpr std::string_view kFilterName = "pose EKF";
  static constexpr std::string_view kMeasurementName = "pose";

  /// Throws Error for a non-positive pose noise σ (calibration and options are valid).
  PoseUpdater(const sensor::Calibration& calibration, const PoseEkfOptions& options);

  bool first_estimates_jacobians() const { return false; }
  /// Throws Error for a non-finite value or a non-unit quaternion.
  void Check(const sensor::PoseMeasurement& pose, const std::string& where) const;
  /// The pose's update, with `state` propagated to pose.t.
  void Update(const sensor::PoseMeasurement& pose, State* state, PoseEkfSummary* summary);

 private:
  double sigma_p_, sigma_q_;
  bool chi2_gate_;
  double gate_;
};

extern template class FilterDriver<PoseUpdater>;

/// The pose EKF: the filter driver with the pose updater, fed poses by AddPose.
class PoseEkf : public FilterDriver<PoseUpdater> {
 public:
  using FilterDriver::FilterDriver;

  void AddPose(const sensor::PoseMeasurement& pose) { AddMeasurement(pose); }
};

/// Runs the pose EKF over a pose-mode dataset. Throws Error for a stereo dataset, no IMU
/// samples, or bad values.
std::vector<EstimateSample> RunPoseEkf(const sensor::Dataset& dataset,
                                       const PoseEkfOptions& options, const InitialState& initial,
                                       PoseEkfSummary* summary = nullptr,
                                       const FilterProgress& progress = {});

}  // namespace oat::estimation
