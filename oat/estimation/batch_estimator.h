#pragma once

/// The batch visual-inertial estimator with IMU–camera extrinsic calibration: one nonlinear
/// least-squares problem over the whole recording, solved with Ceres (docs/estimation.md,
/// "The batch estimator"). It reads the same stereo datasets as the MSCKF and reports the
/// same EstimateSample rows, one per camera frame.
///
///     oat::estimation::BatchOptions options;   // IMU initialisation, no robust loss
///     oat::estimation::BatchSummary summary;
///     const auto estimates = oat::estimation::RunBatch(
///         dataset, options, oat::estimation::InitialStateFromGroundTruth(dataset), &summary);
///     if (!summary.converged) std::puts(summary.BriefReport().c_str());
///
/// Parameters (tangent order and right perturbations of estimate.h):
///   - per frame k: the pose (p_WI, q_WI) [7, tangent 6], and v_W, b_g, b_a [9];
///   - per landmark: its position p_W in the world [3] (not an inverse depth: the landmarks
///     are metres away, where stereo and the motion triangulate them well, and the Schur
///     complement eliminates 3 coordinates as cheaply as 3 inverse-depth ones);
///   - T_IC (p_IC, q_IC) [7, tangent 6], unless calibrate_extrinsics is off;
///   - the camera–IMU time offset t_d [1] with calibrate_time_offset; off, it is held at the
///     rig's timeshift_cam_imu, and left out of the problem when that is 0 (the estimates
///     are then those without a time offset, bit for bit).
/// Residuals, each whitened by its covariance:
///   - the IMU preintegration between consecutive frames, 9-dof (preintegration.h);
///   - the bias random walk between them, 6-dof, covariance diag(σ_bg², σ_ba²) Δt;
///   - the stereo reprojection of every feature in its camera (C1 at T_C0C1 in C0), 2-dof,
///     its ideal pixel and σ_i from the front end (feature_model.h: σ = pixel_noise ·
///     pixel_noise_scale without distortion and blur), under the robust loss if one is chosen;
///     with t_d in the problem, at the pixel's capture time t_k + t_d, frame k's pose carried
///     there with its velocity and bias-corrected gyroscope reading (batch_residuals.h);
///   - the prior of the first frame's state (the MSCKF's: `prior` around the initial state,
///     biases around zero) and of T_IC (the calibration's prior_std_* around
///     T_IC_initial), and of t_d (σ timeshift_prior_std around timeshift_cam_imu) when it
///     is estimated. The first-frame prior fixes the gauge (global position and yaw).
/// Solved by Levenberg–Marquardt with the Schur complement (the landmarks in the first
/// elimination group), then ceres::Covariance gives the marginal covariance of each
/// frame's state, of T_IC and of t_d: the smoothed covariance, given every measurement,
/// where the MSCKF's is filtered, given those up to the frame.
///
/// The estimates of T_IC and t_d are one for the whole recording: every row carries the final
/// value.
///
/// Initialisation (BatchInitialisation): from the initial state, integrating the IMU frame
/// to frame with zero biases and triangulating every landmark from those poses (kImu, the
/// default, so that the batch does not inherit the filter's errors), or from the MSCKF's
/// estimates (kMsckf: its state at each frame and its final T_IC). A landmark that
/// triangulation rejects (too few views, no parallax, bad depth or reprojection) is left out
/// and counted.
///
/// A solve that does not converge within max_iterations is reported (BatchSummary::status,
/// converged = false, a warning), not hidden; so is a covariance that ceres::Covariance
/// refuses as rank deficient (BatchSummary::covariance = kRankDeficient, a warning): the
/// estimates are returned with every covariance entry NaN (σ unknown, never zero). A
/// numerical failure of the solver, or a non-finite estimate, throws Error. The problem's
/// size is bounded before any work (kMaxBatchFrames, kMaxBatchObservations).

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "oat/common/archive.h"
#include "oat/estimation/estimate.h"
#include "oat/estimation/feature_model.h"
#include "oat/estimation/propagator.h"
#include "oat/estimation/triangulation.h"
#include "oat/sensor/calibration.h"
#include "oat/sensor/dataset.h"

namespace oat::estimation {

/// Bounds on the batch problem, checked before any work (docs/estimation.md, "Bounds"):
/// beyond them the solve and its covariance take minutes (a 55 s flight at 400 landmarks,
/// 2.2e5 observations, took 79 s); the MSCKF has no such bound.
inline constexpr int kMaxBatchFrames = 1000;
inline constexpr double kMaxBatchObservations = 1e5;

enum class BatchInitialisation {
  kImu,    ///< IMU integration from the initial state, landmarks triangulated
  kMsckf,  ///< the MSCKF's estimates (run first, with EstimatorOptions::msckf)
};

/// The robust loss on the whitened reprojection residual r (in σ): ρ(‖r‖²).
enum class RobustLoss {
  kNone,    ///< ρ(s) = s (least squares; the simulated data has no outliers)
  kHuber,   ///< quadratic within loss_scale σ, linear beyond
  kCauchy,  ///< ρ(s) = c² log(1 + s/c²), c = loss_scale
};

/// What became of the marginal covariances.
enum class BatchCovariance {
  kComputed,       ///< every frame's covariance (and T_IC's) computed
  kSkipped,        ///< BatchOptions::covariance off: reported as zero
  kRankDeficient,  ///< ceres::Covariance refused the information matrix: reported as NaN
};

/// Ceres's linear solver for the Gauss–Newton step; the landmarks are eliminated first.
enum class BatchLinearSolver {
  kSparseSchur,  ///< the reduced camera system factorised sparse (Eigen's Cholesky)
  kDenseSchur,   ///< the same, dense
};

}  // namespace oat::estimation

template <>
struct oat::EnumNames<oat::estimation::BatchInitialisation> {
  static constexpr std::array<std::pair<estimation::BatchInitialisation, std::string_view>, 2>
      kValues{{{estimation::BatchInitialisation::kImu, "imu"},
               {estimation::BatchInitialisation::kMsckf, "msckf"}}};
};
template <>
struct oat::EnumNames<oat::estimation::RobustLoss> {
  static constexpr std::array<std::pair<estimation::RobustLoss, std::string_view>, 3> kValues{
      {{estimation::RobustLoss::kNone, "none"},
       {estimation::RobustLoss::kHuber, "huber"},
       {estimation::RobustLoss::kCauchy, "cauchy"}}};
};
template <>
struct oat::EnumNames<oat::estimation::BatchCovariance> {
  static constexpr std::array<std::pair<estimation::BatchCovariance, std::string_view>, 3> kValues{
      {{estimation::BatchCovariance::kComputed, "computed"},
       {estimation::BatchCovariance::kSkipped, "skipped"},
       {estimation::BatchCovariance::kRankDeficient, "rank_deficient"}}};
};
template <>
struct oat::EnumNames<oat::estimation::BatchLinearSolver> {
  static constexpr std::array<std::pair<estimation::BatchLinearSolver, std::string_view>, 2>
      kValues{{{estimation::BatchLinearSolver::kSparseSchur, "sparse_schur"},
               {estimation::BatchLinearSolver::kDenseSchur, "dense_schur"}}};
};

namespace oat::estimation {

struct BatchOptions {
  /// Estimate T_IC; off: T_IC is held at its initial value (and reported with zero σ).
  bool calibrate_extrinsics = true;
  /// Estimate the camera–IMU time offset t_d (Qin & Shen 2018; docs/math.md §10), shared
  /// with the MSCKF. Off (and absent, the default): t_d is held at the rig's
  /// camera.timeshift_cam_imu (0 without one).
  std::optional<bool> calibrate_time_offset;
  bool CalibratesTimeOffset() const { return calibrate_time_offset.value_or(false); }
  /// Model the rolling shutter (docs/math.md §10.7): a feature seen at pixel row r is taken
  /// at the frame's capture time + r · camera.line_time, not at the first row's. On, the rig
  /// must have a line time > 0 (and the data must be stereo): else Error. Off (and absent,
  /// the default, absent from a written configuration): every feature at the frame's time.
  std::optional<bool> rolling_shutter;
  bool RollingShutter() const { return rolling_shutter.value_or(false); }
  BatchInitialisation initialisation = BatchInitialisation::kImu;
  /// The pixel σ assumed is calibration.pixel_noise times this (each pixel's σ_i then
  /// follows from its undistortion and blur, feature_model.h).
  double pixel_noise_scale = 1.0;
  /// Weight each pixel by its predicted motion blur (feature_model.h; absent: off, as the
  /// MSCKF's): ω at each frame from the gyroscope, less the initial state's b_g, through the
  /// initial T_IC.
  std::optional<BlurAwareOptions> blur_aware;
  RobustLoss robust_loss = RobustLoss::kNone;
  double loss_scale = 3.0;  ///< [σ] where the robust loss departs from least squares
  BatchLinearSolver linear_solver = BatchLinearSolver::kSparseSchur;
  int max_iterations = 100;  ///< Levenberg–Marquardt iterations
  /// Ceres's convergence tests: relative cost decrease, max-norm of the gradient, relative
  /// step size (Ceres's defaults are 1e-6, 1e-10 and 1e-8; these are tighter, since the
  /// noise-free solve is tested to 1e-6 m).
  double function_tolerance = 1e-12;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  /// Threads of the Jacobian evaluation and the Schur elimination. 1 by default: the
  /// elimination sums blocks in thread order, so more threads change the last bits.
  int threads = 1;
  /// Compute the marginal covariances (off: every covariance is reported as zero). A
  /// rank-deficient information matrix is reported (BatchSummary::covariance), not thrown.
  bool covariance = true;
  /// The initial IMU-state covariance, as the MSCKF's (and the planners') prior.
  PriorStdDevs prior;
  /// IMU gaps and the noise scale, as the MSCKF's propagation.
  PropagatorOptions propagation;
  /// Landmark initialisation from the initial poses. Its gates are looser than the MSCKF's:
  /// the reprojection gate is off (1e6 px), since T_IC's initial guess alone (1° at 6 m)
  /// puts a landmark's views tens of pixels apart and the solve, not the start, should
  /// decide (robust_loss is for outliers); and max_condition is 1e6, so that a landmark seen
  /// by one stereo pair only (condition ~1e4 at 6 m over the 11 cm baseline) is kept.
  TriangulationOptions triangulation = InitialTriangulation();
  /// Called after each Levenberg–Marquardt iteration with its number and cost, for a
  /// command's progress line (not a field of the file; it must not throw).
  std::function<void(int iteration, double cost)> progress;

  static TriangulationOptions InitialTriangulation() {
    TriangulationOptions o;
    o.max_condition = 1e6;
    o.max_rms_reprojection_error = 1e6;
    return o;
  }

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("calibrate_extrinsics", &calibrate_extrinsics);
    a->Visit("calibrate_time_offset", &calibrate_time_offset);
    a->Visit("rolling_shutter", &rolling_shutter);
    a->Visit("initialisation", &initialisation);
    a->Visit("pixel_noise_scale", &pixel_noise_scale);
    a->Visit("blur_aware", &blur_aware);
    a->Visit("robust_loss", &robust_loss);
    a->Visit("loss_scale", &loss_scale);
    a->Visit("linear_solver", &linear_solver);
    a->Visit("max_iterations", &max_iterations);
    a->Visit("function_tolerance", &function_tolerance);
    a->Visit("gradient_tolerance", &gradient_tolerance);
    a->Visit("parameter_tolerance", &parameter_tolerance);
    a->Visit("threads", &threads);
    a->Visit("covariance", &covariance);
    a->Visit("prior", &prior);
    a->Visit("propagation", &propagation);
    a->Visit("triangulation", &triangulation);
  }
  /// Throws Error naming the first invalid field and its value.
  void Validate() const;
};

struct BatchSummary {
  int frames = 0;
  long landmarks = 0;               ///< in the problem
  long landmarks_rejected = 0;      ///< left out by the initial triangulation
  long observations = 0;            ///< reprojection residuals
  long duplicate_observations = 0;  ///< same landmark and camera twice in a frame: first kept
  long imu_gaps = 0;
  double longest_imu_gap = 0.0;  ///< [s]
  BatchInitialisation initialisation = BatchInitialisation::kImu;
  int iterations = 0;         ///< Levenberg–Marquardt iterations (Ceres's count, ≥ 1)
  double initial_cost = 0.0;  ///< ½ Σ ‖whitened residual‖² before and after
  double final_cost = 0.0;
  std::string termination;  ///< Ceres's termination type (CONVERGENCE, NO_CONVERGENCE …)
  std::string message;      ///< and its message
  bool converged = false;
  BatchCovariance covariance = BatchCovariance::kComputed;
  double solve_time = 0.0;       ///< [s] Ceres's own, wall clock
  double covariance_time = 0.0;  ///< [s]
  double total_time = 0.0;       ///< [s] of RunBatch (an MSCKF run before it not included)
  std::vector<std::string> warnings;

  /// The record `oat.estimate(...).batch` shows (Python's keys are these).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("frames", &frames);
    a->Visit("landmarks", &landmarks);
    a->Visit("landmarks_rejected", &landmarks_rejected);
    a->Visit("observations", &observations);
    a->Visit("duplicate_observations", &duplicate_observations);
    a->Visit("imu_gaps", &imu_gaps);
    a->Visit("longest_imu_gap", &longest_imu_gap);
    a->Visit("initialisation", &initialisation);
    a->Visit("iterations", &iterations);
    a->Visit("initial_cost", &initial_cost);
    a->Visit("final_cost", &final_cost);
    a->Visit("termination", &termination);
    a->Visit("message", &message);
    a->Visit("converged", &converged);
    a->Visit("covariance", &covariance);
    a->Visit("solve_time", &solve_time);
    a->Visit("covariance_time", &covariance_time);
    a->Visit("total_time", &total_time);
    a->Visit("warnings", &warnings);
  }

  /// "converged" or "not converged (NO_CONVERGENCE: …)", then "; covariance rank deficient
  /// (σ NaN)" when it is.
  std::string Status() const;
  /// One line: frames, landmarks, observations, iterations, costs, status, times.
  std::string BriefReport() const;
};

/// Throws Error unless `mode` is stereo, the only sensor the batch estimator reads.
void CheckBatchSensor(sensor::SensorMode mode);

/// Runs the batch estimator (header comment) from `initial` (the IMU state at the first
/// frame and T_IC's initial value, as for the MSCKF). With kMsckf, `msckf_estimates` holds the
/// MSCKF's estimates to start from (matched to the frames by time; a frame without one is
/// reached by IMU integration). Throws Error for a pose-mode dataset, a dataset without IMU
/// samples, with fewer than two frames or beyond the bounds (kMaxBatchFrames,
/// kMaxBatchObservations), invalid options, or a failed solve.
std::vector<EstimateSample> RunBatch(const sensor::Dataset& dataset, const BatchOptions& options,
                                     const InitialState& initial, BatchSummary* summary = nullptr,
                                     const std::vector<EstimateSample>* msckf_estimates = nullptr);

}  // namespace oat::estimation
