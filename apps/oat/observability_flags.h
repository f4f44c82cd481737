#pragma once
// The flags that `oat metric` and `oat optimize` share, so that the planner a user should run
// is typed the same way it is measured (docs/planning.md, "From the command line").

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "oat/objective/trajectory_objective.h"
#include "oat/sensor/calibration.h"

namespace oat::cli {

/// --rig, --model, --landmarks, --metric, --marginal, --metric-scale, --select, --time-offset,
/// --order and --window: each overrides what a --config file's observability: and rig: said.
struct ObservabilityFlags {
  std::string rig, model, metric, metric_scale;
  std::vector<std::string> selection;
  int landmarks = 0;
  int order = ObservabilityOptions{}.order;
  double window = ObservabilityOptions{}.window;
  bool marginal = false, time_offset = false;
  CLI::Option *landmarks_opt = nullptr, *marginal_opt = nullptr, *order_opt = nullptr,
              *window_opt = nullptr, *time_offset_opt = nullptr;

  /// Registers the flags on `command`.
  void Add(CLI::App* command);
  /// Applies the flags given to `options` (a flag not given leaves its field alone).
  void Apply(ObservabilityOptions* options) const;
  /// Replaces `*rig` with --rig's file when it was given: a rig file (`oat defaults rig`) or a
  /// dataset's calibration.yaml, one layout (docs/file_formats.md).
  void ReadRig(sensor::Calibration* rig) const;
};

}  // namespace oat::cli
