#pragma once

/// One entry point for `oat estimate`: the filter that fits the dataset's sensor — the
/// MSCKF for stereo data, the pose EKF for pose data — or the batch estimator (stereo data;
/// batch_estimator.h), from the ground-truth initial state of docs/math.md §10 (or a given
/// one).
///
///     const oat::sensor::Dataset dataset = oat::sensor::ReadDataset(dir);
///     const oat::estimation::EstimatorRun run = oat::estimation::RunEstimator(dataset, {});
///     oat::estimation::WriteEstimates(dir + "/estimates.csv", run.estimates);
///     std::puts(run.report.c_str());

#include <yaml-cpp/yaml.h>

#include <string>
#include <string_view>
#include <vector>

#include "oat/estimation/batch_estimator.h"
#include "oat/estimation/estimate.h"
#include "oat/estimation/msckf.h"
#include "oat/estimation/pose_ekf.h"
#include "oat/sensor/dataset.h"

namespace oat::estimation {

enum class EstimatorKind {
  kFilter,  ///< the MSCKF (stereo datasets) or the pose EKF (pose datasets)
  kBatch,   ///< the batch estimator (stereo datasets)
};

}  // namespace oat::estimation

template <>
struct oat::EnumNames<oat::estimation::EstimatorKind> {
  static constexpr std::array<std::pair<estimation::EstimatorKind, std::string_view>, 2> kValues{
      {{estimation::EstimatorKind::kFilter, "filter"},
       {estimation::EstimatorKind::kBatch, "batch"}}};
};

namespace oat::estimation {

struct EstimatorOptions {
  EstimatorKind estimator = EstimatorKind::kFilter;
  MsckfOptions msckf;       ///< the filter for stereo datasets (and the batch's kMsckf start)
  PoseEkfOptions pose_ekf;  ///< the filter for pose datasets
  BatchOptions batch;       ///< with EstimatorKind::kBatch
  /// The filters' progress (measurement time, last time), for a command's progress line;
  /// not a field of the file (the batch's is batch.progress).
  FilterProgress progress;

  /// Throws Error naming the field ("msckf.max_clones = 1: must be >= 2").
  void Validate() const;
};

struct EstimatorRun {
  sensor::SensorMode mode = sensor::SensorMode::kStereo;
  std::vector<EstimateSample> estimates;
  MsckfSummary msckf;       ///< filled for stereo datasets
  PoseEkfSummary pose_ekf;  ///< filled for pose datasets
  BatchSummary batch;       ///< filled by the batch estimator
  std::string report;       ///< the summary's BriefReport()
  std::vector<std::string> warnings;
};

/// Runs RunMsckf or RunPoseEkf by dataset.calibration.mode, or RunBatch (after the MSCKF
/// when the batch starts from its estimates), from InitialStateFromGroundTruth(dataset).
/// Throws Error as those do.
EstimatorRun RunEstimator(const sensor::Dataset& dataset, const EstimatorOptions& options);
/// The same from a given initial state.
EstimatorRun RunEstimator(const sensor::Dataset& dataset, const EstimatorOptions& options,
                          const InitialState& initial);

// ---------------------------------------------------------------------------------------
// The estimator section of a configuration file (`oat defaults estimator` prints every
// field with its default): the MSCKF's fields at its top level, `pose_ekf:` and `batch:`
// beneath, each holding any field of its options but those it shares with the MSCKF
// (calibrate_extrinsics, prior, propagation, and the batch's calibrate_time_offset,
// rolling_shutter, pixel_noise_scale and blur_aware): one run uses
// one estimator, so these are given once, at the top, and are written there only; in a
// sub-section they are an error.

/// The fields the batch estimator shares with the MSCKF, which default to the MSCKF's.
inline constexpr const char* kBatchSharedKeys[] = {"calibrate_extrinsics", "calibrate_time_offset",
                                                   "rolling_shutter",      "pixel_noise_scale",
                                                   "blur_aware",           "prior",
                                                   "propagation"};
/// The fields the pose EKF shares with the MSCKF, likewise.
inline constexpr const char* kPoseEkfSharedKeys[] = {"calibrate_extrinsics", "prior",
                                                     "propagation"};
/// `batch` with those fields set from `msckf`.
BatchOptions SharedBatchOptions(const MsckfOptions& msckf, BatchOptions batch = {});
/// The estimator section, pose_ekf and batch included, validated as EstimatorOptions (which
/// estimator runs, EstimatorOptions::estimator, is the caller's); errors name the field with
/// `where`.
EstimatorOptions ReadEstimatorOptions(const YAML::Node& node, std::string_view where);
/// The estimator section of a run of the `mode` filter: every field it uses (the shared ones
/// from that filter's options) and the other filter's own, so that ReadEstimatorOptions
/// reads it back to the same run.
YAML::Node EstimatorSection(const EstimatorOptions& options, sensor::SensorMode mode);

}  // namespace oat::estimation
