#include "oat/sensor/kalibr.h"

#include <Eigen/Geometry>
#include <cmath>
#include <optional>
#include <string_view>
#include <vector>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/format.h"
#include "oat/common/limits.h"
#include "oat/common/so3.h"
#include "oat/common/yaml.h"
#include "oat/sensor/dataset.h"

namespace oat::sensor {
namespace {

// ---------------------------------------------------------------------------------------
// Reading.

// OpenCV writes, and OpenVINS's files start with, "%YAML:1.0", which is no YAML directive
// (yaml-cpp refuses it): it is read as the comment it means to be.
std::string WithoutOpenCvDirective(const std::string& text) {
  if (text.rfind("%YAML:", 0) != 0) return text;
  return "#" + text;
}

YAML::Node ParseText(const std::string& text, const std::string& source) {
  if (static_cast<double>(text.size()) > limits::kMaxCalibrationFileBytes) {
    throw Error(source + ": " + std::to_string(text.size()) +
                " bytes: a Kalibr file may hold at most " +
                ToString(limits::kMaxCalibrationFileBytes) + " bytes");
  }
  const YAML::Node root = yaml::Parse(WithoutOpenCvDirective(text), source);
  if (!root.IsMap()) throw Error(source + ": expected a map of keys");
  return root;
}

Eigen::Matrix4d ReadMatrix4(const YAML::Node& node, const std::string& field) {
  if (!node.IsSequence() || node.size() != 4) {
    throw Error(field + ": expected a 4x4 matrix, a sequence of 4 rows of 4 numbers");
  }
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r) {
    T.row(r) = yaml::ReadVector(node[r], field + "[" + std::to_string(r) + "]", 4).transpose();
  }
  return T;
}

Eigen::Matrix3d ReadMatrix3(const YAML::Node& node, const std::string& field) {
  if (!node.IsSequence() || node.size() != 3) {
    throw Error(field + ": expected a 3x3 matrix, a sequence of 3 rows of 3 numbers");
  }
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r) {
    M.row(r) = yaml::ReadVector(node[r], field + "[" + std::to_string(r) + "]", 3).transpose();
  }
  return M;
}

// -0 written as 0: an inverse of an exact transform gives −0 where a file has 0.
RigidTransform WithoutNegativeZeros(RigidTransform T) {
  T.p = T.p.array() + 0.0;
  T.q.coeffs() = T.q.coeffs().array() + 0.0;
  return T;
}

// A key the reader knows, or nothing.
std::optional<YAML::Node> Optional(const YAML::Node& map, std::string_view key) {
  const YAML::Node child = map[std::string(key)];
  if (!child.IsDefined()) return std::nullopt;
  return child;
}

// One camera of a camchain, as far as it is the camera's own.
struct KalibrCamera {
  PinholeCamera camera;
  Distortion distortion;
  std::optional<RigidTransform> T_IC;    // from T_cam_imu or T_imu_cam
  std::optional<RigidTransform> T_C1C0;  // T_cn_cnm1 (cam1)
  std::optional<double> timeshift;
  std::optional<std::string> rostopic;
};

KalibrCamera ReadCamera(const YAML::Node& root, const std::string& where, int index) {
  const std::string name = "cam" + std::to_string(index);
  const std::string cam = yaml::Field(where, name);
  const YAML::Node node = yaml::Require(root, name, where);
  if (!node.IsMap()) throw Error(cam + ": expected a map of keys");
  std::vector<std::string_view> allowed = {
      "camera_model", "intrinsics", "distortion_model",  "distortion_coeffs", "resolution",
      "T_cam_imu",    "T_imu_cam",  "timeshift_cam_imu", "rostopic",          "cam_overlaps"};
  if (index > 0) allowed.push_back("T_cn_cnm1");
  yaml::CheckKeys(node, cam, allowed);

  KalibrCamera c;
  const std::string model_field = yaml::Field(cam, "camera_model");
  const std::string model = yaml::ReadString(yaml::Require(node, "camera_model", cam), model_field);
  if (model != "pinhole") {
    throw Error(model_field + " = '" + model +
                "': only the pinhole camera model is supported (Kalibr's omni, eucm and ds "
                "are not)");
  }
  const Eigen::VectorXd k =
      yaml::ReadVector(yaml::Require(node, "intrinsics", cam), yaml::Field(cam, "intrinsics"), 4);
  c.camera.fx = k[0];
  c.camera.fy = k[1];
  c.camera.cx = k[2];
  c.camera.cy = k[3];
  for (int i = 0; i < 2; ++i) {
    if (!(k[i] > 0.0)) {
      ThrowFieldError(yaml::Field(cam, "intrinsics") + "[" + std::to_string(i) + "]", k[i],
                      "a focal length must be > 0");
    }
  }
  const YAML::Node resolution = yaml::Require(node, "resolution", cam);
  const std::string resolution_field = yaml::Field(cam, "resolution");
  if (!resolution.IsSequence() || resolution.size() != 2) {
    throw Error(resolution_field + ": expected [width, height] in pixels");
  }
  c.camera.width = yaml::ReadInt(resolution[0], resolution_field + "[0]");
  c.camera.height = yaml::ReadInt(resolution[1], resolution_field + "[1]");
  if (c.camera.width < 1) ThrowFieldError(resolution_field + "[0]", c.camera.width, "must be >= 1");
  if (c.camera.height < 1) {
    ThrowFieldError(resolution_field + "[1]", c.camera.height, "must be >= 1");
  }

  const std::string dist_field = yaml::Field(cam, "distortion_model");
  const std::string dist =
      yaml::ReadString(yaml::Require(node, "distortion_model", cam), dist_field);
  c.distortion.model = ParseEnum<DistortionModel>(dist, dist_field);
  const std::string coeffs_field = yaml::Field(cam, "distortion_coeffs");
  const std::optional<YAML::Node> coeffs = Optional(node, "distortion_coeffs");
  if (c.distortion.model == DistortionModel::kNone &&
      (!coeffs || (coeffs->IsSequence() && coeffs->size() == 0))) {
    c.distortion.coeffs.setZero();
  } else {
    if (!coeffs) throw Error(coeffs_field + ": missing required key");
    c.distortion.coeffs = yaml::ReadVector(*coeffs, coeffs_field, 4);
    if (c.distortion.model == DistortionModel::kNone && !c.distortion.coeffs.isZero(0.0)) {
      throw Error(coeffs_field + " = " + FormatVector(c.distortion.coeffs) +
                  ": must be zeros (or empty) with distortion_model none");
    }
  }

  const std::optional<YAML::Node> T_cam_imu = Optional(node, "T_cam_imu");
  const std::optional<YAML::Node> T_imu_cam = Optional(node, "T_imu_cam");
  if (T_cam_imu && T_imu_cam) {
    throw Error(cam +
                ": both T_cam_imu (Kalibr) and T_imu_cam (OpenVINS) are given: one "
                "pose of the camera, please");
  }
  if (T_cam_imu) {
    const std::string field = yaml::Field(cam, "T_cam_imu");
    c.T_IC = TransformFromMatrix(ReadMatrix4(*T_cam_imu, field), field).Inverse();
  } else if (T_imu_cam) {
    const std::string field = yaml::Field(cam, "T_imu_cam");
    c.T_IC = TransformFromMatrix(ReadMatrix4(*T_imu_cam, field), field);
  }
  if (const std::optional<YAML::Node> T = Optional(node, "T_cn_cnm1")) {
    const std::string field = yaml::Field(cam, "T_cn_cnm1");
    c.T_C1C0 = TransformFromMatrix(ReadMatrix4(*T, field), field);
  }
  if (const std::optional<YAML::Node> t = Optional(node, "timeshift_cam_imu")) {
    c.timeshift = yaml::ReadDouble(*t, yaml::Field(cam, "timeshift_cam_imu"));
  }
  if (const std::optional<YAML::Node> t = Optional(node, "rostopic")) {
    c.rostopic = yaml::ReadString(*t, yaml::Field(cam, "rostopic"));
  }
  if (const std::optional<YAML::Node> o = Optional(node, "cam_overlaps")) {
    const std::string field = yaml::Field(cam, "cam_overlaps");
    if (!o->IsSequence()) throw Error(field + ": expected a sequence of camera indices");
    for (size_t i = 0; i < o->size(); ++i) {
      const int other = yaml::ReadInt((*o)[i], field + "[" + std::to_string(i) + "]");
      if (other != 0 && other != 1) {
        ThrowFieldError(field + "[" + std::to_string(i) + "]", other,
                        "must be 0 or 1 (a stereo pair)");
      }
    }
  }
  return c;
}

void ReadCamchain(const std::string& text, const std::string& source, Calibration* rig) {
  const YAML::Node root = ParseText(text, source);
  const std::string where = source + ":";
  for (const auto& entry : root) {
    const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : std::string();
    if (key != "cam0" && key != "cam1") {
      if (key.rfind("cam", 0) == 0) {
        throw Error(yaml::Field(where, key) +
                    ": OAT models a stereo pair, cam0 and cam1; a chain of more cameras is "
                    "not supported");
      }
      yaml::CheckKeys(root, where, {"cam0", "cam1"});
    }
  }
  if (!root["cam1"]) {
    throw Error(yaml::Field(where, "cam1") +
                ": missing required key (OAT models a stereo pair, cam0 and cam1)");
  }
  const KalibrCamera cam0 = ReadCamera(root, where, 0);
  const KalibrCamera cam1 = ReadCamera(root, where, 1);
  if (!cam0.T_IC) {
    throw Error(yaml::Field(where, "cam0") +
                ": missing required key T_cam_imu (Kalibr) or T_imu_cam (OpenVINS): the "
                "IMU-camera extrinsic (a camchain-imucam file)");
  }
  // cam1's pose in cam0: T_cn_cnm1 (Kalibr), or from cam1's own pose in the IMU (OpenVINS);
  // where both are given they must agree.
  std::optional<RigidTransform> T_C0C1;
  if (cam1.T_C1C0) T_C0C1 = cam1.T_C1C0->Inverse();
  if (cam1.T_IC) {
    const RigidTransform from_imu = cam0.T_IC->Inverse() * *cam1.T_IC;
    if (T_C0C1) {
      const double dp = (from_imu.p - T_C0C1->p).norm();
      const double dq = RotationAngle(from_imu.q, T_C0C1->q);
      if (!(dp <= kChainConsistencyTolerance && dq <= kChainConsistencyTolerance)) {
        throw Error(yaml::Field(where, "cam1") +
                    ": T_cn_cnm1 and T_cam_imu disagree on cam1's "
                    "pose in cam0 by " +
                    ToString(dp) + " m and " + ToString(dq) + " rad (tolerance 1e-05 each)");
      }
    } else {
      T_C0C1 = from_imu;
    }
  }
  if (!T_C0C1) {
    throw Error(yaml::Field(where, "cam1") +
                ": missing required key T_cn_cnm1 (or T_cam_imu / T_imu_cam): cam1's pose");
  }
  rig->mode = SensorMode::kStereo;
  rig->camera = cam0.camera;
  rig->camera_model = CameraModel::kPinhole;
  rig->distortion = cam0.distortion;
  rig->timeshift_cam_imu = cam0.timeshift;
  rig->camera_rostopic = cam0.rostopic;
  RightCamera right;
  right.camera = cam1.camera;
  right.distortion = cam1.distortion;
  right.T_C0C1 = WithoutNegativeZeros(*T_C0C1);
  right.rostopic = cam1.rostopic;
  right.timeshift_cam_imu = cam1.timeshift;
  rig->right = right;
  rig->baseline = right.T_C0C1.p.norm();
  rig->T_IC_initial = WithoutNegativeZeros(*cam0.T_IC);
  rig->T_IC_true = rig->T_IC_initial;
}

double ReadNonNegative(const YAML::Node& map, std::string_view key, const std::string& where) {
  const std::string field = yaml::Field(where, key);
  const double v = yaml::ReadDouble(yaml::Require(map, key, where), field);
  if (!(v >= 0.0)) ThrowFieldError(field, v, "must be >= 0");
  return v;
}

void ReadImu(const std::string& text, const std::string& source, Calibration* rig) {
  const YAML::Node root = ParseText(text, source);
  std::string where = source + ":";
  YAML::Node imu = root;
  const bool nested = static_cast<bool>(root["imu0"]);
  if (nested) {
    for (const auto& entry : root) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : std::string();
      if (key != "imu0" && key.rfind("imu", 0) == 0) {
        throw Error(yaml::Field(where, key) + ": OAT models one IMU, imu0");
      }
    }
    yaml::CheckKeys(root, where, {"imu0"});
    imu = root["imu0"];
    where = yaml::Field(where, "imu0");
    if (!imu.IsMap()) throw Error(where + ": expected a map of keys");
    // Kalibr's results and OpenVINS's kalibr_imu_chain.yaml; OpenVINS's IMU intrinsics
    // (Tw, R_IMUtoGYRO, Ta, R_IMUtoACC, Tg) are accepted at their identity only.
    yaml::CheckKeys(
        imu, where,
        {"accelerometer_noise_density", "accelerometer_random_walk", "gyroscope_noise_density",
         "gyroscope_random_walk", "update_rate", "rostopic", "T_i_b", "model", "time_offset", "Tw",
         "R_IMUtoGYRO", "Ta", "R_IMUtoACC", "Tg"});
    if (const std::optional<YAML::Node> T = Optional(imu, "T_i_b")) {
      const std::string field = yaml::Field(where, "T_i_b");
      const Eigen::Matrix4d M = ReadMatrix4(*T, field);
      if (!(M - Eigen::Matrix4d::Identity()).isZero(kTransformOrthonormalityTolerance)) {
        throw Error(field + " = " + FormatVector(M.row(0).transpose()) +
                    " ...: must be the identity "
                    "(within 1e-6): OAT's body frame is the IMU's");
      }
    }
    if (const std::optional<YAML::Node> m = Optional(imu, "model")) {
      const std::string field = yaml::Field(where, "model");
      const std::string model = yaml::ReadString(*m, field);
      if (model != "calibrated" && model != "kalibr" && model != "rpng") {
        throw Error(field + " = '" + model +
                    "': OAT models a calibrated IMU (model calibrated, or OpenVINS's kalibr or "
                    "rpng with identity intrinsics); scale and misalignment are not modelled");
      }
    }
    for (const char* key : {"Tw", "R_IMUtoGYRO", "Ta", "R_IMUtoACC", "Tg"}) {
      const std::optional<YAML::Node> m = Optional(imu, key);
      if (!m) continue;
      const std::string field = yaml::Field(where, key);
      const Eigen::Matrix3d M = ReadMatrix3(*m, field);
      const Eigen::Matrix3d expected = std::string_view(key) == "Tg"
                                           ? Eigen::Matrix3d(Eigen::Matrix3d::Zero())
                                           : Eigen::Matrix3d(Eigen::Matrix3d::Identity());
      if (!(M - expected).isZero(kTransformOrthonormalityTolerance)) {
        throw Error(field + " = " + FormatVector(M.row(0).transpose()) + " ...: must be " +
                    (std::string_view(key) == "Tg" ? "zero" : "the identity") +
                    " (within 1e-6): IMU intrinsics (scale, misalignment, g-sensitivity) are "
                    "not modelled");
      }
    }
    if (const std::optional<YAML::Node> t = Optional(imu, "time_offset")) {
      const std::string field = yaml::Field(where, "time_offset");
      const double offset = yaml::ReadDouble(*t, field);
      if (offset != 0.0) {
        ThrowFieldError(field, offset,
                        "must be 0: imu0 is the reference clock (issue 32 adds time offsets)");
      }
    }
  } else {
    yaml::CheckKeys(
        imu, where,
        {"accelerometer_noise_density", "accelerometer_random_walk", "gyroscope_noise_density",
         "gyroscope_random_walk", "update_rate", "rostopic"});
  }
  // Kalibr's densities are continuous-time, as ImuNoise's (docs/file_formats.md, "Kalibr").
  rig->imu_noise.accel_noise_density = ReadNonNegative(imu, "accelerometer_noise_density", where);
  rig->imu_noise.accel_random_walk = ReadNonNegative(imu, "accelerometer_random_walk", where);
  rig->imu_noise.gyro_noise_density = ReadNonNegative(imu, "gyroscope_noise_density", where);
  rig->imu_noise.gyro_random_walk = ReadNonNegative(imu, "gyroscope_random_walk", where);
  const std::string rate_field = yaml::Field(where, "update_rate");
  rig->imu_rate = yaml::ReadDouble(yaml::Require(imu, "update_rate", where), rate_field);
  if (!(rig->imu_rate > 0.0)) ThrowFieldError(rate_field, rig->imu_rate, "must be > 0");
  rig->imu_rostopic.reset();
  if (const std::optional<YAML::Node> t = Optional(imu, "rostopic")) {
    rig->imu_rostopic = yaml::ReadString(*t, yaml::Field(where, "rostopic"));
  }
}

// ---------------------------------------------------------------------------------------
// Writing.

YAML::Node MatrixNode(const Eigen::Matrix4d& T) {
  YAML::Node rows(YAML::NodeType::Sequence);
  for (int r = 0; r < 4; ++r) rows.push_back(yaml::VectorNode(T.row(r).transpose()));
  return rows;
}

YAML::Node CameraNode(const PinholeCamera& camera, const Distortion& distortion,
                      const RigidTransform& T_IC, const std::optional<double>& timeshift,
                      const std::string& rostopic, int overlap) {
  YAML::Node node(YAML::NodeType::Map);
  node["camera_model"] = "pinhole";
  node["intrinsics"] =
      yaml::VectorNode(Eigen::Vector4d(camera.fx, camera.fy, camera.cx, camera.cy));
  node["distortion_model"] = std::string(EnumName(distortion.model));
  node["distortion_coeffs"] = yaml::VectorNode(distortion.coeffs);
  YAML::Node resolution(YAML::NodeType::Sequence);
  resolution.push_back(camera.width);
  resolution.push_back(camera.height);
  resolution.SetStyle(YAML::EmitterStyle::Flow);
  node["resolution"] = resolution;
  node["T_cam_imu"] = MatrixNode(TransformMatrix(T_IC.Inverse()));
  if (timeshift) node["timeshift_cam_imu"] = yaml::Number(*timeshift);
  node["rostopic"] = rostopic;
  YAML::Node overlaps(YAML::NodeType::Sequence);
  overlaps.push_back(overlap);
  overlaps.SetStyle(YAML::EmitterStyle::Flow);
  node["cam_overlaps"] = overlaps;
  return node;
}

}  // namespace

Eigen::Matrix4d TransformMatrix(const RigidTransform& T) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = T.q.normalized().toRotationMatrix();
  M.topRightCorner<3, 1>() = T.p;
  return M;
}

RigidTransform TransformFromMatrix(const Eigen::Matrix4d& T, const std::string& field) {
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(T(r, c))) {
        ThrowFieldError(field + "[" + std::to_string(r) + "][" + std::to_string(c) + "]", T(r, c),
                        "must be a finite number");
      }
    }
  }
  const Eigen::Vector4d bottom = T.row(3).transpose();
  if (!(bottom - Eigen::Vector4d(0, 0, 0, 1)).isZero(kTransformOrthonormalityTolerance)) {
    throw Error(field + "[3] = " + FormatVector(bottom) +
                ": the bottom row of a homogeneous transform must be [0 0 0 1]");
  }
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(error <= kTransformOrthonormalityTolerance)) {
    throw Error(field + ": the rotation (rows " + FormatVector(R.row(0).transpose()) + ", " +
                FormatVector(R.row(1).transpose()) + ", " + FormatVector(R.row(2).transpose()) +
                ") is not orthonormal: max |R^T R - I| = " + ToString(error) +
                " (tolerance 1e-06)");
  }
  if (!(R.determinant() > 0.0)) {
    throw Error(field + ": the rotation has determinant " + ToString(R.determinant()) +
                ": a reflection, not a rotation");
  }
  const double offset = T.topRightCorner<3, 1>().norm();
  if (!(offset <= kMaxRigOffset)) {
    throw Error(field + ": the translation " + FormatVector(T.topRightCorner<3, 1>()) + " is " +
                ToString(offset) + " m long: a rig's sensors lie within 100 m of each other");
  }
  RigidTransform out;
  out.q = Eigen::Quaterniond(R).normalized();
  if (out.q.w() < 0.0) out.q.coeffs() = -out.q.coeffs();  // one of ±q, for stable files
  out.p = T.topRightCorner<3, 1>();
  return out;
}

Calibration ImportKalibr(const std::string& camchain_text, const std::string& camchain_source,
                         const std::string& imu_text, const std::string& imu_source,
                         const Calibration& base) {
  Calibration rig = base;
  ReadCamchain(camchain_text, camchain_source, &rig);
  ReadImu(imu_text, imu_source, &rig);
  try {
    rig.Validate();
  } catch (const Error& e) {
    throw Error(camchain_source + " and " + imu_source + ": the imported rig: " + e.what());
  }
  return rig;
}

Calibration ImportKalibrFiles(const std::string& camchain_path, const std::string& imu_path,
                              const Calibration& base) {
  const auto bytes = static_cast<std::uintmax_t>(limits::kMaxCalibrationFileBytes);
  return ImportKalibr(ReadFile(camchain_path, bytes), camchain_path, ReadFile(imu_path, bytes),
                      imu_path, base);
}

KalibrFiles ExportKalibr(const Calibration& rig, ExportedExtrinsics extrinsics) {
  rig.Validate();
  if (rig.mode != SensorMode::kStereo) {
    throw Error("sensor = pose: a Kalibr camchain describes cameras; export a stereo rig");
  }
  const RigidTransform& T_IC0 =
      extrinsics == ExportedExtrinsics::kInitial ? rig.T_IC_initial : rig.T_IC_true;
  const RigidTransform T_C0C1 = rig.T_C0C1();
  const Distortion none;
  const Distortion& d0 = rig.distortion ? *rig.distortion : none;
  const Distortion& d1 = rig.right ? rig.right->distortion : d0;
  const std::optional<double> shift1 =
      rig.right ? rig.right->timeshift_cam_imu : rig.timeshift_cam_imu;
  const std::string topic0 = rig.camera_rostopic.value_or("/cam0/image_raw");
  const std::string topic1 =
      rig.right && rig.right->rostopic ? *rig.right->rostopic : std::string("/cam1/image_raw");

  YAML::Node camchain(YAML::NodeType::Map);
  camchain["cam0"] = CameraNode(rig.camera, d0, T_IC0, rig.timeshift_cam_imu, topic0, 1);
  YAML::Node cam1 = CameraNode(rig.RightIntrinsics(), d1, T_IC0 * T_C0C1, shift1, topic1, 0);
  cam1["T_cn_cnm1"] = MatrixNode(TransformMatrix(T_C0C1.Inverse()));
  camchain["cam1"] = cam1;

  YAML::Node imu(YAML::NodeType::Map);
  imu["accelerometer_noise_density"] = yaml::Number(rig.imu_noise.accel_noise_density);
  imu["accelerometer_random_walk"] = yaml::Number(rig.imu_noise.accel_random_walk);
  imu["gyroscope_noise_density"] = yaml::Number(rig.imu_noise.gyro_noise_density);
  imu["gyroscope_random_walk"] = yaml::Number(rig.imu_noise.gyro_random_walk);
  imu["update_rate"] = yaml::Number(rig.imu_rate);
  imu["rostopic"] = rig.imu_rostopic.value_or("/imu0");

  const std::string which =
      extrinsics == ExportedExtrinsics::kInitial ? "T_IC_initial" : "T_IC_true";
  KalibrFiles files;
  files.camchain =
      "# Kalibr camchain-imucam written by oat rig export (docs/file_formats.md, \"Kalibr\").\n"
      "# T_cam_imu maps IMU-frame points into the camera frame: T_CI = (OAT's " +
      which +
      ")^-1;\n"
      "# cam1's T_cn_cnm1 maps cam0-frame points into cam1: T_C1C0 = T_C0C1^-1.\n" +
      yaml::Emit(camchain) + "\n";
  files.imu =
      "# Kalibr imu.yaml written by oat rig export (docs/file_formats.md, \"Kalibr\"):\n"
      "# continuous-time densities, gyroscope [rad/s/sqrt(Hz)], random walk [rad/s^2/sqrt(Hz)],\n"
      "# accelerometer [m/s^2/sqrt(Hz)], random walk [m/s^3/sqrt(Hz)]; update_rate [Hz].\n" +
      yaml::Emit(imu) + "\n";
  return files;
}

std::string ImportedRigText(const Calibration& rig, const std::string& camchain_path,
                            const std::string& imu_path) {
  YAML::Node metadata;
  metadata["generator"] = "oat rig import --kalibr";
  metadata["camchain"] = camchain_path;
  metadata["imu"] = imu_path;
  return "# A rig imported from Kalibr (docs/file_formats.md, \"Kalibr\"): T_IC = cam0's "
         "T_cam_imu^-1,\n"
         "# as extrinsics.initial (the planners' nominal, the estimators' start) and "
         "extrinsics.true;\n"
         "# camera.right.p_C0C1, q_C0C1 = cam1's T_cn_cnm1^-1. Quaternions are (x, y, z, w).\n" +
         CalibrationToYaml(rig, metadata);
}

}  // namespace oat::sensor
