#include "oat/estimation/batch_estimator.h"

#include <ceres/autodiff_cost_function.h>
#include <ceres/covariance.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <utility>

#include "oat/common/error.h"
#include "oat/common/limits.h"
#include "oat/estimation/batch_residuals.h"
#include "oat/estimation/batch_steps.h"
#include "oat/estimation/msckf.h"
#include "oat/estimation/preintegration.h"

namespace oat::estimation {

namespace batch {

ImuFactor::ImuFactor(const ImuPreintegration& p)
    : dt_(p.dt()),
      delta_q_(p.delta_q()),
      delta_v_(p.delta_v()),
      delta_p_(p.delta_p()),
      b_g_(p.b_g()),
      b_a_(p.b_a()),
      dR_dbg_(p.dR_dbg()),
      dv_dbg_(p.dv_dbg()),
      dv_dba_(p.dv_dba()),
      dp_dbg_(p.dp_dbg()),
      dp_dba_(p.dp_dba()) {
  // S = Lᵀ, the upper Cholesky factor of the information Σ⁻¹ = L Lᵀ: Sᵀ S = Σ⁻¹, so that
  // ‖S r‖² = rᵀ Σ⁻¹ r.
  const Eigen::Matrix<double, 9, 9> information =
      p.covariance().inverse().selfadjointView<Eigen::Lower>();
  const Eigen::LLT<Eigen::Matrix<double, 9, 9>> llt(0.5 * (information + information.transpose()));
  if (llt.info() != Eigen::Success || !information.allFinite()) {
    throw Error("IMU factor over " + ToString(p.dt()) +
                " s: the preintegration covariance is not positive definite (are "
                "imu.gyro_noise_density and imu.accel_noise_density > 0, and the frame interval "
                "longer than one IMU period?)");
  }
  sqrt_information_ = llt.matrixU();
}

BiasRandomWalkFactor::BiasRandomWalkFactor(double dt, double gyro_random_walk,
                                           double accel_random_walk)
    : inv_sigma_g_(1.0 / (gyro_random_walk * std::sqrt(dt))),
      inv_sigma_a_(1.0 / (accel_random_walk * std::sqrt(dt))) {}

ReprojectionFactor::ReprojectionFactor(const sensor::PinholeCamera& camera, double baseline,
                                       int camera_index, const Eigen::Vector2d& pixel, double sigma,
                                       const std::optional<Eigen::Matrix2d>& whitening)
    : fx_(camera.fx),
      fy_(camera.fy),
      cx_(camera.cx),
      cy_(camera.cy),
      offset_x_(camera_index == 1 ? baseline : 0.0),
      inv_sigma_(1.0 / sigma),
      pixel_(pixel),
      anisotropic_(whitening.has_value()),
      whitening_(whitening.value_or(Eigen::Matrix2d::Zero())) {}

PosePriorFactor::PosePriorFactor(const Eigen::Vector3d& p0, const Eigen::Quaterniond& q0,
                                 double sigma_p, double sigma_theta)
    : p0_(p0), q0_(q0), inv_sigma_p_(1.0 / sigma_p), inv_sigma_theta_(1.0 / sigma_theta) {}

SpeedBiasPriorFactor::SpeedBiasPriorFactor(const Eigen::Matrix<double, 9, 1>& x0,
                                           const Eigen::Matrix<double, 9, 1>& sigma)
    : x0_(x0), inv_sigma_(sigma.cwiseInverse()) {}

ceres::CostFunction* ImuFactor::Create(const ImuPreintegration& preintegration) {
  return new ceres::AutoDiffCostFunction<ImuFactor, 9, kPoseSize, kSpeedBiasSize, kPoseSize,
                                         kSpeedBiasSize>(new ImuFactor(preintegration));
}

ceres::CostFunction* BiasRandomWalkFactor::Create(double dt, double gyro_random_walk,
                                                  double accel_random_walk) {
  return new ceres::AutoDiffCostFunction<BiasRandomWalkFactor, 6, kSpeedBiasSize, kSpeedBiasSize>(
      new BiasRandomWalkFactor(dt, gyro_random_walk, accel_random_walk));
}

ceres::CostFunction* ReprojectionFactor::Create(const sensor::PinholeCamera& camera,
                                                double baseline, int camera_index,
                                                const Eigen::Vector2d& pixel, double sigma,
                                                const std::optional<Eigen::Matrix2d>& whitening) {
  return new ceres::AutoDiffCostFunction<ReprojectionFactor, 2, kPoseSize, kPoseSize,
                                         kLandmarkSize>(
      new ReprojectionFactor(camera, baseline, camera_index, pixel, sigma, whitening));
}

ceres::CostFunction* TimeShiftedReprojectionFactor::Create(const ReprojectionFactor& at_capture,
                                                           const Eigen::Vector3d& omega_m,
                                                           double row_shift) {
  return new ceres::AutoDiffCostFunction<TimeShiftedReprojectionFactor, 2, kPoseSize,
                                         kSpeedBiasSize, kPoseSize, kLandmarkSize, kTimeOffsetSize>(
      new TimeShiftedReprojectionFactor(at_capture, omega_m, row_shift));
}

ceres::CostFunction* TimeOffsetPriorFactor::Create(double t_d0, double sigma) {
  return new ceres::AutoDiffCostFunction<TimeOffsetPriorFactor, 1, kTimeOffsetSize>(
      new TimeOffsetPriorFactor(t_d0, sigma));
}

ceres::CostFunction* PosePriorFactor::Create(const Eigen::Vector3d& p0,
                                             const Eigen::Quaterniond& q0, double sigma_p,
                                             double sigma_theta) {
  return new ceres::AutoDiffCostFunction<PosePriorFactor, 6, kPoseSize>(
      new PosePriorFactor(p0, q0, sigma_p, sigma_theta));
}

ceres::CostFunction* SpeedBiasPriorFactor::Create(const Eigen::Matrix<double, 9, 1>& x0,
                                                  const Eigen::Matrix<double, 9, 1>& sigma) {
  return new ceres::AutoDiffCostFunction<SpeedBiasPriorFactor, 9, kSpeedBiasSize>(
      new SpeedBiasPriorFactor(x0, sigma));
}

}  // namespace batch

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

ceres::Problem::Options ProblemOptions() {
  // The manifold and the loss outlive the problem that uses them (BatchProblem owns them).
  ceres::Problem::Options options;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return options;
}

std::unique_ptr<ceres::LossFunction> MakeLoss(const BatchOptions& options) {
  if (options.robust_loss == RobustLoss::kHuber) {
    return std::make_unique<ceres::HuberLoss>(options.loss_scale);
  }
  if (options.robust_loss == RobustLoss::kCauchy) {
    return std::make_unique<ceres::CauchyLoss>(options.loss_scale);
  }
  return nullptr;
}

}  // namespace

void CheckBatchSensor(sensor::SensorMode mode) {
  if (mode != sensor::SensorMode::kStereo) {
    throw Error("the batch estimator needs a stereo dataset (sensor: stereo); this one is " +
                sensor::SensorModeName(mode));
  }
}

void BatchOptions::Validate() const {
  CheckPositive("pixel_noise_scale", pixel_noise_scale);
  if (blur_aware) blur_aware->Validate("blur_aware");
  CheckPositive("loss_scale", loss_scale);
  if (max_iterations < 1 || max_iterations > 10000) {
    ThrowFieldError("max_iterations", max_iterations, "must be in [1, 10000]");
  }
  CheckPositive("function_tolerance", function_tolerance);
  CheckPositive("gradient_tolerance", gradient_tolerance);
  CheckPositive("parameter_tolerance", parameter_tolerance);
  if (threads < 1 || threads > limits::kMaxJobs) {
    ThrowFieldError("threads", threads, "must be in [1, " + std::to_string(limits::kMaxJobs) + "]");
  }
  prior.Validate("prior");
  propagation.Validate("propagation");
  triangulation.Validate("triangulation");
}

std::string BatchSummary::Status() const {
  std::string status =
      converged ? "converged" : "not converged (" + termination + ": " + message + ")";
  if (covariance == BatchCovariance::kRankDeficient)
    status += "; covariance rank deficient (σ NaN)";
  return status;
}

std::string BatchSummary::BriefReport() const {
  char times[160];
  std::snprintf(times, sizeof times, "cost %.6g -> %.6g; solve %.3f s, covariance %.3f s",
                initial_cost, final_cost, solve_time, covariance_time);
  return "batch: " + std::to_string(frames) + " frames, " + std::to_string(landmarks) +
         " landmarks (" + std::to_string(landmarks_rejected) + " rejected), " +
         std::to_string(observations) + " observations, initialised from " +
         std::string(EnumName(initialisation)) + "; " + std::to_string(iterations) +
         " iterations, " + Status() + "; " + times;
}

namespace batch {

void SetPose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, double* block) {
  Eigen::Map<Eigen::Vector3d>{block} = p;
  Eigen::Map<Eigen::Quaterniond>{block + 3} = q.normalized();
}

Eigen::Vector3d PositionOf(const double* block) { return Eigen::Map<const Eigen::Vector3d>(block); }
Eigen::Quaterniond RotationOf(const double* block) {
  return Eigen::Map<const Eigen::Quaterniond>(block + 3);
}

void SetImuState(const ImuState& x, double* pose, double* sb) {
  SetPose(x.p_WI, x.q_WI, pose);
  Eigen::Map<Eigen::Vector3d>{sb} = x.v_W;
  Eigen::Map<Eigen::Vector3d>{sb + 3} = x.b_g;
  Eigen::Map<Eigen::Vector3d>{sb + 6} = x.b_a;
}

ImuState GetImuState(const double* pose, const double* sb) {
  ImuState x;
  x.p_WI = PositionOf(pose);
  x.q_WI = RotationOf(pose);
  x.v_W = Eigen::Map<const Eigen::Vector3d>(sb);
  x.b_g = Eigen::Map<const Eigen::Vector3d>(sb + 3);
  x.b_a = Eigen::Map<const Eigen::Vector3d>(sb + 6);
  return x;
}

void CheckInputs(const sensor::Dataset& dataset, const BatchOptions& options,
                 const std::vector<EstimateSample>* msckf_estimates) {
  options.Validate();
  const sensor::Calibration& rig = dataset.calibration;
  rig.Validate();
  CheckBatchSensor(rig.mode);
  sensor::CheckModelledCameras(rig, "the batch estimator");
  if (options.RollingShutter()) CheckRollingShutter(rig, "the batch estimator");
  if (dataset.imu.empty()) throw Error("the batch estimator needs IMU samples (imu.csv is empty)");
  if (options.initialisation == BatchInitialisation::kMsckf && msckf_estimates == nullptr) {
    throw Error("batch initialisation 'msckf': no MSCKF estimates given");
  }
  // Every residual is weighted by 1/σ: a σ of zero (allowed in calibration.yaml, where the
  // MSCKF only adds it to a covariance) would make the weights infinite.
  const auto check_sigma = [](const char* field, double sigma, const char* what) {
    if (!(sigma > 0.0)) {
      throw Error(std::string(field) + " = " + ToString(sigma) +
                  ": the batch estimator weighs its " + what + " by 1/σ, so it must be > 0");
    }
  };
  check_sigma("camera.pixel_noise", rig.pixel_noise, "pixels");
  check_sigma("imu.gyro_noise_density", rig.imu_noise.gyro_noise_density, "IMU factors");
  check_sigma("imu.accel_noise_density", rig.imu_noise.accel_noise_density, "IMU factors");
  check_sigma("imu.gyro_random_walk", rig.imu_noise.gyro_random_walk, "bias random walk");
  check_sigma("imu.accel_random_walk", rig.imu_noise.accel_random_walk, "bias random walk");
  if (options.calibrate_extrinsics) {
    check_sigma("extrinsics.prior_std_p_IC", rig.prior_std_p_IC, "T_IC prior");
    check_sigma("extrinsics.prior_std_q_IC", rig.prior_std_q_IC, "T_IC prior");
  }
  // t_d's guess and its prior σ are bounded by rig.Validate() (σ ≥ kMinTimeOffsetStd > 0).
}

std::vector<const sensor::FeatureFrame*> SelectFrames(const sensor::Dataset& dataset, double t0) {
  std::vector<const sensor::FeatureFrame*> frames;
  for (const sensor::FeatureFrame& f : dataset.frames) {
    if (f.t >= t0) frames.push_back(&f);
  }
  if (frames.size() < 2) {
    throw Error("the batch estimator needs at least two feature frames at or after t = " +
                ToString(t0) + " s; the dataset has " + std::to_string(frames.size()));
  }
  const int n = static_cast<int>(frames.size());
  // The problem's size, before any work: the frames (camera.rate × duration) and the
  // reprojections (frames × landmarks per frame).
  const double span = frames.back()->t - frames.front()->t;
  if (n > kMaxBatchFrames) {
    throw Error("the batch estimator: " + std::to_string(n) + " feature frames (camera.rate = " +
                ToString(dataset.calibration.camera_rate) + " Hz over " + ToString(span) +
                " s); the limit is " + std::to_string(kMaxBatchFrames) +
                " (docs/estimation.md, \"Bounds\"): use the MSCKF (--estimator filter), a "
                "shorter flight or a lower camera rate");
  }
  double observation_count = 0.0;
  for (const sensor::FeatureFrame* f : frames) {
    observation_count += static_cast<double>(f->observations.size());
  }
  if (observation_count > kMaxBatchObservations) {
    throw Error("the batch estimator: " + ToString(observation_count) + " feature observations (" +
                std::to_string(n) + " frames, " + ToString(std::round(observation_count / n)) +
                " landmarks per frame); the limit is " +
                std::to_string(static_cast<long>(kMaxBatchObservations)) +
                " (docs/estimation.md, \"Bounds\"): use the MSCKF (--estimator filter), a "
                "shorter flight or fewer landmarks");
  }
  return frames;
}

FrameIntervals PreintegrateFrames(const std::vector<sensor::ImuSample>& imu,
                                  const std::vector<const sensor::FeatureFrame*>& frames,
                                  const sensor::Calibration& rig, const PropagatorOptions& options,
                                  BatchSummary* summary) {
  const int n = static_cast<int>(frames.size());
  FrameIntervals intervals;
  intervals.preintegrations.reserve(static_cast<size_t>(n - 1));
  PreintegrationStats imu_stats;
  for (int k = 0; k + 1 < n; ++k) {
    if (!(frames[k + 1]->t > frames[k]->t)) {
      throw Error("feature frames at t = " + ToString(frames[k]->t) +
                  " s: times must increase (two frames at one time?)");
    }
    const long gaps_before = imu_stats.gaps;
    intervals.preintegrations.push_back(
        PreintegrateInterval(imu, frames[k]->t, frames[k + 1]->t, Eigen::Vector3d::Zero(),
                             Eigen::Vector3d::Zero(), rig, options, &imu_stats));
    intervals.has_gap.push_back(imu_stats.gaps > gaps_before);
  }
  if (imu_stats.extrapolations > 0) {
    summary->warnings.push_back(std::to_string(imu_stats.extrapolations) +
                                " frame interval(s) reach past the IMU samples: the nearest "
                                "sample was held there");
  }
  summary->imu_gaps = imu_stats.gaps;
  summary->longest_imu_gap = imu_stats.longest_gap;
  if (imu_stats.gaps > 0) {
    summary->warnings.push_back(std::to_string(imu_stats.gaps) + " IMU gap(s), the longest " +
                                ToString(imu_stats.longest_gap) +
                                " s: integrated across with the noise variances inflated x" +
                                ToString(options.gap_noise_inflation));
  }
  return intervals;
}

std::vector<Eigen::Vector3d> FrameGyroReadings(
    const std::vector<sensor::ImuSample>& imu,
    const std::vector<const sensor::FeatureFrame*>& frames) {
  std::vector<Eigen::Vector3d> gyro;
  gyro.reserve(frames.size());
  for (const sensor::FeatureFrame* f : frames) gyro.push_back(GyroAt(imu, f->t));
  return gyro;
}

std::vector<Eigen::Vector3d> FrameAngularVelocities(
    const std::vector<sensor::ImuSample>& imu,
    const std::vector<const sensor::FeatureFrame*>& frames, const Eigen::Quaterniond& q_IC,
    const Eigen::Vector3d& b_g) {
  std::vector<Eigen::Vector3d> omega;
  omega.reserve(frames.size());
  for (const sensor::FeatureFrame* f : frames) {
    omega.push_back(q_IC.conjugate() * (GyroAt(imu, f->t) - b_g));
  }
  return omega;
}

Tracks BuildTracks(const std::vector<const sensor::FeatureFrame*>& frames,
                   const FeatureModel& front_end, const std::vector<Eigen::Vector3d>& omega_C,
                   BatchSummary* summary) {
  Tracks tracks;
  long blurred = 0;
  IdealObservation ideal;
  for (int k = 0; k < static_cast<int>(frames.size()); ++k) {
    const sensor::FeatureFrame& frame = *frames[static_cast<size_t>(k)];
    CheckFeatureFrame(frame, "feature frame at t = " + ToString(frame.t) + " s");
    for (const sensor::FeatureObservation& o : frame.observations) {
      std::vector<Observation>& track = tracks[o.landmark_id];
      // Frames are added in order: only the track's last entries can be this frame's.
      bool duplicate = false;
      for (auto it = track.rbegin(); it != track.rend() && it->frame == k; ++it) {
        duplicate = duplicate || it->camera == o.camera;
      }
      if (duplicate) {
        ++summary->duplicate_observations;
        continue;
      }
      const Eigen::Vector3d omega =
          omega_C.empty() ? Eigen::Vector3d::Zero() : omega_C[static_cast<size_t>(k)];
      bool kept = false;
      try {
        kept = front_end.Ideal(o.camera, o.pixel, omega, &ideal);
      } catch (const Error& e) {  // a pixel the lens model cannot undistort
        throw Error("feature frame at t = " + ToString(frame.t) + " s: landmark " +
                    std::to_string(o.landmark_id) + " in camera " + std::to_string(o.camera) +
                    ": " + e.what());
      }
      if (!kept) {
        ++blurred;
        continue;
      }
      track.push_back({k, o.camera, ideal.pixel, ideal.sigma, ideal.whitening, o.pixel.y()});
    }
  }
  if (summary->duplicate_observations > 0) {
    summary->warnings.push_back(std::to_string(summary->duplicate_observations) +
                                " duplicate observation(s) (one landmark twice in one camera "
                                "and frame): the first kept");
  }
  if (blurred > 0) {
    summary->warnings.push_back(std::to_string(blurred) +
                                " observation(s) left out as blurred (predicted smear above "
                                "blur_aware.max_blur = " +
                                ToString(front_end.blur_options().max_blur) + " px)");
  }
  return tracks;
}

ImuState FirstFrameState(const std::vector<sensor::ImuSample>& imu, const InitialState& initial,
                         double t_first, const sensor::Calibration& rig,
                         const PropagatorOptions& options) {
  ImuState first = initial.imu;
  if (t_first > initial.t) {
    first = PreintegrateInterval(imu, initial.t, t_first, first.b_g, first.b_a, rig, options)
                .Predict(first);
  }
  return first;
}

void InitialiseStates(const ImuState& first, const FrameIntervals& intervals,
                      const std::vector<const sensor::FeatureFrame*>& frames,
                      const InitialState& initial, double time_offset, const BatchOptions& options,
                      const std::vector<EstimateSample>* msckf_estimates, Parameters* params) {
  double* const extrinsic = params->extrinsic();
  SetPose(initial.T_IC.p, initial.T_IC.q, extrinsic);
  // t_d from the rig's value whatever the initialisation (issue 32: the MSCKF's t_d would
  // only start it closer; from 0 the solve reaches a 5 ms offset in 13 iterations).
  *params->time_offset() = time_offset;
  ImuState x = first;
  // The MSCKF's estimates by their frame's stamp: an estimate is at the frame's capture time
  // t + t̂_d on the IMU's clock (exactly t when the MSCKF held t_d at 0), where the state is
  // within v t̂_d of the batch's frame state at the stamp: close enough to start from.
  std::map<double, const EstimateSample*> by_stamp;
  if (options.initialisation == BatchInitialisation::kMsckf) {
    for (const EstimateSample& e : *msckf_estimates) by_stamp[e.t - e.t_d] = &e;
    // Its T_IC only when the batch estimates T_IC too: held, T_IC stays at its initial
    // value.
    if (!msckf_estimates->empty() && options.calibrate_extrinsics) {
      SetPose(msckf_estimates->back().p_IC, msckf_estimates->back().q_IC, extrinsic);
    }
  }
  for (int k = 0; k < static_cast<int>(frames.size()); ++k) {
    x = k == 0 ? first : intervals.preintegrations[static_cast<size_t>(k - 1)].Predict(x);
    const double stamp = frames[static_cast<size_t>(k)]->t;
    // t + t̂_d − t̂_d is the stamp to rounding: the nearest key within 1e-9 s.
    auto it = by_stamp.lower_bound(stamp - 1e-9);
    if (it != by_stamp.end() && !(it->first <= stamp + 1e-9)) it = by_stamp.end();
    if (it != by_stamp.end()) {
      const EstimateSample& e = *it->second;
      x = {e.p_WI, e.q_WI, e.v_W, e.b_g, e.b_a};
    }
    SetImuState(x, params->pose(k), params->sb(k));
  }
}

std::vector<Landmark> TriangulateLandmarks(const Tracks& tracks, const sensor::Calibration& rig,
                                           const TriangulationOptions& options, Parameters* params,
                                           BatchSummary* summary) {
  const double* const extrinsic = params->extrinsic();
  const sensor::RigidTransform T_IC0{PositionOf(extrinsic), RotationOf(extrinsic)};
  const auto camera_pose = [&](int frame, int camera) {
    const double* pose = params->pose(frame);
    const sensor::RigidTransform T_WI{PositionOf(pose), RotationOf(pose)};
    sensor::RigidTransform T_WC = T_WI * T_IC0;
    if (camera == 1) T_WC = T_WC * rig.T_C0C1();
    return T_WC;
  };
  std::vector<Landmark> landmarks;
  landmarks.reserve(tracks.size());
  std::vector<TriangulationView> views;
  for (const auto& [id, track] : tracks) {
    views.clear();
    for (const Observation& o : track) {
      const sensor::RigidTransform T_WC = camera_pose(o.frame, o.camera);
      views.push_back({T_WC.q.toRotationMatrix(), T_WC.p, o.pixel});
    }
    const TriangulationResult result = Triangulate(rig.camera, views, options);
    if (result.ok()) {
      landmarks.push_back({id, result.p_W});
    } else {
      ++summary->landmarks_rejected;
    }
  }
  summary->landmarks = static_cast<long>(landmarks.size());
  if (landmarks.empty()) {
    throw Error("the batch estimator triangulated no landmark (" +
                std::to_string(summary->landmarks_rejected) +
                " rejected): the frames see too little parallax");
  }
  return landmarks;
}

BatchProblem::BatchProblem(const BatchOptions& options, Parameters* params, double line_time)
    : loss_(MakeLoss(options)),
      problem_(ProblemOptions()),
      ordering_(std::make_shared<ceres::ParameterBlockOrdering>()),
      line_time_(options.RollingShutter() ? line_time : 0.0) {
  for (int k = 0; k < params->frames(); ++k) {
    problem_.AddParameterBlock(params->pose(k), kPoseSize, &pose_manifold_);
    problem_.AddParameterBlock(params->sb(k), kSpeedBiasSize);
    ordering_->AddElementToGroup(params->pose(k), 1);
    ordering_->AddElementToGroup(params->sb(k), 1);
  }
  problem_.AddParameterBlock(params->extrinsic(), kPoseSize, &pose_manifold_);
  if (!options.calibrate_extrinsics) problem_.SetParameterBlockConstant(params->extrinsic());
  ordering_->AddElementToGroup(params->extrinsic(), 1);
  // Held at exactly 0, t_d leaves the problem, and so does every operation on it: the
  // reprojections are then those of a rig without a time offset, bit for bit. A rolling
  // shutter shifts each row by r t_r from t_d, which must then be in the problem even at 0.
  has_time_offset_ =
      options.CalibratesTimeOffset() || *params->time_offset() != 0.0 || line_time_ > 0.0;
  if (has_time_offset_) {
    problem_.AddParameterBlock(params->time_offset(), kTimeOffsetSize);
    if (!options.CalibratesTimeOffset()) problem_.SetParameterBlockConstant(params->time_offset());
    ordering_->AddElementToGroup(params->time_offset(), 1);
  }
}

void AddPriors(const ImuState& first, const sensor::RigidTransform& T_IC_prior,
               const sensor::Calibration& rig, const BatchOptions& options, Parameters* params,
               BatchProblem* problem) {
  // The first state around the initial one (the MSCKF's: its biases are the initial
  // state's, zero from InitialStateFromGroundTruth), T_IC around its initial value.
  const PriorStdDevs& prior = options.prior;
  problem->problem().AddResidualBlock(
      PosePriorFactor::Create(first.p_WI, first.q_WI, prior.position, prior.orientation), nullptr,
      params->pose(0));
  Eigen::Matrix<double, 9, 1> x0, sigma;
  x0 << first.v_W, first.b_g, first.b_a;
  sigma << Eigen::Vector3d::Constant(prior.velocity), Eigen::Vector3d::Constant(prior.gyro_bias),
      Eigen::Vector3d::Constant(prior.accel_bias);
  problem->problem().AddResidualBlock(SpeedBiasPriorFactor::Create(x0, sigma), nullptr,
                                      params->sb(0));
  if (options.calibrate_extrinsics) {
    problem->problem().AddResidualBlock(
        PosePriorFactor::Create(T_IC_prior.p, T_IC_prior.q, rig.prior_std_p_IC, rig.prior_std_q_IC),
        nullptr, params->extrinsic());
  }
  if (options.CalibratesTimeOffset()) {
    problem->problem().AddResidualBlock(
        TimeOffsetPriorFactor::Create(rig.TimeOffset(), rig.TimeOffsetPriorStd()), nullptr,
        params->time_offset());
  }
}

void AddImuFactors(const FrameIntervals& intervals, const sensor::Calibration& rig,
                   const PropagatorOptions& options, Parameters* params, BatchProblem* problem) {
  const double noise = options.noise_scale;
  for (int k = 0; k + 1 < params->frames(); ++k) {
    const ImuPreintegration& p = intervals.preintegrations[static_cast<size_t>(k)];
    problem->problem().AddResidualBlock(ImuFactor::Create(p), nullptr, params->pose(k),
                                        params->sb(k), params->pose(k + 1), params->sb(k + 1));
    // Across an IMU gap the bias walk's variance is inflated as the white noise's is (the
    // propagator's rule).
    const double walk =
        noise *
        (intervals.has_gap[static_cast<size_t>(k)] ? std::sqrt(options.gap_noise_inflation) : 1.0);
    problem->problem().AddResidualBlock(
        BiasRandomWalkFactor::Create(p.dt(), rig.imu_noise.gyro_random_walk * walk,
                                     rig.imu_noise.accel_random_walk * walk),
        nullptr, params->sb(k), params->sb(k + 1));
  }
}

long AddReprojections(const Tracks& tracks, const std::vector<Landmark>& landmarks,
                      const sensor::Calibration& rig, const std::vector<Eigen::Vector3d>& gyro,
                      Parameters* params, BatchProblem* problem) {
  if (problem->has_time_offset() && gyro.size() != static_cast<size_t>(params->frames())) {
    throw Error("batch estimator: " + std::to_string(gyro.size()) +
                " gyroscope readings for the time offset's reprojections of " +
                std::to_string(params->frames()) + " frames");
  }
  long observations = 0;
  for (size_t i = 0; i < landmarks.size(); ++i) {
    Eigen::Map<Eigen::Vector3d>{params->point(i)} = landmarks[i].p_W;
    for (const Observation& o : tracks.at(landmarks[i].id)) {
      if (problem->has_time_offset()) {
        const ReprojectionFactor at_capture(rig.camera, rig.baseline, o.camera, o.pixel, o.sigma,
                                            o.whitening);
        problem->problem().AddResidualBlock(
            TimeShiftedReprojectionFactor::Create(at_capture, gyro[static_cast<size_t>(o.frame)],
                                                  o.row * problem->line_time()),
            problem->loss(), params->pose(o.frame), params->sb(o.frame), params->extrinsic(),
            params->point(i), params->time_offset());
      } else {
        problem->problem().AddResidualBlock(
            ReprojectionFactor::Create(rig.camera, rig.baseline, o.camera, o.pixel, o.sigma,
                                       o.whitening),
            problem->loss(), params->pose(o.frame), params->extrinsic(), params->point(i));
      }
      ++observations;
    }
    problem->ordering()->AddElementToGroup(params->point(i), 0);
  }
  return observations;
}

void SolveProblem(const BatchOptions& options, BatchProblem* problem, BatchSummary* summary) {
  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type = options.linear_solver == BatchLinearSolver::kSparseSchur
                                  ? ceres::SPARSE_SCHUR
                                  : ceres::DENSE_SCHUR;
  solver.linear_solver_ordering = problem->ordering();
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.num_threads = options.threads;
  // Eigen's sparse Cholesky of the reduced system: 1.44 s at 400 landmarks against CHOLMOD's
  // 1.71 s (batch_benchmark, the same run).
  solver.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  solver.logging_type = ceres::SILENT;
  // Ceres's own hook for a caller's progress line, one call per iteration.
  struct Progress : ceres::IterationCallback {
    explicit Progress(const std::function<void(int, double)>& f) : report(f) {}
    ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
      report(s.iteration, s.cost);
      return ceres::SOLVER_CONTINUE;
    }
    const std::function<void(int, double)>& report;
  } progress(options.progress);
  if (options.progress) solver.callbacks.push_back(&progress);
  std::string why;
  if (!solver.IsValid(&why)) throw Error("batch estimator: Ceres refuses the options: " + why);
  ceres::Solver::Summary result;
  ceres::Solve(solver, &problem->problem(), &result);
  // Ceres's iterations list starts with iteration 0, the initial evaluation.
  summary->iterations = result.num_successful_steps + result.num_unsuccessful_steps;
  summary->initial_cost = result.initial_cost;
  summary->final_cost = result.final_cost;
  summary->termination = ceres::TerminationTypeToString(result.termination_type);
  summary->message = result.message;
  summary->solve_time = result.total_time_in_seconds;
  summary->converged = result.termination_type == ceres::CONVERGENCE;
  if (result.termination_type == ceres::FAILURE || result.termination_type == ceres::USER_FAILURE ||
      !std::isfinite(result.final_cost)) {
    throw Error("batch estimator: the solve failed (" + summary->termination + ": " +
                result.message + ")");
  }
  if (!summary->converged) {
    summary->warnings.push_back("the batch solve did not converge in " +
                                std::to_string(summary->iterations) + " iterations (" +
                                summary->termination + ": " + result.message +
                                "); its estimates are the last iterate");
  }
}

std::vector<EstimateCovariance> ComputeCovariances(const BatchOptions& options, Parameters* params,
                                                   BatchProblem* problem, BatchSummary* summary) {
  const int n = params->frames();
  double* const extrinsic = params->extrinsic();
  double* const time_offset = params->time_offset();
  const bool td = options.CalibratesTimeOffset();
  std::vector<EstimateCovariance> covariances(static_cast<size_t>(n), EstimateCovariance::Zero());
  summary->covariance = options.covariance ? BatchCovariance::kComputed : BatchCovariance::kSkipped;
  if (!options.covariance) return covariances;
  const auto covariance_start = Clock::now();
  ceres::Covariance::Options covariance_options;
  covariance_options.num_threads = options.threads;
  covariance_options.algorithm_type = ceres::SPARSE_QR;
  // SuiteSparseQR: Eigen's sparse QR took 15 times as long.
  covariance_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (int k = 0; k < n; ++k) {
    const double* pose = params->pose(k);
    const double* sb = params->sb(k);
    pairs.emplace_back(pose, pose);
    pairs.emplace_back(pose, sb);
    pairs.emplace_back(sb, sb);
    if (options.calibrate_extrinsics) {
      pairs.emplace_back(pose, extrinsic);
      pairs.emplace_back(sb, extrinsic);
    }
    if (td) {
      pairs.emplace_back(pose, time_offset);
      pairs.emplace_back(sb, time_offset);
    }
  }
  if (options.calibrate_extrinsics) pairs.emplace_back(extrinsic, extrinsic);
  if (td) {
    if (options.calibrate_extrinsics) pairs.emplace_back(extrinsic, time_offset);
    pairs.emplace_back(time_offset, time_offset);
  }
  if (!covariance.Compute(pairs, &problem->problem())) {
    // The estimates stand; their σ is unknown, and said so (NaN, never zero).
    summary->covariance = BatchCovariance::kRankDeficient;
    summary->warnings.push_back(
        "the batch covariance is rank deficient (ceres::Covariance refused the information "
        "matrix of " +
        std::to_string(n) +
        " frames): the estimates are written with every covariance entry NaN (σ unknown)");
    for (EstimateCovariance& P : covariances)
      P.setConstant(std::numeric_limits<double>::quiet_NaN());
  } else {
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> extrinsic_cov =
        Eigen::Matrix<double, 6, 6, Eigen::RowMajor>::Zero();
    if (options.calibrate_extrinsics) {
      covariance.GetCovarianceBlockInTangentSpace(extrinsic, extrinsic, extrinsic_cov.data());
    }
    // T_IC's and t_d's cross-covariance and t_d's variance, the same in every frame.
    Eigen::Matrix<double, 6, 1> extrinsic_td = Eigen::Matrix<double, 6, 1>::Zero();
    double td_td = 0.0;
    if (td) {
      if (options.calibrate_extrinsics) {
        covariance.GetCovarianceBlockInTangentSpace(extrinsic, time_offset, extrinsic_td.data());
      }
      covariance.GetCovarianceBlockInTangentSpace(time_offset, time_offset, &td_td);
    }
    for (int k = 0; k < n; ++k) {
      const double* pose = params->pose(k);
      const double* sb = params->sb(k);
      Eigen::Matrix<double, 6, 6, Eigen::RowMajor> pp;
      Eigen::Matrix<double, 6, 9, Eigen::RowMajor> ps;
      Eigen::Matrix<double, 9, 9, Eigen::RowMajor> ss;
      covariance.GetCovarianceBlockInTangentSpace(pose, pose, pp.data());
      covariance.GetCovarianceBlockInTangentSpace(pose, sb, ps.data());
      covariance.GetCovarianceBlockInTangentSpace(sb, sb, ss.data());
      EstimateCovariance& P = covariances[static_cast<size_t>(k)];
      P.block<6, 6>(0, 0) = pp;
      P.block<6, 9>(0, 6) = ps;
      P.block<9, 6>(6, 0) = ps.transpose();
      P.block<9, 9>(6, 6) = ss;
      if (options.calibrate_extrinsics) {
        Eigen::Matrix<double, 6, 6, Eigen::RowMajor> pe;
        Eigen::Matrix<double, 9, 6, Eigen::RowMajor> se;
        covariance.GetCovarianceBlockInTangentSpace(pose, extrinsic, pe.data());
        covariance.GetCovarianceBlockInTangentSpace(sb, extrinsic, se.data());
        P.block<6, 6>(0, 15) = pe;
        P.block<6, 6>(15, 0) = pe.transpose();
        P.block<9, 6>(6, 15) = se;
        P.block<6, 9>(15, 6) = se.transpose();
        P.block<6, 6>(15, 15) = extrinsic_cov;
      }
      if (td) {
        constexpr int t = kOffsetTimeOffset;
        Eigen::Matrix<double, 6, 1> pt;
        Eigen::Matrix<double, 9, 1> st;
        covariance.GetCovarianceBlockInTangentSpace(pose, time_offset, pt.data());
        covariance.GetCovarianceBlockInTangentSpace(sb, time_offset, st.data());
        P.block<6, 1>(0, t) = pt;
        P.block<9, 1>(6, t) = st;
        P.block<6, 1>(15, t) = extrinsic_td;
        P.block<1, 21>(t, 0) = P.block<21, 1>(0, t).transpose();
        P(t, t) = td_td;
      }
      P = (0.5 * (P + P.transpose())).eval();
    }
  }
  summary->covariance_time = Since(covariance_start);
  return covariances;
}

std::vector<EstimateSample> ExtractEstimates(const std::vector<const sensor::FeatureFrame*>& frames,
                                             Parameters* params,
                                             const std::vector<EstimateCovariance>& covariances,
                                             BatchCovariance covariance) {
  std::vector<EstimateSample> estimates(frames.size());
  const Eigen::Vector3d p_IC = PositionOf(params->extrinsic());
  const Eigen::Quaterniond q_IC = RotationOf(params->extrinsic()).normalized();
  for (int k = 0; k < static_cast<int>(frames.size()); ++k) {
    const ImuState x = GetImuState(params->pose(k), params->sb(k));
    EstimateSample& e = estimates[static_cast<size_t>(k)];
    e.t = frames[static_cast<size_t>(k)]->t;
    e.p_WI = x.p_WI;
    e.q_WI = x.q_WI.normalized();
    e.v_W = x.v_W;
    e.b_g = x.b_g;
    e.b_a = x.b_a;
    e.p_IC = p_IC;
    e.q_IC = q_IC;
    e.t_d = *params->time_offset();
    e.covariance = covariances[static_cast<size_t>(k)];
    if (!e.p_WI.allFinite() || !e.v_W.allFinite() || !e.p_IC.allFinite() || !std::isfinite(e.t_d) ||
        (covariance != BatchCovariance::kRankDeficient && !e.covariance.allFinite())) {
      throw Error("batch estimator: non-finite estimate at t = " + ToString(e.t) + " s");
    }
  }
  return estimates;
}

}  // namespace batch

std::vector<EstimateSample> RunBatch(const sensor::Dataset& dataset, const BatchOptions& options,
                                     const InitialState& initial, BatchSummary* summary_out,
                                     const std::vector<EstimateSample>* msckf_estimates) {
  const auto start = Clock::now();
  batch::CheckInputs(dataset, options, msckf_estimates);
  const sensor::Calibration& rig = dataset.calibration;
  BatchSummary summary;
  summary.initialisation = options.initialisation;
  const std::vector<const sensor::FeatureFrame*> frames = batch::SelectFrames(dataset, initial.t);
  summary.frames = static_cast<int>(frames.size());
  const batch::FrameIntervals intervals =
      batch::PreintegrateFrames(dataset.imu, frames, rig, options.propagation, &summary);
  const FeatureModel front_end(rig, rig.pixel_noise * options.pixel_noise_scale,
                               options.blur_aware.value_or(BlurAwareOptions{}));
  const batch::Tracks tracks = batch::BuildTracks(
      frames, front_end,
      front_end.blur_aware()
          ? batch::FrameAngularVelocities(dataset.imu, frames, initial.T_IC.q, initial.imu.b_g)
          : std::vector<Eigen::Vector3d>{},
      &summary);

  batch::Parameters params(summary.frames, tracks.size());
  const ImuState first =
      batch::FirstFrameState(dataset.imu, initial, frames[0]->t, rig, options.propagation);
  batch::InitialiseStates(first, intervals, frames, initial, rig.TimeOffset(), options,
                          msckf_estimates, &params);
  const std::vector<batch::Landmark> landmarks =
      batch::TriangulateLandmarks(tracks, rig, options.triangulation, &params, &summary);

  batch::BatchProblem problem(options, &params, rig.LineTime());
  batch::AddPriors(first, initial.T_IC, rig, options, &params, &problem);
  batch::AddImuFactors(intervals, rig, options.propagation, &params, &problem);
  summary.observations = batch::AddReprojections(tracks, landmarks, rig,
                                                 problem.has_time_offset()
                                                     ? batch::FrameGyroReadings(dataset.imu, frames)
                                                     : std::vector<Eigen::Vector3d>{},
                                                 &params, &problem);

  batch::SolveProblem(options, &problem, &summary);
  const std::vector<EstimateCovariance> covariances =
      batch::ComputeCovariances(options, &params, &problem, &summary);
  std::vector<EstimateSample> estimates =
      batch::ExtractEstimates(frames, &params, covariances, summary.covariance);
  summary.total_time = Since(start);
  if (summary_out) *summary_out = std::move(summary);
  return estimates;
}

}  // namespace oat::estimation
