// oat optimize: plan a trajectory with one of the paper's planners, from a trajectory file or
// from the random trajectory of a seed; write a trajectory file every command reads.

#include <cmath>
#include <cstdio>
#include <memory>

#include "apps/oat/commands.h"
#include "apps/oat/observability_flags.h"
#include "apps/oat/progress.h"
#include "oat/common/file_io.h"
#include "oat/common/run_record.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/objective/observability_section.h"
#include "oat/planning/planner.h"
#include "oat/sensor/dataset.h"
#include "oat/trajectory/acceleration_cost.h"
#include "oat/trajectory/random_trajectory.h"
#include "oat/trajectory/trajectory_io.h"

namespace oat::cli {
namespace {

struct OptimizeArgs {
  std::string method, init, config_path, output, seed;
  ObservabilityFlags observability;
  int max_iterations = SolverOptions{}.max_iterations;
  double accel_budget = 0.0, accel_budget_factor = 0.0;
  bool verbose = false;
  CLI::Option *seed_opt, *iter_opt, *budget_opt, *factor_opt;
};

void RunOptimize(OptimizeArgs args, const Context& context) {
  const std::vector<CommandPath> inputs{
      {"--init", args.init}, {"--config", args.config_path}, {"--rig", args.observability.rig}};
  PrepareOutputs(inputs, {{"-o", &args.output, false, true}});
  PlannerOptions options;
  sensor::Calibration rig;
  sensor::PriorStdDevs prior;
  RandomTrajectoryOptions random;
  if (!args.config_path.empty()) {
    const YAML::Node root = yaml::ParseFile(args.config_path);
    const std::string where = args.config_path + ":";
    yaml::CheckKeys(
        root, where,
        {"planner", "observability", "rig", "prior", "nominal_extrinsics", "random_trajectory"});
    if (root["planner"]) {
      options = ReadValidated(root["planner"], yaml::Field(where, "planner"), PlannerOptions{});
    }
    ReadObservabilitySections(root, where, &options.observability, &rig, &prior);
    if (root["random_trajectory"]) {
      random = ReadValidated(root["random_trajectory"], yaml::Field(where, "random_trajectory"),
                             RandomTrajectoryOptions{});
    }
  }
  if (!args.method.empty()) options.method = ParsePlannerMethod(args.method, "--method");
  args.observability.Apply(&options.observability);
  if (args.iter_opt->count() > 0) options.solver.max_iterations = args.max_iterations;
  if (args.budget_opt->count() > 0) options.accel_budget = args.accel_budget;
  if (args.factor_opt->count() > 0 && args.budget_opt->count() > 0) {
    throw Error("give one of --accel-budget and --accel-budget-factor, not both");
  }
  if (args.factor_opt->count() > 0 &&
      !(std::isfinite(args.accel_budget_factor) && args.accel_budget_factor > 0.0)) {
    throw Error("--accel-budget-factor = " + ToString(args.accel_budget_factor) +
                ": must be a finite number > 0");
  }
  if (args.verbose) options.solver.print_level = 5;
  // The solver's log is an output too: never an input, nor the plan or its record.
  PrepareOutputs(inputs,
                 {{"-o", &args.output, false, true},
                  {"planner.solver.output_file", &options.solver.output_file, false, false, true}});
  if (args.init.empty() == (args.seed_opt->count() == 0)) {
    throw Error("give exactly one of --init FILE and --random-seed S");
  }
  FlatTrajectory<double> initial = [&] {
    if (!args.init.empty()) return ReadTrajectoryFile(args.init);
    random.seed = yaml::ReadUint64(YAML::Node(args.seed), "--random-seed");
    random.limits = options.limits;
    return GenerateRandomTrajectory(random).trajectory;
  }();

  args.observability.ReadRig(&rig);
  if (args.factor_opt->count() > 0) {
    // F times the initial trajectory's own J_knot: F = 1 is "at random's own cost" when the
    // initial trajectory is the random one (the study's budget_factor, docs/experiment.md).
    options.accel_budget = args.accel_budget_factor * KnotAccelerationCost(initial);
  }
  // Ipopt's own log (-v) or a progress line: the landmark planner can take minutes.
  ProgressClock clock;
  const SolverProgress progress = [&clock](int iteration, double objective, double violation) {
    if (!clock.Due()) return;
    char line[160];
    std::snprintf(line, sizeof(line), "planning: iteration %d, objective %.6g, violation %.2g, %s",
                  iteration, objective, violation, Clock(clock.elapsed()).c_str());
    clock.Print(line);
  };
  const PlanResult plan = [&] {
    try {
      return PlanTrajectory(options, initial, rig, prior,
                            args.verbose ? SolverProgress{} : progress);
    } catch (const Error& e) {
      if (args.factor_opt->count() == 0) throw;
      // The budget the user typed as a factor: say which, and of what.
      throw Error("--accel-budget-factor " + ToString(args.accel_budget_factor) +
                  " (accel_budget = the factor x the initial J_knot " +
                  ToString(KnotAccelerationCost(initial)) + " m^2/s^4): " + e.what());
    }
  }();
  clock.Finish();
  std::printf("%s: %s\n", std::string(PlannerMethodName(options.method)).c_str(),
              plan.solver.BriefReport().c_str());
  std::printf("J_obs %.8g -> %.8g, J_accel %.6g -> %.6g, constraint margin %.3g\n",
              plan.metric_initial, plan.metric_final, plan.acceleration_initial,
              plan.acceleration_final, -plan.constraints.max_violation());
  std::printf("J_knot %.6g -> %.6g m^2/s^4", plan.knot_cost_initial, plan.knot_cost_final);
  if (options.accel_budget > 0.0) std::printf(" (budget %.6g)", options.accel_budget);
  std::printf("\n");
  YAML::Node metadata;
  metadata["generator"] = "oat optimize";
  metadata["planner"] = std::string(PlannerMethodName(options.method));
  if (options.accel_budget > 0.0) metadata["accel_budget"] = yaml::Number(options.accel_budget);
  if (args.factor_opt->count() > 0) {
    metadata["accel_budget_factor"] = yaml::Number(args.accel_budget_factor);
  }
  metadata["plan"] = WriteYaml(plan);  // the keys a study's planned trajectories have
  YAML::Node resolved;
  resolved["init"] = args.init.empty() ? std::string("random seed ") + args.seed : args.init;
  resolved["planner"] = WriteYaml(options);
  resolved["observability"] = WriteYaml(options.observability);
  resolved["rig"] = WriteYaml(rig);
  resolved["prior"] = WriteYaml(prior);
  if (args.init.empty()) resolved["random_trajectory"] = WriteYaml(random);
  WriteResultWithRecord(args.output, TrajectoryToYaml(plan.trajectory, metadata),
                        context.command_line, resolved);
  std::printf("wrote %s\n", args.output.c_str());
  if (!plan.solver.Succeeded()) {
    std::fprintf(
        stderr, "oat: warning: the solver stopped with status %s; wrote %s\n",
        std::string(SolverStatusName(plan.solver.status)).c_str(),
        plan.solver.returned_best_feasible ? "its best feasible iterate" : "its last iterate");
  }
}

}  // namespace

void AddOptimizeCommand(CLI::App& app, const Context& context) {
  auto args = std::make_shared<OptimizeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "optimize", "Plan a trajectory: deterministic (E2LOG), stochastic or mma planner");
  cmd->add_option("--method", args->method, "deterministic (default), stochastic or mma");
  cmd->add_option("--init", args->init, "Initial trajectory file (YAML)")->check(CLI::ExistingFile);
  args->seed_opt =
      cmd->add_option("--random-seed", args->seed, "Start from the random trajectory of this seed");
  cmd->add_option("--config", args->config_path,
                  "YAML with planner:, observability:, rig:, prior:, random_trajectory:")
      ->check(CLI::ExistingFile);
  args->iter_opt =
      cmd->add_option("--max-iterations", args->max_iterations, "Ipopt iteration limit")
          ->capture_default_str();
  args->budget_opt =
      cmd->add_option("--accel-budget", args->accel_budget,
                      "Bound the plan's knot acceleration cost J_knot [m^2/s^4] (the study's "
                      "acceleration cost) by B, an exact constraint; 0: none");
  args->factor_opt = cmd->add_option(
      "--accel-budget-factor", args->accel_budget_factor,
      "Bound J_knot by F times the initial trajectory's own J_knot (1: at random's own cost, "
      "what docs/experiment.md compares at)");
  args->observability.Add(cmd);
  cmd->add_flag("-v,--verbose", args->verbose, "Ipopt's per-iteration log");
  cmd->add_option("-o,--output", args->output, "Trajectory file to write")->required();
  cmd->callback([args, &context] { RunOptimize(*args, context); });
}

}  // namespace oat::cli
