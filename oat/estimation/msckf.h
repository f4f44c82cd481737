#pragma once

/// The MSCKF with online IMU–camera extrinsic calibration (DESIGN.md §4.10; the paper's
/// OpenVINS estimator): stereo features, a sliding window of clones, T_IC in the state.
///
///     oat::estimation::MsckfOptions options;            // 11 clones, FEJ, T_IC estimated
///     const auto initial = oat::estimation::InitialStateFromGroundTruth(dataset);
///     oat::estimation::MsckfSummary summary;
///     const auto estimates = oat::estimation::RunMsckf(dataset, options, initial, &summary);
///     oat::estimation::WriteEstimates("out/estimates.csv", estimates);
///
/// Per frame (time t_k): propagate to t_k (propagator.h); clone the IMU pose; add the
/// frame's pixels to their tracks (by landmark id); update with every track that ended
/// (not seen at t_k) and, when the window holds more than max_clones clones, every track
/// seen in the oldest clone (updater.h); marginalise the oldest clone; report the estimate.
///
/// Streaming: AddImu and AddFrame may be interleaved freely, but each stream must be in
/// strictly increasing time (Error otherwise). A frame is processed as soon as IMU samples
/// reach its time; Finish() processes the rest by holding the last sample. Frames before
/// the initial time are skipped. Every value fed is checked: a non-finite time, reading or
/// pixel, or a camera index other than 0 / 1, throws Error naming it. An update whose
/// result would not be finite (or would have a negative variance) is refused and counted;
/// the estimates are therefore always finite.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "oat/estimation/estimate.h"
#include "oat/estimation/propagator.h"
#include "oat/estimation/state.h"
#include "oat/estimation/updater.h"
#include "oat/sensor/dataset.h"

namespace oat::estimation {

struct MsckfOptions {
  /// Estimate T_IC online (DESIGN.md §4.10). Off: T_IC stays at the initial value and is
  /// not in the state.
  bool calibrate_extrinsics = true;
  /// Clones in the sliding window (OpenVINS' and DESIGN.md's 11).
  int max_clones = 11;
  /// First-estimates Jacobians in propagation and update (keeps yaw and position
  /// unobservable; see docs/estimation.md).
  bool first_estimates_jacobians = true;
  /// The pixel σ the filter assumes is calibration.pixel_noise times this.
  double pixel_noise_scale = 1.0;
  /// Initial IMU covariance (the T_IC prior is the calibration's).
  PriorStdDevs prior;
  PropagatorOptions propagation;
  UpdaterOptions update;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("calibrate_extrinsics", &calibrate_extrinsics);
    a->Visit("max_clones", &max_clones);
    a->Visit("first_estimates_jacobians", &first_estimates_jacobians);
    a->Visit("pixel_noise_scale", &pixel_noise_scale);
    a->Visit("prior", &prior);
    a->Visit("propagation", &propagation);
    a->Visit("update", &update);
  }
  /// Throws Error naming the first invalid field and its value.
  void Validate() const;
};

struct MsckfSummary {
  long imu_samples = 0;
  long frames_processed = 0;
  long frames_skipped = 0;  ///< before the initial time
  long observations = 0;
  long duplicate_observations = 0;  ///< same landmark and camera twice in a frame: first kept
  long features_updated = 0;
  long features_rejected_chi2 = 0;
  long features_rejected_triangulation = 0;
  long features_too_short = 0;  ///< tracks spanning fewer than min_track_clones clones
  long updates = 0;             ///< EKF updates applied
  long updates_rejected = 0;    ///< EKF updates refused (non-finite or negative variance)
  long imu_gaps = 0;
  double longest_imu_gap = 0.0;  ///< [s]
  long extrapolations = 0;       ///< frames reached by holding the last IMU sample
  std::vector<std::string> warnings;

  /// One line: frames, features used and rejected, gaps, refused updates.
  std::string BriefReport() const;
};

class Msckf {
 public:
  /// Throws Error for invalid options or calibration, or a non-positive pixel σ.
  Msckf(const sensor::Calibration& calibration, const MsckfOptions& options,
        const InitialState& initial);

  void AddImu(const sensor::ImuSample& sample);
  void AddFrame(const sensor::FeatureFrame& frame);
  /// Processes the frames still waiting for IMU data.
  void Finish();

  /// One estimate per processed frame, in time order.
  const std::vector<EstimateSample>& estimates() const { return estimates_; }
  const State& state() const { return state_; }
  MsckfSummary summary() const;

 private:
  void ProcessReadyFrames(bool finishing);
  void ProcessFrame(const sensor::FeatureFrame& frame);

  MsckfOptions options_;
  State state_;
  Propagator propagator_;
  MsckfUpdater updater_;
  std::map<std::uint64_t, FeatureTrack> tracks_;
  std::vector<FeatureTrack> selected_;
  std::vector<sensor::FeatureFrame> pending_;
  std::size_t pending_begin_ = 0;
  long frames_added_ = 0;
  double last_frame_t_ = -1e300;
  std::uint64_t next_frame_ = 0;
  std::vector<EstimateSample> estimates_;
  MsckfSummary summary_;
};

/// Runs the MSCKF over a stereo dataset, feeding IMU samples and frames in time order (an
/// IMU sample before a frame at the same time). Throws Error for a pose-mode dataset, a
/// dataset without IMU samples, or any bad value (see Msckf).
std::vector<EstimateSample> RunMsckf(const sensor::Dataset& dataset, const MsckfOptions& options,
                                     const InitialState& initial, MsckfSummary* summary = nullptr);

}  // namespace oat::estimation
