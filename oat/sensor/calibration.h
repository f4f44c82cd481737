#pragma once

/// The sensor rig: the one description of the IMU and the camera that the planners'
/// model, the simulator and the estimators all use (docs/architecture.md).
///
/// `Calibration` is the rig as a dataset's calibration.yaml records it: the IMU's rate and
/// noise figures, the stereo camera's rate, intrinsics, baseline and pixel noise, the pose
/// sensor's noise, and the IMU–camera extrinsic T_IC twice — the true value (ground truth,
/// which a simulator knows) and the nominal value (the initial guess an estimator starts
/// from and the planners plan for), with the prior standard deviations of that guess.
/// `PriorStdDevs` is the rest of the prior both the filter and the planners start from:
/// the IMU state's. Defaults are those of docs/math.md §9–10 (ADIS16448, the paper's
/// camera).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>

#include "oat/common/archive.h"

namespace oat::sensor {

/// A rigid transform T_AB: p_AB (B's origin in A) and q_AB (rotates B-vectors into A).
struct RigidTransform {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();

  /// T_AB · x_B.
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return q * x + p; }
  /// T_AB · T_BC.
  RigidTransform operator*(const RigidTransform& other) const {
    return {q * other.p + p, (q * other.q).normalized()};
  }
  RigidTransform Inverse() const {
    const Eigen::Quaterniond q_inv = q.conjugate();
    return {-(q_inv * p), q_inv};
  }

  /// Files hold it as T_IC, the only transform they carry.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("p_IC", &p);
    a->Visit("q_IC", &q);
  }
  /// Throws Error unless p is finite and q a unit quaternion (within 1e-6).
  void Validate() const;
};

/// The default rig's T_IC, the one `oat defaults rig` prints, the simulator flies and the
/// planners plan for: the left camera 10 cm ahead of the IMU, looking along x_I
/// (z_C = x_I, x_C = −y_I; q_IC = (−½, ½, −½, ½) in the order x, y, z, w).
RigidTransform DefaultExtrinsics();

/// The plausible range of a rig's sizes (an absurd value, 1e9 px or 1e7 Hz, is refused where
/// it is read, naming the field, rather than flown): image sides up to 65536 px, IMU rates
/// to 100 kHz, camera rates to 10 kHz (the simulator's own bound, the physics rate, is
/// lower), a rate of at least 0.01 Hz, a stereo baseline up to 10 m.
inline constexpr double kMaxImageSide = 65536, kMaxImuRate = 1e5, kMaxCameraRate = 1e4,
                        kMinRate = 0.01, kMaxBaseline = 10.0;
/// An exposure up to 1 s and a line time up to 1 ms (a 1000-row readout of 1 s): beyond
/// either, the value is in the wrong unit.
inline constexpr double kMaxExposureTime = 1.0, kMaxLineTime = 1e-3;
/// A camera–IMU time offset up to 1 s either way (beyond, it is in the wrong unit or the
/// clocks were never synchronised), its σ from 1e-9 s; the σ assumed when a rig gives none:
/// 10 ms, OpenVINS' prior on calib_cam_timeoffset.
inline constexpr double kMaxTimeOffset = 1.0, kMinTimeOffsetStd = 1e-9,
                        kDefaultTimeOffsetPriorStd = 0.01;

/// Continuous-time IMU noise (RotorS' ADIS16448 defaults). A sample's white noise has
/// standard deviation density/√Δt; a bias steps by random_walk·√Δt per sample.
struct ImuNoise {
  double gyro_noise_density = 3.39e-4;  ///< σ_g  [rad/s/√Hz]
  double gyro_random_walk = 3.88e-5;    ///< σ_bg [rad/s²/√Hz]
  double accel_noise_density = 4e-3;    ///< σ_a  [m/s²/√Hz]
  double accel_random_walk = 6e-3;      ///< σ_ba [m/s³/√Hz]
};

/// A pinhole camera without distortion: u = fx x/z + cx, v = fy y/z + cy.
struct PinholeCamera {
  int width = 752;   ///< [px]
  int height = 480;  ///< [px]
  double fx = 458.654;
  double fy = 457.296;
  double cx = 367.215;
  double cy = 248.375;

  /// Projects a point in the camera frame (z > 0 assumed) to pixels.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_C) const {
    return {fx * p_C.x() / p_C.z() + cx, fy * p_C.y() / p_C.z() + cy};
  }
  /// The unit-depth ray (x/z, y/z, 1) through a pixel.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const {
    return {(pixel.x() - cx) / fx, (pixel.y() - cy) / fy, 1.0};
  }
  /// Whether a pixel lies inside the image, [0, width) × [0, height).
  bool Contains(const Eigen::Vector2d& pixel) const {
    return pixel.x() >= 0.0 && pixel.x() < width && pixel.y() >= 0.0 && pixel.y() < height;
  }
};

/// Which exteroceptive sensor a dataset carries.
enum class SensorMode { kStereo, kPose };

}  // namespace oat::sensor

template <>
struct oat::EnumNames<oat::sensor::SensorMode> {
  static constexpr std::array<std::pair<sensor::SensorMode, std::string_view>, 2> kValues{
      {{sensor::SensorMode::kStereo, "stereo"}, {sensor::SensorMode::kPose, "pose"}}};
};

namespace oat::sensor {

inline std::string SensorModeName(SensorMode mode) { return std::string(EnumName(mode)); }
/// Parses "stereo" or "pose"; Error naming `field` otherwise.
inline SensorMode ParseSensorMode(const std::string& text, const std::string& field) {
  return ParseEnum<SensorMode>(text, field);
}

/// A camera's projection model. Only the pinhole model is modelled; Kalibr's others (omni,
/// eucm, ds) are refused when a calibration is imported (oat/sensor/kalibr.h).
enum class CameraModel { kPinhole };

/// A lens distortion model, by Kalibr's names: none; radtan (radial-tangential, k1 k2 p1
/// p2); equidistant (Kannala–Brandt fisheye, k1 k2 k3 k4).
enum class DistortionModel { kNone, kRadTan, kEquidistant };

}  // namespace oat::sensor

template <>
struct oat::EnumNames<oat::sensor::CameraModel> {
  static constexpr std::array<std::pair<sensor::CameraModel, std::string_view>, 1> kValues{
      {{sensor::CameraModel::kPinhole, "pinhole"}}};
};
template <>
struct oat::EnumNames<oat::sensor::DistortionModel> {
  static constexpr std::array<std::pair<sensor::DistortionModel, std::string_view>, 3> kValues{
      {{sensor::DistortionModel::kNone, "none"},
       {sensor::DistortionModel::kRadTan, "radtan"},
       {sensor::DistortionModel::kEquidistant, "equidistant"}}};
};

namespace oat::sensor {

/// A camera's lens distortion as a calibration gives it: read, kept, written back, and
/// applied and inverted by oat/sensor/distortion.h (Distort, Undistort, ProjectDistorted,
/// UnprojectDistorted).
struct Distortion {
  DistortionModel model = DistortionModel::kNone;
  /// radtan: k1 k2 p1 p2; equidistant: k1 k2 k3 k4; none: zeros.
  Eigen::Vector4d coeffs = Eigen::Vector4d::Zero();

  /// Whether pixels are those of the pinhole model: no model, or zero coefficients (a
  /// rectified image).
  bool IsIdentity() const { return model == DistortionModel::kNone || coeffs.isZero(0.0); }

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("model", &model);
    a->Visit("coeffs", &coeffs);
  }
  /// Throws Error for non-finite coefficients, or non-zero ones with model none.
  void Validate() const;
};

/// The right camera C1 with its own intrinsics, image size and lens, and its pose T_C0C1 in
/// the left camera C0: what a calibration of a stereo pair (Kalibr's cam1) gives.
struct RightCamera {
  PinholeCamera camera;
  Distortion distortion;
  RigidTransform T_C0C1{Eigen::Vector3d(0.11, 0.0, 0.0), Eigen::Quaterniond::Identity()};
  std::optional<std::string> rostopic;  ///< kept for the round trip to Kalibr
  /// Kalibr's cam1 timeshift_cam_imu [s]: kept for the round trip. A stereo frame has one
  /// stamp in OAT, so the estimators apply the left camera's (and warn when this differs).
  std::optional<double> timeshift_cam_imu;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("width", &camera.width, InRange{1, kMaxImageSide});
    a->Visit("height", &camera.height, InRange{1, kMaxImageSide});
    Packed<4> intrinsics{{&camera.fx, &camera.fy, &camera.cx, &camera.cy}};
    a->Visit("intrinsics", &intrinsics);
    a->Visit("distortion", &distortion);
    a->Visit("p_C0C1", &T_C0C1.p);
    a->Visit("q_C0C1", &T_C0C1.q);
    a->Visit("timeshift_cam_imu", &timeshift_cam_imu, InRange{-kMaxTimeOffset, kMaxTimeOffset});
    a->Visit("rostopic", &rostopic);
  }
  /// Throws Error naming the field (image size, focal lengths > 0, unit q_C0C1).
  void Validate() const;
};

/// The upper bound of every angle's standard deviation [rad]: a σ above π/2 is an angle
/// given in degrees.
struct AngleStdDev {
  double lo = 0.0;
  std::string operator()(double v) const;
};

/// How far from 1 a quaternion's norm may be, in every file, section and option (they are
/// written with enough digits; a normalised quaternion typed with 7 digits passes).
inline constexpr double kUnitQuaternionTolerance = 1e-6;

/// Throws Error("<field> = (x y z w) has norm N: must be a unit quaternion (within 1e-6)")
/// unless `q` is finite and of unit norm within kUnitQuaternionTolerance: the rule of
/// every section (calibration, rigs, options) and of --q-ic.
void CheckUnitQuaternion(const std::string& field, const Eigen::Quaterniond& q);

struct Calibration {
  SensorMode mode = SensorMode::kStereo;

  double imu_rate = 400.0;  ///< [Hz]
  ImuNoise imu_noise;

  double camera_rate = 10.0;  ///< [Hz], also the pose sensor's rate
  PinholeCamera camera;       ///< the left camera C0's; the right one's too unless `right`
  /// Without `right`, the right camera C1 sits at (baseline, 0, 0) in the left camera C0,
  /// same orientation; with it, baseline = |p_C0C1| (what the planners' landmark model
  /// uses).
  double baseline = 0.11;    ///< [m]
  double pixel_noise = 1.0;  ///< σ [px] per image coordinate

  // What a calibration tool (Kalibr, oat/sensor/kalibr.h) says of the cameras beyond the
  // above; each is optional and absent from a file when unset, so a rig without them reads
  // and writes as before issue 30.
  std::optional<CameraModel> camera_model;  ///< absent: pinhole
  std::optional<Distortion> distortion;     ///< the left camera's lens; absent: none
  std::optional<RightCamera> right;         ///< the right camera's own description
  /// Kalibr's timeshift_cam_imu [s] (t_imu = t_cam + shift): the camera–IMU time offset
  /// t_d, a frame stamped t taken at IMU time t + t_d (docs/math.md §1, §10). The estimators
  /// apply it (absent: 0), and with calibrate_time_offset start from it as their guess.
  std::optional<double> timeshift_cam_imu;
  /// σ [s] of timeshift_cam_imu as a guess: t_d's prior in the estimators and the planners
  /// when they estimate it (absent: kDefaultTimeOffsetPriorStd).
  std::optional<double> timeshift_prior_std;
  std::optional<std::string> camera_rostopic;  ///< kept for the round trip to Kalibr
  std::optional<std::string> imu_rostopic;     ///< kept for the round trip to Kalibr
  /// The exposure time t_e [s] (absent: 0, an instantaneous exposure). A frame's time stamp
  /// is the middle of its first row's exposure. The simulator smears features over it
  /// (docs/simulation.md, "Camera effects"); a blur-aware estimator predicts the smear.
  std::optional<double> exposure_time;
  /// The rolling shutter's line time t_r [s] (absent: 0, a global shutter): row r is exposed
  /// r·t_r after row 0.
  std::optional<double> line_time;

  double pose_position_noise = 0.01;     ///< pose sensor σ per axis [m]
  double pose_orientation_noise = 0.01;  ///< pose sensor σ per axis [rad] (right perturbation)

  RigidTransform T_IC_true = DefaultExtrinsics();     ///< the left camera in I: ground truth
  RigidTransform T_IC_initial = DefaultExtrinsics();  ///< the estimator's (and the planner's
                                                      ///< nominal) initial guess
  double prior_std_p_IC = 0.05;                       ///< σ of the initial guess per axis [m]
  double prior_std_q_IC = 0.017453292519943295;       ///< σ per axis [rad] (1°)

  /// The time offset t_d's guess [s]: timeshift_cam_imu, 0 when absent.
  double TimeOffset() const { return timeshift_cam_imu.value_or(0.0); }
  /// σ of that guess [s]: timeshift_prior_std, kDefaultTimeOffsetPriorStd when absent.
  double TimeOffsetPriorStd() const {
    return timeshift_prior_std.value_or(kDefaultTimeOffsetPriorStd);
  }
  /// t_e [s], 0 when absent.
  double ExposureTime() const { return exposure_time.value_or(0.0); }
  /// t_r [s], 0 when absent.
  double LineTime() const { return line_time.value_or(0.0); }

  /// T_C0C1, the right camera in the left one.
  RigidTransform T_C0C1() const {
    if (right) return right->T_C0C1;
    return {Eigen::Vector3d(baseline, 0.0, 0.0), Eigen::Quaterniond::Identity()};
  }
  /// The right camera's intrinsics and image size.
  const PinholeCamera& RightIntrinsics() const { return right ? right->camera : camera; }

  /// The layout of calibration.yaml: sensor, then the sections imu, camera, pose_sensor and
  /// extrinsics.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("sensor", &mode);
    SerializeSensors(a);
    a->Group("extrinsics", [this](auto* g) {
      g->Visit("true", &T_IC_true);
      g->Visit("initial", &T_IC_initial);
      SerializeExtrinsicPrior(g);
    });
  }
  /// The sections imu, camera and pose_sensor.
  template <typename Archive>
  void SerializeSensors(Archive* a) {
    a->Group("imu", [this](auto* g) {
      g->Visit("rate", &imu_rate, InRange{kMinRate, kMaxImuRate});
      g->Visit("gyro_noise_density", &imu_noise.gyro_noise_density, NonNegative());
      g->Visit("gyro_random_walk", &imu_noise.gyro_random_walk, NonNegative());
      g->Visit("accel_noise_density", &imu_noise.accel_noise_density, NonNegative());
      g->Visit("accel_random_walk", &imu_noise.accel_random_walk, NonNegative());
      g->Visit("rostopic", &imu_rostopic);
    });
    a->Group("camera", [this](auto* g) {
      g->Visit("rate", &camera_rate, InRange{kMinRate, kMaxCameraRate});
      g->Visit("width", &camera.width, InRange{1, kMaxImageSide});
      g->Visit("height", &camera.height, InRange{1, kMaxImageSide});
      Packed<4> intrinsics{{&camera.fx, &camera.fy, &camera.cx, &camera.cy}};
      g->Visit("intrinsics", &intrinsics);
      g->Visit("baseline", &baseline, InRange{0, kMaxBaseline});
      g->Visit("pixel_noise", &pixel_noise, NonNegative());
      g->Visit("model", &camera_model);
      g->Visit("distortion", &distortion);
      g->Visit("timeshift_cam_imu", &timeshift_cam_imu, InRange{-kMaxTimeOffset, kMaxTimeOffset});
      g->Visit("timeshift_prior_std", &timeshift_prior_std,
               InRange{kMinTimeOffsetStd, kMaxTimeOffset});
      g->Visit("exposure_time", &exposure_time, InRange{0, kMaxExposureTime});
      g->Visit("line_time", &line_time, InRange{0, kMaxLineTime});
      g->Visit("rostopic", &camera_rostopic);
      g->Visit("right", &right);
    });
    a->Group("pose_sensor", [this](auto* g) {
      g->Visit("position_noise", &pose_position_noise, NonNegative());
      g->Visit("orientation_noise", &pose_orientation_noise, AngleStdDev{0.0});
    });
  }
  /// extrinsics.prior_std_p_IC and prior_std_q_IC.
  template <typename Archive>
  void SerializeExtrinsicPrior(Archive* g) {
    g->Visit("prior_std_p_IC", &prior_std_p_IC, NonNegative());
    g->Visit("prior_std_q_IC", &prior_std_q_IC, AngleStdDev{0.0});
  }

  /// Throws Error naming the first invalid field (non-positive rates, noise, image size,
  /// focal lengths; non-unit quaternions; non-finite values; an angle's σ above π/2; with
  /// `right`, a baseline other than |p_C0C1|).
  void Validate() const;
};

/// The tolerances of CheckModelledCameras: T_C0C1 is a pure x translation with identity
/// rotation when its y and z are within 1e-6 m of 0 and its rotation angle within 1e-6 rad.
/// Two cameras' intrinsics are the same (SameIntrinsics) within 1e-9 px.
inline constexpr double kStereoOffsetTolerance = 1e-6;    ///< [m]
inline constexpr double kStereoRotationTolerance = 1e-6;  ///< [rad]
inline constexpr double kIntrinsicsTolerance = 1e-9;      ///< [px]

/// Whether two cameras have the same image size and intrinsics within kIntrinsicsTolerance.
bool SameIntrinsics(const PinholeCamera& a, const PinholeCamera& b);

/// Throws Error, naming `user` (who models the cameras: "the simulator"), the field, its
/// value and what is supported, unless a stereo rig's cameras are what the simulator, the
/// estimators and the planners' landmark model model: the right camera at (baseline, 0, 0)
/// in the left one with the same orientation. Lens distortion and right intrinsics of their
/// own pass: the estimators undistort each camera's pixels to the left camera's ideal
/// pinhole (oat/estimation/feature_model.h), and the planners' landmark model plans with
/// that pinhole approximation (docs/observability.md). A pose rig passes.
void CheckModelledCameras(const Calibration& rig, std::string_view user);

/// Standard deviations of the initial IMU-state covariance, per axis (the IMU state starts
/// at the truth, biases at zero; docs/math.md §10). With the rig's extrinsic prior
/// (Calibration::prior_std_p_IC, prior_std_q_IC) it is the prior P_0 of the filters and,
/// inverted, the planners' B_0 = P_0⁻¹.
struct PriorStdDevs {
  double position = 1e-3;     ///< [m]
  double orientation = 1e-3;  ///< [rad]
  double velocity = 1e-3;     ///< [m/s]
  double gyro_bias = 1e-2;    ///< [rad/s]
  double accel_bias = 1e-1;   ///< [m/s²]

  /// The plausible range of every σ (docs/estimation.md, "The prior"): from 1e-9 (σ² = 1e-18
  /// still inverts in double precision; 1e-300 squared underflows to 0 and made the
  /// information NaN) to a bound far beyond any initial uncertainty.
  static constexpr double kMinStdDev = 1e-9;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("position", &position, InRange{kMinStdDev, 1e4});
    a->Visit("orientation", &orientation, AngleStdDev{kMinStdDev});
    a->Visit("velocity", &velocity, InRange{kMinStdDev, 1e3});
    a->Visit("gyro_bias", &gyro_bias, InRange{kMinStdDev, 10.0});
    a->Visit("accel_bias", &accel_bias, InRange{kMinStdDev, 100.0});
  }

  /// σ per tangent coordinate, [δp δθ δv δb_g δb_a] then [δp_IC δθ_IC] (the order of the
  /// filter state and of the visual-inertial model), from this and the extrinsic σ.
  Eigen::Matrix<double, 21, 1> WithExtrinsics(double sigma_p_IC, double sigma_q_IC) const;
  Eigen::Matrix<double, 21, 1> WithExtrinsics(const Calibration& rig) const {
    return WithExtrinsics(rig.prior_std_p_IC, rig.prior_std_q_IC);
  }

  /// Throws Error naming the field ("<prefix>.position = -1: must be in [1e-09, 10000]").
  void Validate(const std::string& prefix = "") const { ValidateFields(*this, prefix); }
};

}  // namespace oat::sensor
