#pragma once

/// The batch estimator (batch_estimator.h) as a chain of named steps that RunBatch runs and
/// that are tested one by one (docs/estimation.md, "The batch estimator"):
///
/// 0. CheckInputs: the options, the calibration, the sensor, the IMU samples, and every σ
///    the residuals are divided by.
/// 1. SelectFrames: the feature frames at or after the initial time, at least two, within
///    kMaxBatchFrames and kMaxBatchObservations.
/// 2. PreintegrateFrames: the IMU preintegration between consecutive frames at zero biases,
///    and which intervals hold an IMU gap.
/// 3. BuildTracks: each landmark's observations by frame index, duplicates dropped.
/// 4. FirstFrameState and InitialiseStates: every frame's state, T_IC and t_d, from the initial
///    state by IMU integration, or from the MSCKF's estimates.
/// 5. TriangulateLandmarks: each track's p_W from the initial camera poses; a track that
///    triangulation rejects is left out and counted.
/// 6. BatchProblem, AddPriors, AddImuFactors, AddReprojections: the Ceres problem — its
///    parameter blocks, residual blocks and Schur elimination ordering.
/// 7. SolveProblem: Levenberg–Marquardt, its outcome in the summary.
/// 8. ComputeCovariances: each frame's 22 × 22 marginal covariance, or the rank-deficient
///    status with every entry NaN.
/// 9. ExtractEstimates: one EstimateSample per frame, checked finite.
///
/// Each step that reports fills the BatchSummary fields named in its comment and appends
/// its warnings, in the order above. Internal: it includes Ceres, which only
/// batch_estimator.cc and the tests link.

#include <ceres/loss_function.h>
#include <ceres/ordered_groups.h>
#include <ceres/problem.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "oat/estimation/batch_estimator.h"
#include "oat/estimation/batch_residuals.h"
#include "oat/estimation/estimate.h"
#include "oat/estimation/preintegration.h"
#include "oat/sensor/dataset.h"

namespace oat::estimation::batch {

/// Every parameter block in one allocation, in the layout of batch_residuals.h: per frame
/// the pose and the speed and biases, then T_IC and t_d (in a last frame's pose and speed
/// and biases), then the landmarks. One
/// allocation, because Ceres orders blocks by address (within an elimination group, and in
/// the covariance's columns): separate ones would be ordered differently from run to run,
/// and so would the sums over them (TheSameInputGivesTheSameBits).
class Parameters {
 public:
  static constexpr int kFrameSize = kPoseSize + kSpeedBiasSize;

  /// Room for `frames` frames, T_IC and `landmarks` landmarks, all zero.
  Parameters(int frames, size_t landmarks)
      : frames_(frames),
        x_(static_cast<size_t>(frames + 1) * kFrameSize + kLandmarkSize * landmarks) {}

  int frames() const { return frames_; }
  double* pose(int k) { return &x_[static_cast<size_t>(k) * kFrameSize]; }
  double* sb(int k) { return pose(k) + kPoseSize; }
  double* extrinsic() { return pose(frames_); }
  double* time_offset() { return sb(frames_); }
  double* point(size_t i) {
    return &x_[static_cast<size_t>(frames_ + 1) * kFrameSize + kLandmarkSize * i];
  }

 private:
  int frames_;
  std::vector<double> x_;
};

/// Writes (p, q) into a pose block, q normalised.
void SetPose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, double* block);
/// A pose block's p and q (as stored, not normalised).
Eigen::Vector3d PositionOf(const double* block);
Eigen::Quaterniond RotationOf(const double* block);
/// Writes x into frame blocks: (p_WI, q_WI) into `pose`, (v_W, b_g, b_a) into `sb`.
void SetImuState(const ImuState& x, double* pose, double* sb);
ImuState GetImuState(const double* pose, const double* sb);

/// One feature observation, by frame index (into the frames of SelectFrames): its ideal
/// pixel of the left camera's K and σ_i (feature_model.h).
struct Observation {
  int frame = 0;
  int camera = 0;                                           ///< 0 = left (C0), 1 = right (C1)
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();          ///< [px]
  double sigma = 1.0;                                       ///< [px]
  std::optional<Eigen::Matrix2d> whitening = std::nullopt;  ///< W, WᵀW = Σ⁻¹ (else 1/σ)
  /// [px] the measured (distorted) pixel's v, the sensor row a rolling shutter exposes it in
  double row = 0.0;
};

/// Each landmark's observations in frame order, by landmark id.
using Tracks = std::map<std::uint64_t, std::vector<Observation>>;

/// A landmark in the problem: its id and p_W [m], its initial value.
struct Landmark {
  std::uint64_t id = 0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
};

/// The preintegrations between consecutive frames: entry k is frame k to k + 1.
struct FrameIntervals {
  std::vector<ImuPreintegration> preintegrations;  ///< at zero biases (the prior's mean)
  std::vector<bool> has_gap;                       ///< an IMU gap within the interval
};

/// Step 0: throws Error, as RunBatch documents, for invalid options or calibration, a
/// sensor other than stereo, no IMU samples, kMsckf without `msckf_estimates`, or a σ ≤ 0
/// the residuals are weighted by (camera.pixel_noise, the four imu noise figures, and the
/// extrinsics' prior σ when calibrate_extrinsics is on), naming the field and its value.
void CheckInputs(const sensor::Dataset& dataset, const BatchOptions& options,
                 const std::vector<EstimateSample>* msckf_estimates);

/// Step 1: the frames of `dataset` at or after t0 [s], in their order. Throws Error if
/// there are fewer than two, more than kMaxBatchFrames, or more than kMaxBatchObservations
/// feature observations in them.
std::vector<const sensor::FeatureFrame*> SelectFrames(const sensor::Dataset& dataset, double t0);

/// Step 2: the preintegration of `imu` over each interval between consecutive `frames`
/// (PreintegrateInterval at zero biases). Throws Error if the frame times do not increase.
/// Fills summary->imu_gaps and longest_imu_gap [s]; warns of intervals reaching past the
/// samples, then of gaps.
FrameIntervals PreintegrateFrames(const std::vector<sensor::ImuSample>& imu,
                                  const std::vector<const sensor::FeatureFrame*>& frames,
                                  const sensor::Calibration& rig, const PropagatorOptions& options,
                                  BatchSummary* summary);

/// Step 3: the tracks of `frames`, each frame checked (CheckFeatureFrame), each pixel
/// through the front end (FeatureModel::Ideal) with the left camera's angular velocity
/// omega_C[k] at frame k (empty: zero, as when blur-aware weighting is off). A second
/// observation of one landmark by one camera in one frame is dropped, the first kept, and
/// counted in summary->duplicate_observations (with a warning if any); observations left
/// out as blurred are counted in a warning.
Tracks BuildTracks(const std::vector<const sensor::FeatureFrame*>& frames,
                   const FeatureModel& front_end, const std::vector<Eigen::Vector3d>& omega_C,
                   BatchSummary* summary);
/// Step 3's ω_C per frame for the blur-aware weighting: R_ICᵀ (GyroAt(imu, t_k) − b_g).
std::vector<Eigen::Vector3d> FrameAngularVelocities(
    const std::vector<sensor::ImuSample>& imu,
    const std::vector<const sensor::FeatureFrame*>& frames, const Eigen::Quaterniond& q_IC,
    const Eigen::Vector3d& b_g);

/// Step 4a: the state at the first frame, at time t_first ≥ initial.t [s]: initial.imu
/// itself at t_first = initial.t (as InitialStateFromGroundTruth gives), else propagated
/// there with the initial biases. The first-frame prior is centred on it.
ImuState FirstFrameState(const std::vector<sensor::ImuSample>& imu, const InitialState& initial,
                         double t_first, const sensor::Calibration& rig,
                         const PropagatorOptions& options);

/// Step 4b: writes every frame's state, T_IC and t_d into `params`. Frame 0 is `first`,
/// frame k + 1 is frame k's predicted over intervals.preintegrations[k]; T_IC is
/// initial.T_IC; t_d is `time_offset` [s] (the rig's TimeOffset(), whatever the
/// initialisation).
/// With kMsckf, a frame with an MSCKF estimate at exactly its time takes that estimate
/// instead (and the next frames are predicted from it), and T_IC is the last estimate's
/// when calibrate_extrinsics is on (held, T_IC stays at initial.T_IC).
void InitialiseStates(const ImuState& first, const FrameIntervals& intervals,
                      const std::vector<const sensor::FeatureFrame*>& frames,
                      const InitialState& initial, double time_offset, const BatchOptions& options,
                      const std::vector<EstimateSample>* msckf_estimates, Parameters* params);

/// Step 5: each track triangulated (Triangulate) from its camera poses T_WI · T_IC (·
/// T_C0C1 for the right camera) in `params`, in id order. Fills summary->landmarks and
/// landmarks_rejected; throws Error if every track is rejected.
std::vector<Landmark> TriangulateLandmarks(const Tracks& tracks, const sensor::Calibration& rig,
                                           const TriangulationOptions& options, Parameters* params,
                                           BatchSummary* summary);

/// Step 6: the Ceres problem over `params`, with what must outlive it (the pose manifold
/// and the robust loss, which it does not own) and the Schur elimination ordering. The
/// constructor adds each frame's pose (PoseManifold) and speed-and-bias block and T_IC
/// (constant unless calibrate_extrinsics), and t_d unless it is held at exactly 0 (then
/// constant unless calibrate_time_offset), all in the second elimination group; the Add*
/// steps add the residual blocks, AddReprojections the landmarks (the first group). Reads
/// t_d's value from `params` (InitialiseStates). With rolling_shutter, `line_time` [s] is
/// the rig's t_r (> 0, checked by RunBatch) and the problem has the t_d block (constant
/// unless calibrate_time_offset, even at 0): each row's reprojection is time-shifted.
class BatchProblem {
 public:
  BatchProblem(const BatchOptions& options, Parameters* params, double line_time = 0.0);
  BatchProblem(const BatchProblem&) = delete;
  BatchProblem& operator=(const BatchProblem&) = delete;

  ceres::Problem& problem() { return problem_; }
  const std::shared_ptr<ceres::ParameterBlockOrdering>& ordering() const { return ordering_; }
  /// The reprojections' loss, null for RobustLoss::kNone.
  ceres::LossFunction* loss() const { return loss_.get(); }
  /// Whether the problem has the t_d block (its reprojections are then time-shifted).
  bool has_time_offset() const { return has_time_offset_; }
  /// [s] the per-row time t_r the reprojections add (0 without rolling_shutter).
  double line_time() const { return line_time_; }

 private:
  PoseManifold pose_manifold_;
  std::unique_ptr<ceres::LossFunction> loss_;
  ceres::Problem problem_;
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering_;
  bool has_time_offset_ = false;
  double line_time_ = 0.0;
};

/// Step 6, priors: the first frame's pose (PosePriorFactor, σ prior.position [m] and
/// prior.orientation [rad]) and speed and biases (SpeedBiasPriorFactor) around `first`,
/// and, with calibrate_extrinsics, T_IC around T_IC_prior (σ rig.prior_std_p_IC,
/// prior_std_q_IC), and, with calibrate_time_offset, t_d around rig.TimeOffset() (σ
/// TimeOffsetPriorStd(); TimeOffsetPriorFactor). Two residual blocks, one more with each.
void AddPriors(const ImuState& first, const sensor::RigidTransform& T_IC_prior,
               const sensor::Calibration& rig, const BatchOptions& options, Parameters* params,
               BatchProblem* problem);

/// Step 6, IMU: per interval k an ImuFactor and a BiasRandomWalkFactor between frames k
/// and k + 1: 2 (frames − 1) residual blocks. The random walks' σ is the rig's times
/// noise_scale, and times √gap_noise_inflation across an IMU gap (the propagator's rule).
void AddImuFactors(const FrameIntervals& intervals, const sensor::Calibration& rig,
                   const PropagatorOptions& options, Parameters* params, BatchProblem* problem);

/// Step 6, reprojections: writes landmark i's p_W into params->point(i) and adds a
/// ReprojectionFactor (the observation's σ_i [px], step 3, under the problem's loss) for
/// each observation of its track, or, when the problem has t_d, a
/// TimeShiftedReprojectionFactor with gyro[k], the gyroscope's reading at frame k
/// (FrameGyroReadings; unread without t_d), shifted by the row's time row · line_time()
/// besides t_d (rolling_shutter). Returns the number added, Σ over `landmarks` of
/// their tracks' lengths. Throws Error if the problem has t_d and gyro is not one per frame.
long AddReprojections(const Tracks& tracks, const std::vector<Landmark>& landmarks,
                      const sensor::Calibration& rig, const std::vector<Eigen::Vector3d>& gyro,
                      Parameters* params, BatchProblem* problem);
/// Step 6's gyroscope reading [rad/s] at each frame's stamp (GyroAt: linear between samples).
std::vector<Eigen::Vector3d> FrameGyroReadings(
    const std::vector<sensor::ImuSample>& imu,
    const std::vector<const sensor::FeatureFrame*>& frames);

/// Step 7: solves `problem` by Levenberg–Marquardt with the Schur complement (its ordering),
/// within options' iterations and tolerances. Fills summary->iterations, initial_cost,
/// final_cost, termination, message, solve_time [s] and converged, and warns if not
/// converged. Throws Error if Ceres refuses the options, the solve fails or its cost is
/// not finite.
void SolveProblem(const BatchOptions& options, BatchProblem* problem, BatchSummary* summary);

/// Step 8: each frame's marginal covariance in the tangent order of estimate.h — pose
/// [δp δθ], speed and biases [δv δb_g δb_a], T_IC [δp_IC δθ_IC] (zero rows and columns
/// without calibrate_extrinsics), t_d [δt_d] (zero row and column without
/// calibrate_time_offset) — symmetrised, at the current `params`. Fills
/// summary->covariance and covariance_time [s]: kSkipped (every entry zero) without
/// options.covariance; kRankDeficient (every entry NaN, and a warning) if
/// ceres::Covariance refuses the information matrix; else kComputed.
std::vector<EstimateCovariance> ComputeCovariances(const BatchOptions& options, Parameters* params,
                                                   BatchProblem* problem, BatchSummary* summary);

/// Step 9: frame k's estimate from `params` at frames[k]->t: its state, T_IC and t_d, the
/// quaternions normalised, and covariances[k]. Throws Error if a position, velocity, p_IC
/// or t_d is not finite, or a covariance entry is unless `covariance` is kRankDeficient.
std::vector<EstimateSample> ExtractEstimates(const std::vector<const sensor::FeatureFrame*>& frames,
                                             Parameters* params,
                                             const std::vector<EstimateCovariance>& covariances,
                                             BatchCovariance covariance);

}  // namespace oat::estimation::batch
