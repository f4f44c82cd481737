#pragma once

// Each command group of the `oat` tool registers its subcommands here. A command's options
// fill an Options struct field by field; its callback runs the library and writes results
// (atomically) plus the run record. Library errors propagate as oat::Error to main().

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "oat/common/file_io.h"

namespace oat::cli {

/// The command line as typed, for run records.
struct Context {
  std::string command_line;
};

/// An output path of a command, resolved in place by PrepareOutputs.
struct Output {
  std::string role;       ///< the option that names it, for messages: "-o", "--tum"
  std::string* path;      ///< resolved in place; an empty optional output is left empty
  bool folder = false;    ///< a folder written whole (a dataset)
  bool record = false;    ///< a result with its run record (`<path>.run.yaml`) beside it
  bool optional = false;  ///< may be left empty (not given); a required one may not
};

/// First step of every command that writes: resolves each output once (ResolvePath, so that
/// what is printed is what is written) and refuses, naming both, an output that is one of
/// `inputs` or lies inside an input folder, an input inside an output folder, and two
/// outputs (run records included) that are one file (CheckOutputsAreNotInputs).
void PrepareOutputs(const std::vector<CommandPath>& inputs, const std::vector<Output>& outputs);

void AddTrajectoryCommands(CLI::App& app, const Context& context);
void AddMetricCommand(CLI::App& app, const Context& context);
void AddOptimizeCommand(CLI::App& app, const Context& context);
void AddSimulateCommand(CLI::App& app, const Context& context);
void AddEstimateCommands(CLI::App& app, const Context& context);
void AddExperimentCommand(CLI::App& app, const Context& context);
void AddDefaultsCommand(CLI::App& app, const Context& context);
void AddRigCommand(CLI::App& app, const Context& context);

/// The two files of a Kalibr export from their PREFIX (`oat rig export -o`, `oat estimate
/// --kalibr`): PREFIX-camchain.yaml and PREFIX-imu.yaml. Error naming `flag` for an empty
/// prefix or one that names a folder.
struct KalibrPaths {
  std::string camchain, imu;
};
KalibrPaths KalibrPathsOf(const std::string& prefix, const std::string& flag);

}  // namespace oat::cli
