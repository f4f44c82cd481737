#pragma once

// Each command group of the `oat` tool registers its subcommands here. A command's options
// fill an Options struct field by field; its callback runs the library and writes results
// (atomically) plus the run record. Library errors propagate as oat::Error to main().

#include <CLI/CLI.hpp>
#include <string>

namespace oat::cli {

/// The command line as typed, for run records.
struct Context {
  std::string command_line;
};

void AddTrajectoryCommands(CLI::App& app, const Context& context);
void AddMetricCommand(CLI::App& app, const Context& context);
void AddOptimizeCommand(CLI::App& app, const Context& context);
void AddSimulateCommand(CLI::App& app, const Context& context);
void AddEstimateCommands(CLI::App& app, const Context& context);
void AddExperimentCommand(CLI::App& app, const Context& context);
void AddDefaultsCommand(CLI::App& app, const Context& context);

}  // namespace oat::cli
