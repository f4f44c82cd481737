#include "oat/trajectory/trajectory_io.h"

#include "oat/common/file_io.h"
#include "oat/common/limits.h"
#include "oat/common/yaml.h"

namespace oat {
namespace {
constexpr const char* kFormat = "oat-trajectory-v1";
}  // namespace

FlatTrajectory<double> ParseTrajectoryYaml(const std::string& text, const std::string& source) {
  const YAML::Node root = yaml::Parse(text, source);
  const std::string where = source + ":";
  yaml::CheckKeys(root, where,
                  {"format", "order", "knot_spacing", "t0", "control_points", "metadata"});
  if (root["format"]) {
    const std::string format = yaml::ReadString(root["format"], source + ": format");
    if (format != kFormat) {
      throw Error(source + ": format = '" + format + "': expected '" + kFormat + "'");
    }
  }
  const int order = yaml::ReadInt(yaml::Require(root, "order", where), source + ": order");
  const double knot_spacing =
      yaml::ReadDouble(yaml::Require(root, "knot_spacing", where), source + ": knot_spacing");
  const double t0 = yaml::ReadDouble(yaml::Require(root, "t0", where), source + ": t0");
  const YAML::Node points = yaml::Require(root, "control_points", where);
  if (!points.IsSequence()) {
    throw Error(source + ": control_points: expected a sequence of [x, y, z, yaw] rows");
  }
  if (points.size() > static_cast<size_t>(limits::kMaxControlPoints)) {
    throw Error(source + ": control_points: " + std::to_string(points.size()) +
                " rows, more than " + std::to_string(limits::kMaxControlPoints) +
                " (docs/file_formats.md, \"Limits\")");
  }
  Eigen::Matrix4Xd c(4, points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    c.col(static_cast<Eigen::Index>(i)) =
        yaml::ReadVector(points[i], source + ": control_points[" + std::to_string(i) + "]", 4);
  }
  try {
    return FlatTrajectory<double>(order, t0, knot_spacing, std::move(c));
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
}

FlatTrajectory<double> ReadTrajectoryFile(const std::string& path) {
  return ParseTrajectoryYaml(ReadFile(path, limits::kMaxTrajectoryFileBytes), path);
}

std::string TrajectoryToYaml(const FlatTrajectory<double>& trajectory, const YAML::Node& metadata) {
  YAML::Node root;
  root["format"] = kFormat;
  root["order"] = trajectory.order();
  root["knot_spacing"] = yaml::Number(trajectory.knot_spacing());
  root["t0"] = yaml::Number(trajectory.t0());
  YAML::Node points(YAML::NodeType::Sequence);
  for (int i = 0; i < trajectory.num_control_points(); ++i) {
    points.push_back(yaml::VectorNode(trajectory.control_points().col(i)));
  }
  root["control_points"] = points;
  if (metadata && !metadata.IsNull()) root["metadata"] = metadata;
  return "# OAT flat-output trajectory: uniform B-spline over (x, y, z, yaw)\n" + yaml::Emit(root);
}

void WriteTrajectoryFile(const std::string& path, const FlatTrajectory<double>& trajectory,
                         const YAML::Node& metadata) {
  WriteFileAtomically(path, TrajectoryToYaml(trajectory, metadata));
}

}  // namespace oat
