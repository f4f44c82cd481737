#pragma once

/// A sensor dataset on disk: one folder, format "oat-dataset-v1", written by `oat simulate`
/// and read by `oat estimate` — or written by anyone from a real robot's log. The layout is
/// documented in docs/file_formats.md:
///
///     DIR/calibration.yaml   format, sensor mode, rates, noise, intrinsics, T_IC true/initial
///     DIR/imu.csv            t,wx,wy,wz,ax,ay,az
///     DIR/features.csv       t,camera,landmark,u,v            (stereo mode)
///     DIR/poses.csv          t,px,py,pz,qx,qy,qz,qw           (pose mode; the left camera in W)
///     DIR/ground_truth.csv   t,px,py,pz,qx,qy,qz,qw,vx,vy,vz,ax,ay,az,wx,wy,wz,
///                            bgx,bgy,bgz,bax,bay,baz          (optional)
///     DIR/landmarks.csv      id,x,y,z                         (optional)
///
/// Numbers are written in their shortest exact decimal form, so a dataset round-trips bit
/// for bit and the same run writes the same bytes. Every file is written atomically.

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "oat/sensor/calibration.h"
#include "oat/sensor/measurements.h"

namespace oat::sensor {

struct Dataset {
  Calibration calibration;
  std::vector<ImuSample> imu;
  std::vector<FeatureFrame> frames;    ///< stereo mode
  std::vector<PoseMeasurement> poses;  ///< pose mode
  std::vector<GroundTruthSample> ground_truth;
  std::vector<Landmark> landmarks;
  YAML::Node metadata;  ///< free-form provenance (seed, trajectory, …), kept in calibration.yaml
};

/// Checks what an estimator relies on and throws Error naming the first violation: a valid
/// calibration; finite values everywhere; strictly increasing IMU and frame times, and
/// non-decreasing ground-truth times; camera indices 0 or 1; unit quaternions.
void ValidateDataset(const Dataset& dataset);

/// Writes `dataset` into `directory` (created if missing). Each file is replaced atomically;
/// files the mode does not use are not written. Validates first, so nothing is written for
/// an invalid dataset.
void WriteDataset(const std::string& directory, const Dataset& dataset);

/// Reads a dataset folder. Errors name the file, line and column of bad data: a missing
/// file, a wrong header, a wrong field count, an unparsable or non-finite number, times out
/// of order, an unknown calibration key.
Dataset ReadDataset(const std::string& directory);

/// An extrinsic transform T_IC as calibration.yaml writes it: {p_IC: [x, y, z], q_IC: [x, y,
/// z, w]}, numbers in their shortest exact form. Experiment metadata and configurations
/// write T_IC through this too, so it is spelled the same in every file.
YAML::Node ExtrinsicsToYaml(const RigidTransform& T_IC);

/// The sensor sections of a calibration — imu:, camera:, pose_sensor:, extrinsics: — as a
/// YAML map, and back into *c. With required = false (configuration files) every section and
/// key is optional and keeps the value already in *c; unknown keys are errors either way.
YAML::Node CalibrationSectionsToYaml(const Calibration& c);
void ReadCalibrationSections(const YAML::Node& node, const std::string& where, bool required,
                             Calibration* c);

/// The calibration file alone, as YAML text and back.
std::string CalibrationToYaml(const Calibration& calibration, const YAML::Node& metadata);
Calibration ParseCalibrationYaml(const std::string& text, const std::string& source,
                                 YAML::Node* metadata = nullptr);

}  // namespace oat::sensor
