#include "oat/estimation/estimator.h"

#include <optional>
#include <stdexcept>
#include <utility>

#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"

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
  const auto& blur = options.estimator == EstimatorKind::kBatch ? options.batch.blur_aware
                                                                : options.msckf.blur_aware;
  if (run.mode == sensor::SensorMode::kPose && blur && blur->enabled) {
    throw Error("blur_aware.enabled = true: a pose dataset has no pixels to weight");
  }
  if (run.mode == sensor::SensorMode::kPose && options.msckf.CalibratesTimeOffset()) {
    throw Error(
        "calibrate_time_offset = true: the pose EKF does not estimate a time offset (the MSCKF "
        "and the batch estimator do, from stereo data)");
  }
  if (run.mode == sensor::SensorMode::kPose && options.msckf.RollingShutter()) {
    throw Error(
        "rolling_shutter = true: a pose dataset has no pixel rows (the MSCKF and the batch "
        "estimator model the rolling shutter, from stereo data)");
  }
  if (options.estimator == EstimatorKind::kBatch) {
    CheckBatchSensor(run.mode);  // before an MSCKF start would fail on pose data
    std::vector<EstimateSample> msckf;
    if (options.batch.initialisation == BatchInitialisation::kMsckf) {
      msckf = RunMsckf(dataset, options.msckf, initial, &run.msckf, options.progress);
      run.warnings = run.msckf.warnings;
    }
    run.estimates = RunBatch(dataset, options.batch, initial, &run.batch, &msckf);
    run.report = run.batch.BriefReport();
    run.warnings.insert(run.warnings.end(), run.batch.warnings.begin(), run.batch.warnings.end());
  } else if (run.mode == sensor::SensorMode::kStereo) {
    run.estimates = RunMsckf(dataset, options.msckf, initial, &run.msckf, options.progress);
    run.report = run.msckf.BriefReport();
    run.warnings = run.msckf.warnings;
  } else {
    run.estimates = RunPoseEkf(dataset, options.pose_ekf, initial, &run.pose_ekf, options.progress);
    run.report = run.pose_ekf.BriefReport();
    run.warnings = run.pose_ekf.warnings;
  }
  // A stereo frame has one stamp: the left camera's offset is the one applied.
  const sensor::Calibration& rig = dataset.calibration;
  if (rig.right && rig.right->timeshift_cam_imu &&
      *rig.right->timeshift_cam_imu != rig.TimeOffset()) {
    run.warnings.push_back(
        "camera.right.timeshift_cam_imu = " + ToString(*rig.right->timeshift_cam_imu) +
        " s differs from the left camera's " + ToString(rig.TimeOffset()) +
        " s: a stereo frame has one stamp, and the left camera's offset is "
        "the one applied");
  }
  if (run.mode == sensor::SensorMode::kPose && rig.TimeOffset() != 0.0) {
    run.warnings.push_back("camera.timeshift_cam_imu = " + ToString(rig.TimeOffset()) +
                           " s is not applied to pose data: the pose EKF takes each pose's stamp "
                           "for the IMU's time");
  }
  return run;
}

EstimatorOptions ReadEstimatorOptions(const YAML::Node& node, std::string_view where_view) {
  const std::string where(where_view);
  // The MSCKF's keys are read (and unknown ones refused) without the pose EKF's section.
  YAML::Node msckf = YAML::Clone(node);
  const bool has_pose = node.IsMap() && node["pose_ekf"];
  const bool has_batch = node.IsMap() && node["batch"];
  if (has_pose) msckf.remove("pose_ekf");
  if (has_batch) msckf.remove("batch");
  EstimatorOptions o;
  o.msckf = ReadValidated(msckf, where, MsckfOptions{});
  // One run uses one estimator, so the fields they share are given once.
  o.pose_ekf.calibrate_extrinsics = o.msckf.calibrate_extrinsics;
  o.pose_ekf.prior = o.msckf.prior;
  o.pose_ekf.propagation = o.msckf.propagation;
  o.batch = SharedBatchOptions(o.msckf);
  // A shared field is given once, in the section itself: the record writes it there only,
  // so a second value in pose_ekf: or batch: would be lost from it (and, for the batch,
  // would run another MSCKF when the batch starts from one).
  const auto refuse_shared = [&](const char* section, const auto& keys) {
    const YAML::Node sub = node[section];
    for (const char* key : keys) {
      if (sub.IsMap() && sub[key]) {
        throw Error(yaml::Field(yaml::Field(where, section), key) +
                    ": give it in the section itself, where it serves every estimator");
      }
    }
  };
  if (has_pose) {
    refuse_shared("pose_ekf", kPoseEkfSharedKeys);
    ReadYaml(node["pose_ekf"], yaml::Field(where, "pose_ekf"), &o.pose_ekf);
  }
  if (has_batch) {
    refuse_shared("batch", kBatchSharedKeys);
    ReadYaml(node["batch"], yaml::Field(where, "batch"), &o.batch);
  }
  try {
    o.Validate();
  } catch (const Error& e) {
    throw Error(yaml::Field(where, e.what()));
  }
  return o;
}

BatchOptions SharedBatchOptions(const MsckfOptions& msckf, BatchOptions batch) {
  batch.calibrate_extrinsics = msckf.calibrate_extrinsics;
  batch.calibrate_time_offset = msckf.calibrate_time_offset;
  batch.rolling_shutter = msckf.rolling_shutter;
  batch.pixel_noise_scale = msckf.pixel_noise_scale;
  batch.blur_aware = msckf.blur_aware;
  batch.prior = msckf.prior;
  batch.propagation = msckf.propagation;
  return batch;
}

YAML::Node EstimatorSection(const EstimatorOptions& o, sensor::SensorMode mode) {
  // The shared fields as the estimator that runs has them (ReadEstimatorOptions gives all).
  MsckfOptions shared = o.msckf;
  if (o.estimator == EstimatorKind::kBatch) {
    shared.calibrate_extrinsics = o.batch.calibrate_extrinsics;
    shared.calibrate_time_offset = o.batch.calibrate_time_offset;
    shared.rolling_shutter = o.batch.rolling_shutter;
    shared.pixel_noise_scale = o.batch.pixel_noise_scale;
    shared.blur_aware = o.batch.blur_aware;
    shared.prior = o.batch.prior;
    shared.propagation = o.batch.propagation;
  } else if (mode == sensor::SensorMode::kPose) {
    shared.calibrate_extrinsics = o.pose_ekf.calibrate_extrinsics;
    shared.prior = o.pose_ekf.prior;
    shared.propagation = o.pose_ekf.propagation;
  }
  YAML::Node node = WriteYaml(shared);
  YAML::Node pose = WriteYaml(o.pose_ekf);
  for (const char* key : kPoseEkfSharedKeys) pose.remove(key);
  node["pose_ekf"] = pose;
  YAML::Node batch = WriteYaml(o.batch);
  for (const char* key : kBatchSharedKeys) batch.remove(key);
  node["batch"] = batch;
  return node;
}

}  // namespace oat::estimation
