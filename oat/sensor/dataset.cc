#include "oat/sensor/dataset.h"

#include <cmath>
#include <filesystem>

#include "oat/common/csv.h"
#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/format.h"
#include "oat/common/yaml.h"

namespace oat::sensor {
namespace {

constexpr const char* kFormat = "oat-dataset-v1";
constexpr const char* kImuHeader = "t,wx,wy,wz,ax,ay,az";
constexpr const char* kFeatureHeader = "t,camera,landmark,u,v";
constexpr const char* kPoseHeader = "t,px,py,pz,qx,qy,qz,qw";
constexpr const char* kGroundTruthHeader =
    "t,px,py,pz,qx,qy,qz,qw,vx,vy,vz,ax,ay,az,wx,wy,wz,bgx,bgy,bgz,bax,bay,baz";
constexpr const char* kLandmarkHeader = "id,x,y,z";

// ---- writing ----

void AppendValues(std::string* out, std::initializer_list<double> values) {
  for (const double v : values) {
    out->push_back(',');
    AppendShortest(out, v);
  }
}

void AppendVector(std::string* out, const Eigen::Vector3d& v) {
  AppendValues(out, {v.x(), v.y(), v.z()});
}

void AppendQuaternion(std::string* out, const Eigen::Quaterniond& q) {
  AppendValues(out, {q.x(), q.y(), q.z(), q.w()});
}

std::string Path(const std::string& directory, const char* name) {
  return (std::filesystem::path(directory) / name).string();
}

// ---- reading ----

void CheckIncreasing(const std::string& what, size_t index, double previous, double t,
                     bool strict) {
  if (strict ? !(t > previous) : !(t >= previous)) {
    throw Error(what + "[" + std::to_string(index) + "].t = " + ToString(t) + ": must be " +
                (strict ? "greater than" : "at least") + " the previous time " +
                ToString(previous));
  }
}

void CheckFiniteVector(const std::string& field, const Eigen::Ref<const Eigen::VectorXd>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) CheckFinite(field, v[i]);
}

void CheckQuaternion(const std::string& field, const Eigen::Quaterniond& q) {
  CheckFiniteVector(field, q.coeffs());
  if (std::abs(q.norm() - 1.0) > 1e-6)
    ThrowFieldError(field + " norm", q.norm(), "must be 1 (within 1e-6)");
}

RigidTransform ReadTransform(const YAML::Node& node, const std::string& where) {
  yaml::CheckKeys(node, where, {"p_IC", "q_IC"});
  RigidTransform T;
  T.p = yaml::ReadVector(yaml::Require(node, "p_IC", where), yaml::Field(where, "p_IC"), 3);
  const Eigen::Vector4d q =
      yaml::ReadVector(yaml::Require(node, "q_IC", where), yaml::Field(where, "q_IC"), 4);
  T.q.coeffs() = q;
  if (std::abs(q.norm() - 1.0) > 1e-6) {
    ThrowFieldError(yaml::Field(where, "q_IC") + " norm", q.norm(),
                    "must be a unit quaternion (x, y, z, w)");
  }
  return T;
}

}  // namespace

void ValidateDataset(const Dataset& d) {
  d.calibration.Validate();
  for (size_t i = 0; i < d.imu.size(); ++i) {
    const ImuSample& s = d.imu[i];
    CheckFinite("imu[" + std::to_string(i) + "].t", s.t);
    CheckFiniteVector("imu[" + std::to_string(i) + "].gyro", s.gyro);
    CheckFiniteVector("imu[" + std::to_string(i) + "].accel", s.accel);
    if (i > 0) CheckIncreasing("imu", i, d.imu[i - 1].t, s.t, true);
  }
  for (size_t i = 0; i < d.frames.size(); ++i) {
    const FeatureFrame& f = d.frames[i];
    CheckFinite("frames[" + std::to_string(i) + "].t", f.t);
    if (i > 0) CheckIncreasing("frames", i, d.frames[i - 1].t, f.t, true);
    for (const FeatureObservation& o : f.observations) {
      if (o.camera != 0 && o.camera != 1) {
        ThrowFieldError("frames[" + std::to_string(i) + "].camera", o.camera, "must be 0 or 1");
      }
      CheckFiniteVector("frames[" + std::to_string(i) + "].pixel", o.pixel);
    }
  }
  for (size_t i = 0; i < d.poses.size(); ++i) {
    const PoseMeasurement& p = d.poses[i];
    CheckFinite("poses[" + std::to_string(i) + "].t", p.t);
    CheckFiniteVector("poses[" + std::to_string(i) + "].p_WC", p.p_WC);
    CheckQuaternion("poses[" + std::to_string(i) + "].q_WC", p.q_WC);
    if (i > 0) CheckIncreasing("poses", i, d.poses[i - 1].t, p.t, true);
  }
  for (size_t i = 0; i < d.ground_truth.size(); ++i) {
    const GroundTruthSample& g = d.ground_truth[i];
    const std::string f = "ground_truth[" + std::to_string(i) + "]";
    CheckFinite(f + ".t", g.t);
    for (const Eigen::Vector3d* v : {&g.p_WI, &g.v_W, &g.a_W, &g.omega_I, &g.b_g, &g.b_a})
      CheckFiniteVector(f, *v);
    CheckQuaternion(f + ".q_WI", g.q_WI);
    if (i > 0) CheckIncreasing("ground_truth", i, d.ground_truth[i - 1].t, g.t, false);
  }
  for (size_t i = 0; i < d.landmarks.size(); ++i) {
    CheckFiniteVector("landmarks[" + std::to_string(i) + "].p_W", d.landmarks[i].p_W);
  }
}

YAML::Node ExtrinsicsToYaml(const RigidTransform& T_IC) {
  YAML::Node node;
  node["p_IC"] = yaml::VectorNode(T_IC.p);
  node["q_IC"] = yaml::VectorNode(T_IC.q.coeffs());
  return node;
}

YAML::Node CalibrationSectionsToYaml(const Calibration& c) {
  YAML::Node root;
  YAML::Node imu;
  imu["rate"] = yaml::Number(c.imu_rate);
  imu["gyro_noise_density"] = yaml::Number(c.imu_noise.gyro_noise_density);
  imu["gyro_random_walk"] = yaml::Number(c.imu_noise.gyro_random_walk);
  imu["accel_noise_density"] = yaml::Number(c.imu_noise.accel_noise_density);
  imu["accel_random_walk"] = yaml::Number(c.imu_noise.accel_random_walk);
  root["imu"] = imu;
  YAML::Node camera;
  camera["rate"] = yaml::Number(c.camera_rate);
  camera["width"] = c.camera.width;
  camera["height"] = c.camera.height;
  camera["intrinsics"] =
      yaml::VectorNode(Eigen::Vector4d(c.camera.fx, c.camera.fy, c.camera.cx, c.camera.cy));
  camera["baseline"] = yaml::Number(c.baseline);
  camera["pixel_noise"] = yaml::Number(c.pixel_noise);
  root["camera"] = camera;
  YAML::Node pose;
  pose["position_noise"] = yaml::Number(c.pose_position_noise);
  pose["orientation_noise"] = yaml::Number(c.pose_orientation_noise);
  root["pose_sensor"] = pose;
  YAML::Node extrinsics;
  extrinsics["true"] = ExtrinsicsToYaml(c.T_IC_true);
  extrinsics["initial"] = ExtrinsicsToYaml(c.T_IC_initial);
  extrinsics["prior_std_p_IC"] = yaml::Number(c.prior_std_p_IC);
  extrinsics["prior_std_q_IC"] = yaml::Number(c.prior_std_q_IC);
  root["extrinsics"] = extrinsics;
  return root;
}

void ReadCalibrationSections(const YAML::Node& root, const std::string& where, bool required,
                             Calibration* c) {
  const auto section = [&](const char* key) {
    return required ? yaml::Require(root, key, where) : root[key];
  };
  const auto number = [&](const YAML::Node& node, const std::string& at, const char* key,
                          double* out) {
    if (required || node[key])
      *out = yaml::ReadDouble(yaml::Require(node, key, at), yaml::Field(at, key));
  };
  if (const YAML::Node n = section("imu")) {
    const std::string at = yaml::Field(where, "imu");
    yaml::CheckKeys(n, at,
                    {"rate", "gyro_noise_density", "gyro_random_walk", "accel_noise_density",
                     "accel_random_walk"});
    number(n, at, "rate", &c->imu_rate);
    number(n, at, "gyro_noise_density", &c->imu_noise.gyro_noise_density);
    number(n, at, "gyro_random_walk", &c->imu_noise.gyro_random_walk);
    number(n, at, "accel_noise_density", &c->imu_noise.accel_noise_density);
    number(n, at, "accel_random_walk", &c->imu_noise.accel_random_walk);
  }
  if (const YAML::Node n = section("camera")) {
    const std::string at = yaml::Field(where, "camera");
    yaml::CheckKeys(n, at, {"rate", "width", "height", "intrinsics", "baseline", "pixel_noise"});
    number(n, at, "rate", &c->camera_rate);
    if (required || n["width"]) {
      c->camera.width = yaml::ReadInt(yaml::Require(n, "width", at), yaml::Field(at, "width"));
    }
    if (required || n["height"]) {
      c->camera.height = yaml::ReadInt(yaml::Require(n, "height", at), yaml::Field(at, "height"));
    }
    if (required || n["intrinsics"]) {
      const Eigen::VectorXd k =
          yaml::ReadVector(yaml::Require(n, "intrinsics", at), yaml::Field(at, "intrinsics"), 4);
      c->camera.fx = k[0];
      c->camera.fy = k[1];
      c->camera.cx = k[2];
      c->camera.cy = k[3];
    }
    number(n, at, "baseline", &c->baseline);
    number(n, at, "pixel_noise", &c->pixel_noise);
  }
  if (const YAML::Node n = section("pose_sensor")) {
    const std::string at = yaml::Field(where, "pose_sensor");
    yaml::CheckKeys(n, at, {"position_noise", "orientation_noise"});
    number(n, at, "position_noise", &c->pose_position_noise);
    number(n, at, "orientation_noise", &c->pose_orientation_noise);
  }
  if (const YAML::Node n = section("extrinsics")) {
    const std::string at = yaml::Field(where, "extrinsics");
    yaml::CheckKeys(n, at, {"true", "initial", "prior_std_p_IC", "prior_std_q_IC"});
    if (required || n["true"])
      c->T_IC_true = ReadTransform(yaml::Require(n, "true", at), yaml::Field(at, "true"));
    if (required || n["initial"]) {
      c->T_IC_initial = ReadTransform(yaml::Require(n, "initial", at), yaml::Field(at, "initial"));
    }
    number(n, at, "prior_std_p_IC", &c->prior_std_p_IC);
    number(n, at, "prior_std_q_IC", &c->prior_std_q_IC);
  }
}

std::string CalibrationToYaml(const Calibration& c, const YAML::Node& metadata) {
  YAML::Node root;
  root["format"] = kFormat;
  root["sensor"] = SensorModeName(c.mode);
  const YAML::Node sections = CalibrationSectionsToYaml(c);
  for (const char* key : {"imu", "camera", "pose_sensor", "extrinsics"}) root[key] = sections[key];
  if (metadata && !metadata.IsNull()) root["metadata"] = metadata;
  return "# OAT sensor dataset calibration (docs/file_formats.md)\n" + yaml::Emit(root);
}

Calibration ParseCalibrationYaml(const std::string& text, const std::string& source,
                                 YAML::Node* metadata) {
  const YAML::Node root = yaml::Parse(text, source);
  const std::string where = source + ":";
  yaml::CheckKeys(root, where,
                  {"format", "sensor", "imu", "camera", "pose_sensor", "extrinsics", "metadata"});
  const std::string format =
      yaml::ReadString(yaml::Require(root, "format", where), yaml::Field(where, "format"));
  if (format != kFormat) {
    throw Error(source + ": format = '" + format + "': expected '" + kFormat + "'");
  }
  Calibration c;
  c.mode = ParseSensorMode(
      yaml::ReadString(yaml::Require(root, "sensor", where), yaml::Field(where, "sensor")),
      yaml::Field(where, "sensor"));
  ReadCalibrationSections(root, where, true, &c);
  try {
    c.Validate();
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  if (metadata != nullptr) {
    *metadata = root["metadata"] ? YAML::Clone(root["metadata"]) : YAML::Node();
  }
  return c;
}

void WriteDataset(const std::string& directory, const Dataset& d) {
  ValidateDataset(d);
  std::string imu = std::string(kImuHeader) + "\n";
  for (const ImuSample& s : d.imu) {
    AppendShortest(&imu, s.t);
    AppendVector(&imu, s.gyro);
    AppendVector(&imu, s.accel);
    imu.push_back('\n');
  }
  WriteFileAtomically(Path(directory, "imu.csv"), imu);
  if (d.calibration.mode == SensorMode::kStereo) {
    std::string features = std::string(kFeatureHeader) + "\n";
    for (const FeatureFrame& f : d.frames) {
      for (const FeatureObservation& o : f.observations) {
        AppendShortest(&features, f.t);
        features.push_back(',');
        features.append(std::to_string(o.camera));
        features.push_back(',');
        features.append(std::to_string(o.landmark_id));
        AppendValues(&features, {o.pixel.x(), o.pixel.y()});
        features.push_back('\n');
      }
    }
    WriteFileAtomically(Path(directory, "features.csv"), features);
  } else {
    std::string poses = std::string(kPoseHeader) + "\n";
    for (const PoseMeasurement& p : d.poses) {
      AppendShortest(&poses, p.t);
      AppendVector(&poses, p.p_WC);
      AppendQuaternion(&poses, p.q_WC);
      poses.push_back('\n');
    }
    WriteFileAtomically(Path(directory, "poses.csv"), poses);
  }
  if (!d.ground_truth.empty()) {
    std::string gt = std::string(kGroundTruthHeader) + "\n";
    for (const GroundTruthSample& g : d.ground_truth) {
      AppendShortest(&gt, g.t);
      AppendVector(&gt, g.p_WI);
      AppendQuaternion(&gt, g.q_WI);
      for (const Eigen::Vector3d* v : {&g.v_W, &g.a_W, &g.omega_I, &g.b_g, &g.b_a})
        AppendVector(&gt, *v);
      gt.push_back('\n');
    }
    WriteFileAtomically(Path(directory, "ground_truth.csv"), gt);
  }
  if (!d.landmarks.empty()) {
    std::string lm = std::string(kLandmarkHeader) + "\n";
    for (const Landmark& l : d.landmarks) {
      lm += std::to_string(l.id);
      AppendVector(&lm, l.p_W);
      lm.push_back('\n');
    }
    WriteFileAtomically(Path(directory, "landmarks.csv"), lm);
  }
  // The calibration goes last: a folder with a calibration.yaml is a complete dataset.
  WriteFileAtomically(Path(directory, "calibration.yaml"),
                      CalibrationToYaml(d.calibration, d.metadata));
}

Dataset ReadDataset(const std::string& directory) {
  if (!std::filesystem::is_directory(directory)) {
    throw Error("dataset '" + directory + "': not a directory");
  }
  Dataset d;
  const std::string calibration_path = Path(directory, "calibration.yaml");
  d.calibration = ParseCalibrationYaml(ReadFile(calibration_path), calibration_path, &d.metadata);
  {
    CsvReader csv = CsvReader::FromFile(Path(directory, "imu.csv"), kImuHeader);
    while (csv.Next()) {
      ImuSample s{csv.Double(0), csv.Vector3(1), csv.Vector3(4)};
      if (!d.imu.empty() && !(s.t > d.imu.back().t)) {
        csv.Fail("t = " + ToString(s.t) + ": must be greater than the previous time " +
                 ToString(d.imu.back().t));
      }
      d.imu.push_back(s);
    }
  }
  if (d.calibration.mode == SensorMode::kStereo) {
    CsvReader csv = CsvReader::FromFile(Path(directory, "features.csv"), kFeatureHeader);
    while (csv.Next()) {
      const double t = csv.Double(0);
      const std::uint64_t camera = csv.Uint(1);
      if (camera > 1) csv.Fail("column 'camera' = " + std::to_string(camera) + ": must be 0 or 1");
      FeatureObservation o{static_cast<int>(camera), csv.Uint(2), {csv.Double(3), csv.Double(4)}};
      if (d.frames.empty() || t > d.frames.back().t) {
        d.frames.push_back({t, {}});
      } else if (t < d.frames.back().t) {
        csv.Fail("t = " + ToString(t) + ": before the previous frame's time " +
                 ToString(d.frames.back().t));
      }
      d.frames.back().observations.push_back(o);
    }
  } else {
    CsvReader csv = CsvReader::FromFile(Path(directory, "poses.csv"), kPoseHeader);
    while (csv.Next()) {
      PoseMeasurement p{csv.Double(0), csv.Vector3(1), csv.Quaternion(4)};
      if (!d.poses.empty() && !(p.t > d.poses.back().t)) {
        csv.Fail("t = " + ToString(p.t) + ": must be greater than the previous time " +
                 ToString(d.poses.back().t));
      }
      d.poses.push_back(p);
    }
  }
  const std::string gt_path = Path(directory, "ground_truth.csv");
  if (std::filesystem::exists(gt_path)) {
    CsvReader csv = CsvReader::FromFile(gt_path, kGroundTruthHeader);
    while (csv.Next()) {
      // The columns in the struct's order; a braced list reads them left to right.
      const GroundTruthSample g{csv.Double(0),   csv.Vector3(1),  csv.Quaternion(4),
                                csv.Vector3(8),  csv.Vector3(11), csv.Vector3(14),
                                csv.Vector3(17), csv.Vector3(20)};
      if (!d.ground_truth.empty() && g.t < d.ground_truth.back().t) {
        csv.Fail("t = " + ToString(g.t) + ": before the previous time " +
                 ToString(d.ground_truth.back().t));
      }
      d.ground_truth.push_back(g);
    }
  }
  const std::string lm_path = Path(directory, "landmarks.csv");
  if (std::filesystem::exists(lm_path)) {
    CsvReader csv = CsvReader::FromFile(lm_path, kLandmarkHeader);
    while (csv.Next()) d.landmarks.push_back({csv.Uint(0), csv.Vector3(1)});
  }
  return d;
}

}  // namespace oat::sensor
