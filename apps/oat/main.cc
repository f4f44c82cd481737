// oat: the command-line front end of OAT (Observability-Aware Trajectories).

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <vector>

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
  oat::cli::AddRigCommand(app, context);

  try {
    // A first word that is no subcommand: say so and list them (CLI11 would say only that
    // a subcommand is required).
    if (argc > 1 && argv[1][0] != '-') {
      const std::vector<CLI::App*> subcommands =
          app.get_subcommands([](CLI::App*) { return true; });
      std::string names;
      bool known = false;
      for (const CLI::App* sub : subcommands) {
        known = known || sub->check_name(argv[1]);
        names += (names.empty() ? "" : ", ") + sub->get_name();
      }
      if (!known) {
        throw oat::Error("unknown subcommand '" + std::string(argv[1]) + "'; the subcommands are " +
                         names + " (oat --help)");
      }
    }
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const oat::Error& e) {
    std::fprintf(stderr, "oat: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    // The inputs' sizes are bounded before anything is allocated (docs/file_formats.md,
    // "Limits"); this is a machine with less free memory than the command needs.
    std::string stage = "oat";
    for (CLI::App* sub = &app; sub != nullptr;) {
      const std::vector<CLI::App*> parsed = sub->get_subcommands();
      sub = parsed.empty() ? nullptr : parsed.front();
      if (sub != nullptr) stage += " " + sub->get_name();
    }
    std::fprintf(stderr,
                 "oat: error: %s ran out of memory (std::bad_alloc): the machine has less free "
                 "memory than this command needs; reduce the sizes of its inputs "
                 "(docs/file_formats.md, \"Limits\")\n",
                 stage.c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "oat: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
