// oat: the command-line front end of OAT (Observability-Aware Trajectories).

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "apps/oat/commands.h"
#include "oat/common/error.h"
#include "oat/common/version.h"

int main(int argc, char** argv) {
  oat::cli::Context context;
  for (int i = 0; i < argc; ++i) context.command_line += (i ? " " : "") + std::string(argv[i]);

  CLI::App app{
      "OAT: plan robot trajectories that make states and calibration parameters observable,\n"
      "and measure in closed-loop simulation how much they help."};
  app.set_version_flag("--version", std::string("oat ") + oat::kVersion);
  app.require_subcommand(1);
  oat::cli::AddTrajectoryCommands(app, context);
  oat::cli::AddMetricCommand(app, context);
  oat::cli::AddOptimizeCommand(app, context);
  oat::cli::AddSimulateCommand(app, context);
  oat::cli::AddEstimateCommands(app, context);
  oat::cli::AddExperimentCommand(app, context);
  oat::cli::AddDefaultsCommand(app, context);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const oat::Error& e) {
    std::fprintf(stderr, "oat: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "oat: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
