#include "apps/oat/commands.h"

#include <filesystem>

#include "oat/common/error.h"
#include "oat/common/run_record.h"

namespace oat::cli {

void PrepareOutputs(const std::vector<CommandPath>& given_inputs,
                    const std::vector<Output>& outputs) {
  // An input's run record and, for a dataset's calibration.yaml, its dataset are inputs too.
  std::vector<CommandPath> inputs;
  for (const CommandPath& input : given_inputs) {
    if (input.path.empty()) continue;
    inputs.push_back(input);
    if (input.folder) continue;
    inputs.push_back({input.role + "'s run record", RunRecordPath(input.path), false});
    const std::filesystem::path path(input.path);
    if (path.filename() == "calibration.yaml" &&
        std::filesystem::exists(path.parent_path() / "imu.csv")) {
      inputs.push_back({input.role + "'s dataset", path.parent_path().string(), true});
    }
  }
  std::vector<CommandPath> paths;
  for (const Output& output : outputs) {
    if (output.path->empty() && output.optional) continue;  // not given
    *output.path = ResolvePath(*output.path, output.role);
    // A folder written whole is exchanged with the old one: not the working directory (or a
    // folder holding it), which cannot be exchanged, and would fail after the work.
    if (output.folder) {
      if (IsWithin(std::filesystem::current_path().string(), *output.path, /*strictly=*/false)) {
        throw Error(output.role + " '" + *output.path +
                    "' is the working directory or holds it; write to a folder of its own");
      }
    }
    // OAT's own names: a journal or a staged temporary would be taken for an interrupted write.
    const std::string name = std::filesystem::path(*output.path).filename().string();
    if (name.ends_with(".commit") || IsStagedTemporary(name)) {
      throw Error(output.role + " '" + *output.path +
                  "': a name of OAT's own (a journal, *.commit, or a staged temporary, "
                  "*.tmp.XXXXXX); give another file name");
    }
    paths.push_back({output.role, *output.path, output.folder});
    if (output.record) {
      paths.push_back({output.role + "'s run record", RunRecordPath(*output.path), false});
    }
  }
  CheckOutputsAreNotInputs(inputs, paths);
}

}  // namespace oat::cli
