#include "oat/common/run_record.h"

#include "oat/common/file_io.h"
#include "oat/common/version.h"
#include "oat/common/yaml.h"

namespace oat {

std::string RunRecordPath(const std::string& result_path) { return result_path + ".run.yaml"; }

void WriteRunRecord(const std::string& result_path, const std::string& command_line,
                    const YAML::Node& resolved_config) {
  YAML::Node root;
  root["oat_version"] = std::string(kVersion);
  root["command"] = command_line;
  root["result"] = result_path;
  root["config"] = resolved_config;
  WriteFileAtomically(RunRecordPath(result_path), "# OAT run record\n" + yaml::Emit(root));
}

}  // namespace oat
