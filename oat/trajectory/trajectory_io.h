#pragma once

/// Trajectory files: YAML holding the spline that every OAT command reads and writes.
///
///     # OAT flat-output trajectory: uniform B-spline over (x, y, z, yaw)
///     format: oat-trajectory-v1     # optional on reading
///     order: 5                      # spline order k (degree k − 1)
///     knot_spacing: 0.5             # Δt between control points [s]
///     t0: 0                         # start time [s]
///     control_points:               # N + 1 rows of [x, y, z, yaw] in m and rad
///       - [0, 0, 2, 0]
///       ...
///     metadata: {...}               # optional, free-form (who made it, with what)
///
/// Any other key is an error. Doubles are written in their shortest exact form, so a
/// write-read round trip reproduces the trajectory bit for bit.

#include <yaml-cpp/yaml.h>

#include <string>

#include "oat/trajectory/flat_trajectory.h"

namespace oat {

/// Parses trajectory YAML; `source` names the file in errors.
FlatTrajectory<double> ParseTrajectoryYaml(const std::string& text, const std::string& source);

/// Reads a trajectory file (Error naming the path and field on any problem).
FlatTrajectory<double> ReadTrajectoryFile(const std::string& path);

/// The YAML text of `trajectory`; `metadata`, if given, is stored under `metadata:`.
std::string TrajectoryToYaml(const FlatTrajectory<double>& trajectory,
                             const YAML::Node& metadata = YAML::Node());

/// Atomically writes TrajectoryToYaml(trajectory, metadata) to `path`.
void WriteTrajectoryFile(const std::string& path, const FlatTrajectory<double>& trajectory,
                         const YAML::Node& metadata = YAML::Node());

}  // namespace oat
