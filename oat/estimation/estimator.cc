#include "oat/estimation/estimator.h"

#include <stdexcept>

#include "oat/common/error.h"

namespace oat::estimation {
namespace {

/// Runs `f`, prefixing the message of an Error it throws with `prefix`.
template <typename F>
void Prefixed(const std::string& prefix, F&& f) {
  try {
    f();
  } catch (const Error& e) {
    throw Error(prefix + e.what());
  }
}

}  // namespace

void EstimatorOptions::Validate() const {
  Prefixed("msckf.", [&] { msckf.Validate(); });
  Prefixed("pose_ekf.", [&] { pose_ekf.Validate(); });
  Prefixed("batch.", [&] { batch.Validate(); });
}

EstimatorRun RunEstimator(const sensor::Dataset& dataset, const EstimatorOptions& options) {
  return RunEstimator(dataset, options, InitialStateFromGroundTruth(dataset));
}

EstimatorRun RunEstimator(const sensor::Dataset& dataset, const EstimatorOptions& options,
                          const InitialState& initial) {
  options.Validate();
  EstimatorRun run;
  run.mode = dataset.calibration.mode;
  if (options.estimator == EstimatorKind::kBatch) {
    CheckBatchSensor(run.mode);  // before an MSCKF start would fail on pose data
    std::vector<EstimateSample> msckf;
    if (options.batch.initialisation == BatchInitialisation::kMsckf) {
      msckf = RunMsckf(dataset, options.msckf, initial, &run.msckf);
      run.warnings = run.msckf.warnings;
    }
    run.estimates = RunBatch(dataset, options.batch, initial, &run.batch, &msckf);
    run.report = run.batch.BriefReport();
    run.warnings.insert(run.warnings.end(), run.batch.warnings.begin(), run.batch.warnings.end());
  } else if (run.mode == sensor::SensorMode::kStereo) {
    run.estimates = RunMsckf(dataset, options.msckf, initial, &run.msckf);
    run.report = run.msckf.BriefReport();
    run.warnings = run.msckf.warnings;
  } else {
    run.estimates = RunPoseEkf(dataset, options.pose_ekf, initial, &run.pose_ekf);
    run.report = run.pose_ekf.BriefReport();
    run.warnings = run.pose_ekf.warnings;
  }
  return run;
}

}  // namespace oat::estimation
