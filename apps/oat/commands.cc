#include "apps/oat/commands.h"

#include "oat/common/run_record.h"

namespace oat::cli {

void PrepareOutputs(const std::vector<CommandPath>& inputs, const std::vector<Output>& outputs) {
  std::vector<CommandPath> paths;
  for (const Output& output : outputs) {
    if (output.path->empty() && output.optional) continue;  // not given
    *output.path = ResolvePath(*output.path, output.role);
    paths.push_back({output.role, *output.path, output.folder});
    if (output.record) {
      paths.push_back({output.role + "'s run record", RunRecordPath(*output.path), false});
    }
  }
  CheckOutputsAreNotInputs(inputs, paths);
}

}  // namespace oat::cli
