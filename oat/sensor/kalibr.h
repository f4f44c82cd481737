#pragma once

/// Kalibr's calibration files in and out of OAT's rig (`Calibration`), docs/file_formats.md
/// ("Kalibr"):
///
///     const sensor::Calibration rig =
///         sensor::ImportKalibrFiles("camchain-imucam.yaml", "imu.yaml", sensor::Calibration{});
///     const sensor::KalibrFiles files = sensor::ExportKalibr(rig);  // files.camchain, .imu
///
/// The camchain (Kalibr's camchain.yaml / camchain-imucam.yaml, OpenVINS's
/// kalibr_imucam_chain.yaml) holds per camera `camera_model`, `intrinsics` [fu fv pu pv],
/// `distortion_model`, `distortion_coeffs`, `resolution` [w h], `timeshift_cam_imu`,
/// `rostopic`, `cam_overlaps` and the 4×4 transforms
///
///   T_cam_imu = T_CI = T_IC⁻¹   (maps IMU-frame points into the camera frame; Kalibr),
///   T_imu_cam = T_IC            (the camera in the IMU frame; OpenVINS),
///   T_cn_cnm1 = T_C1C0 = T_C0C1⁻¹ (cam1 only: maps cam0-frame points into cam1).
///
/// The IMU file is Kalibr's input imu.yaml (flat: `accelerometer_noise_density`,
/// `accelerometer_random_walk`, `gyroscope_noise_density`, `gyroscope_random_walk`,
/// `update_rate`, `rostopic`) or the same nested under `imu0:` with `T_i_b`, `model` and
/// `time_offset` (Kalibr's results, OpenVINS's kalibr_imu_chain.yaml). Kalibr's noise
/// figures are continuous-time densities, as `ImuNoise`'s: they are copied unchanged.
///
/// An imported calibration is the user's best guess of T_IC, so it is `T_IC_initial` (the
/// planners' nominal, the estimators' start) and `T_IC_true` too (a simulation may
/// override the truth). What Kalibr does not give (camera rate, pixel noise, the pose
/// sensor, the prior σ) is taken from `base`.

#include <Eigen/Core>
#include <string>

#include "oat/sensor/calibration.h"

namespace oat::sensor {

/// How far a 4×4 transform's rotation may be from orthonormal, max |RᵀR − I|, and its
/// bottom row from (0 0 0 1); a rotation must also have det R > 0.
inline constexpr double kTransformOrthonormalityTolerance = 1e-6;
/// The longest translation of a rig's transform [m] (and so no sum of them overflows).
inline constexpr double kMaxRigOffset = 100.0;
/// How far two routes to cam1's pose (T_cn_cnm1 and cam1's own T_cam_imu) may disagree,
/// in position [m] and angle [rad].
inline constexpr double kChainConsistencyTolerance = 1e-5;

/// The rig's pose as a homogeneous 4×4 matrix [R p; 0 1].
Eigen::Matrix4d TransformMatrix(const RigidTransform& T);

/// The transform of a 4×4 matrix; throws Error naming `field` (the file, the camera and
/// the key) and the value unless its bottom row is (0 0 0 1) and its rotation orthonormal
/// with det +1, within kTransformOrthonormalityTolerance, its translation no longer than
/// kMaxRigOffset, and every entry finite.
RigidTransform TransformFromMatrix(const Eigen::Matrix4d& T, const std::string& field);

/// A rig from the texts of a camchain and an IMU file (`*_source` names them in errors;
/// each is at most limits::kMaxCalibrationFileBytes), over `base`. Throws Error naming the
/// file, the camera, the key and the value for anything OAT cannot keep: a camera model
/// other than pinhole, a distortion model other than none, radtan or equidistant, other
/// than two cameras, a bad 4×4, an unknown or missing key, a wrong type, a non-finite
/// number, an IMU frame other than the body's (T_i_b ≠ I), a non-zero IMU time offset.
Calibration ImportKalibr(const std::string& camchain_text, const std::string& camchain_source,
                         const std::string& imu_text, const std::string& imu_source,
                         const Calibration& base);

/// ImportKalibr of two files.
Calibration ImportKalibrFiles(const std::string& camchain_path, const std::string& imu_path,
                              const Calibration& base);

/// Which extrinsic of the rig an export writes.
enum class ExportedExtrinsics { kInitial, kTrue };

/// The texts of Kalibr's files for a rig: a camchain-imucam (cam0, cam1 with T_cam_imu,
/// cam1 with T_cn_cnm1) and Kalibr's flat input imu.yaml.
struct KalibrFiles {
  std::string camchain;
  std::string imu;
};

/// Kalibr's files of a stereo rig, with T_IC_initial (or T_IC_true) as T_cam_imu⁻¹. A topic
/// the rig does not hold is written as /cam0/image_raw, /cam1/image_raw, /imu0.
KalibrFiles ExportKalibr(const Calibration& rig,
                         ExportedExtrinsics extrinsics = ExportedExtrinsics::kInitial);

/// The rig as calibration.yaml holds it (CalibrationToYaml, what `--calibration` reads), with
/// a comment on the conventions of an imported rig first.
std::string ImportedRigText(const Calibration& rig, const std::string& camchain_path,
                            const std::string& imu_path);

}  // namespace oat::sensor
