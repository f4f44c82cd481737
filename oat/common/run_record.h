#pragma once

/// Every run writes its fully resolved configuration beside its results: for a result file
/// `out/traj.yaml` the record is `out/traj.yaml.run.yaml`, holding the OAT version, the
/// command line and the resolved options, so the run can be repeated exactly. (The whole
/// file name is kept so that `t.yaml` and `t.csv` never share a record.)

#include <yaml-cpp/yaml.h>

#include <string>

namespace oat {

/// The path of the record that belongs beside `result_path`: result_path + ".run.yaml".
std::string RunRecordPath(const std::string& result_path);

/// Atomically writes the record for `result_path`.
void WriteRunRecord(const std::string& result_path, const std::string& command_line,
                    const YAML::Node& resolved_config);

}  // namespace oat
