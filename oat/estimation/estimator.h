#pragma once

/// One entry point for `oat estimate`: the estimator that fits the dataset's sensor — the
/// MSCKF for stereo data, the pose EKF for pose data — from the ground-truth initial state
/// of docs/math.md §10 (or a given one).
///
///     const oat::sensor::Dataset dataset = oat::sensor::ReadDataset(dir);
///     const oat::estimation::EstimatorRun run = oat::estimation::RunEstimator(dataset, {});
///     oat::estimation::WriteEstimates(dir + "/estimates.csv", run.estimates);
///     std::puts(run.report.c_str());

#include <string>
#include <vector>

#include "oat/estimation/estimate.h"
#include "oat/estimation/msckf.h"
#include "oat/estimation/pose_ekf.h"
#include "oat/sensor/dataset.h"

namespace oat::estimation {

struct EstimatorOptions {
  MsckfOptions msckf;       ///< used for stereo datasets
  PoseEkfOptions pose_ekf;  ///< used for pose datasets

  /// Throws Error naming the field ("msckf.max_clones = 1: must be >= 2").
  void Validate() const;
};

struct EstimatorRun {
  sensor::SensorMode mode = sensor::SensorMode::kStereo;
  std::vector<EstimateSample> estimates;
  MsckfSummary msckf;       ///< filled for stereo datasets
  PoseEkfSummary pose_ekf;  ///< filled for pose datasets
  std::string report;       ///< the summary's BriefReport()
  std::vector<std::string> warnings;
};

/// Runs RunMsckf or RunPoseEkf by dataset.calibration.mode from
/// InitialStateFromGroundTruth(dataset). Throws Error as those do.
EstimatorRun RunEstimator(const sensor::Dataset& dataset, const EstimatorOptions& options);
/// The same from a given initial state.
EstimatorRun RunEstimator(const sensor::Dataset& dataset, const EstimatorOptions& options,
                          const InitialState& initial);

}  // namespace oat::estimation
