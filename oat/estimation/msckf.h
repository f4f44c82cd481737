#pragma once

/// The MSCKF with online IMU–camera extrinsic calibration (docs/math.md §10; the paper's
/// OpenVINS estimator): stereo features, a sliding window of clones, T_IC in the state.
///
///     oat::estimation::MsckfOptions options;            // 11 clones, FEJ, T_IC estimated
///     const auto initial = oat::estimation::InitialStateFromGroundTruth(dataset);
///     oat::estimation::MsckfSummary summary;
///     const auto estimates = oat::estimation::RunMsckf(dataset, options, initial, &summary);
///     oat::estimation::WriteEstimates("out/estimates.csv", estimates);
///
/// Per frame (stamp t_k): propagate to its capture time t_k + t̂_d (propagator.h; t_d the
/// camera–IMU time offset, held at the rig's camera.timeshift_cam_imu or, with
/// calibrate_time_offset, estimated: state.h); clone the IMU pose; add the
/// frame's pixels to their tracks (by landmark id); update with every track that ended
/// (not seen at t_k) and, when the window holds more than max_clones clones, every track
/// seen in the oldest clone (updater.h); marginalise the oldest clone; report the estimate.
///
/// Streaming, the queue, time order and checks are the filter driver's (filter_driver.h):
/// a non-finite time, reading or pixel, or a camera index other than 0 / 1, throws Error
/// naming it. An update whose result would not be finite (or would have a negative
/// variance) is refused and counted; the estimates are therefore always finite.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "oat/estimation/estimate.h"
#include "oat/estimation/feature_model.h"
#include "oat/estimation/filter_driver.h"
#include "oat/estimation/propagator.h"
#include "oat/estimation/state.h"
#include "oat/estimation/updater.h"
#include "oat/sensor/dataset.h"

namespace oat::estimation {

struct MsckfOptions {
  /// Estimate T_IC online (docs/math.md §10). Off: T_IC stays at the initial value and is
  /// not in the state.
  bool calibrate_extrinsics = true;
  /// Estimate the camera–IMU time offset t_d online (Li & Mourikis 2014; docs/math.md
  /// §10): each clone is the pose at the frame's stamp plus the estimated t_d. Off (and
  /// absent, the default, so that a run without it reads and writes as before issue 32):
  /// t_d is held at the rig's camera.timeshift_cam_imu (0 without one).
  std::optional<bool> calibrate_time_offset;
  bool CalibratesTimeOffset() const { return calibrate_time_offset.value_or(false); }
  /// Model the rolling shutter (docs/math.md §10.7): a feature seen at pixel row r is taken
  /// at the frame's capture time + r · camera.line_time, not at the first row's. On, the rig
  /// must have a line time > 0 (and the data must be stereo): else Error. Off (and absent,
  /// the default, absent from a written configuration): every feature at the frame's time.
  std::optional<bool> rolling_shutter;
  bool RollingShutter() const { return rolling_shutter.value_or(false); }
  /// Clones in the sliding window (OpenVINS' 11; docs/math.md §10), at most kMaxClones.
  int max_clones = 11;
  /// The state is 21 + 6 max_clones wide, and a frame's update and marginalisation cost its
  /// square or more: 100 clones (a 10 s window at 10 Hz, far longer than any track) cost
  /// 50 times the default's per frame; 1000 would cost 5000 times.
  static constexpr int kMaxClones = 100;
  /// First-estimates Jacobians in propagation and update (keeps yaw and position
  /// unobservable; see docs/estimation.md).
  bool first_estimates_jacobians = true;
  /// The pixel σ the filter assumes is calibration.pixel_noise times this (each pixel's
  /// σ_i then follows from its undistortion and blur, feature_model.h).
  double pixel_noise_scale = 1.0;
  /// Weight each pixel by its predicted motion blur (feature_model.h). Absent (the
  /// default, and absent from a written configuration, so that a run without it reads and
  /// writes as before issue 31): off.
  std::optional<BlurAwareOptions> blur_aware;
  /// Initial IMU covariance (the T_IC prior is the calibration's).
  PriorStdDevs prior;
  PropagatorOptions propagation;
  UpdaterOptions update;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("calibrate_extrinsics", &calibrate_extrinsics);
    a->Visit("calibrate_time_offset", &calibrate_time_offset);
    a->Visit("rolling_shutter", &rolling_shutter);
    a->Visit("max_clones", &max_clones);
    a->Visit("first_estimates_jacobians", &first_estimates_jacobians);
    a->Visit("pixel_noise_scale", &pixel_noise_scale);
    a->Visit("blur_aware", &blur_aware);
    a->Visit("prior", &prior);
    a->Visit("propagation", &propagation);
    a->Visit("update", &update);
  }
  /// Throws Error naming the first invalid field and its value.
  void Validate() const;
};

struct MsckfSummary : FilterSummary {
  long observations = 0;
  long duplicate_observations = 0;  ///< same landmark and camera twice in a frame: first kept
  long blurred_observations = 0;    ///< left out by blur_aware.max_blur
  long features_updated = 0;
  long features_rejected_chi2 = 0;
  long features_rejected_triangulation = 0;
  long features_too_short = 0;  ///< tracks spanning fewer than min_track_clones clones

  /// One line: frames, features used and rejected, gaps, refused updates.
  std::string BriefReport() const;
};

/// The filter driver's updater for stereo feature frames (filter_driver.h), the per-frame
/// steps of the header comment after propagation: clone, track, update (MsckfUpdater),
/// marginalise.
class StereoFrameUpdater {
 public:
  using Options = MsckfOptions;
  using Measurement = sensor::FeatureFrame;
  using Summary = MsckfSummary;
  static constexpr std::string_view kFilterName = "MSCKF";
  static constexpr std::string_view kMeasurementName = "feature frame";

  /// Throws Error for a non-positive pixel σ (calibration and options are valid).
  StereoFrameUpdater(const sensor::Calibration& calibration, const MsckfOptions& options);

  bool first_estimates_jacobians() const { return first_estimates_jacobians_; }
  /// The gyroscope reading at the next frame's capture time (the driver's, before Update):
  /// what the clone's t_d Jacobian and the blur-aware weighting read.
  void SetGyro(const Eigen::Vector3d& gyro) { gyro_ = gyro; }
  /// Throws Error for a camera index other than 0 / 1 or a non-finite pixel.
  void Check(const sensor::FeatureFrame& frame, const std::string& where) const;
  /// The frame's update, with `state` propagated to its capture time frame.t + t̂_d: the
  /// clone (with its t_d Jacobian, ω_I = gyro − b_g), each pixel through the front end
  /// (FeatureModel), with ω_C = R_ICᵀ ω_I at the state's estimates.
  void Update(const sensor::FeatureFrame& frame, State* state, MsckfSummary* summary);

 private:
  int max_clones_;
  bool first_estimates_jacobians_;
  double line_time_;  ///< [s] t_r with rolling_shutter, else 0 (every row at the clone's time)
  FeatureModel front_end_;
  MsckfUpdater updater_;
  Eigen::Vector3d gyro_ = Eigen::Vector3d::Zero();
  std::map<std::uint64_t, FeatureTrack> tracks_;
  std::vector<FeatureTrack> selected_;
  std::uint64_t next_frame_ = 0;
};

extern template class FilterDriver<StereoFrameUpdater>;

/// Throws Error "<where>: observation i (landmark id): camera = c: must be 0 or 1" (or u, v
/// not finite): the checks of a stereo feature frame that both the MSCKF and the batch
/// estimator make.
void CheckFeatureFrame(const sensor::FeatureFrame& frame, const std::string& where);

/// The MSCKF: the filter driver with the stereo feature updater, fed frames by AddFrame.
class Msckf : public FilterDriver<StereoFrameUpdater> {
 public:
  /// Throws Error for invalid options or calibration, or a non-positive pixel σ.
  using FilterDriver::FilterDriver;

  void AddFrame(const sensor::FeatureFrame& frame) { AddMeasurement(frame); }
};

/// Runs the MSCKF over a stereo dataset, feeding IMU samples and frames in time order (an
/// IMU sample before a frame at the same time). Throws Error for a pose-mode dataset, a
/// dataset without IMU samples, or any bad value (see Msckf).
std::vector<EstimateSample> RunMsckf(const sensor::Dataset& dataset, const MsckfOptions& options,
                                     const InitialState& initial, MsckfSummary* summary = nullptr,
                                     const FilterProgress& progress = {});

}  // namespace oat::estimation
