// oat trajectory random | sample

#include <cstdio>
#include <memory>

#include "apps/oat/commands.h"
#include "oat/common/file_io.h"
#include "oat/common/run_record.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/trajectory/random_trajectory.h"
#include "oat/trajectory/sampling.h"
#include "oat/trajectory/trajectory_io.h"

namespace oat::cli {
namespace {

std::string Describe(const Eigen::Vector4d& v) {
  return ToString(v(0)) + " " + ToString(v(1)) + " " + ToString(v(2)) + " " + ToString(v(3));
}

// A 4-vector option (x y z yaw) that overrides an Options field only when given.
struct Vector4Flag {
  std::vector<double> values;
  CLI::Option* option = nullptr;
  void Add(CLI::App* app, const std::string& name, const std::string& help,
           const Eigen::Vector4d& default_value) {
    option = app->add_option(name, values,
                             help + " (x y z yaw; default " + Describe(default_value) + ")")
                 ->expected(4);
  }
  void ApplyTo(Eigen::Vector4d* field) const {
    if (option->count() > 0) *field = Eigen::Vector4d(values[0], values[1], values[2], values[3]);
  }
};

struct RandomArgs {
  std::string config_path;
  std::string output;
  std::string seed;  // parsed strictly: CLI11 would wrap -1 to 2^64 − 1
  int order = RandomTrajectoryOptions{}.order;
  int num_control_points = RandomTrajectoryOptions{}.num_control_points;
  double knot_spacing = RandomTrajectoryOptions{}.knot_spacing;
  Vector4Flag start, end_min, end_max, excursion, v_max, a_max, epsilon;
  CLI::Option *seed_opt, *order_opt, *num_opt, *spacing_opt;
};

void RunRandom(RandomArgs args, const Context& context) {
  PrepareOutputs({{"--config", args.config_path}}, {{"-o", &args.output, false, true}});
  // Defaults, then the config file, then explicit flags.
  RandomTrajectoryOptions options;
  if (!args.config_path.empty()) {
    const YAML::Node root = yaml::ParseFile(args.config_path);
    yaml::CheckKeys(root, args.config_path + ":", {"random_trajectory"});
    if (root["random_trajectory"]) {
      options = ReadValidated(root["random_trajectory"], args.config_path + ": random_trajectory",
                              RandomTrajectoryOptions{});
    }
  }
  if (args.seed_opt->count() > 0) options.seed = yaml::ReadUint64(YAML::Node(args.seed), "--seed");
  if (args.order_opt->count() > 0) options.order = args.order;
  if (args.num_opt->count() > 0) options.num_control_points = args.num_control_points;
  if (args.spacing_opt->count() > 0) options.knot_spacing = args.knot_spacing;
  args.start.ApplyTo(&options.start);
  args.end_min.ApplyTo(&options.end_min);
  args.end_max.ApplyTo(&options.end_max);
  args.excursion.ApplyTo(&options.excursion);
  args.v_max.ApplyTo(&options.limits.v_max);
  args.a_max.ApplyTo(&options.limits.a_max);
  args.epsilon.ApplyTo(&options.limits.epsilon);

  const RandomTrajectory r = GenerateRandomTrajectory(options);
  YAML::Node metadata;
  metadata["generator"] = "oat trajectory random";
  metadata["seed"] = options.seed;
  metadata["start"] = yaml::VectorNode(r.start);
  metadata["end"] = yaml::VectorNode(r.end);
  YAML::Node resolved;
  resolved["random_trajectory"] = WriteYaml(options);
  WriteResultWithRecord(args.output, TrajectoryToYaml(r.trajectory, metadata), context.command_line,
                        resolved);
  std::printf("wrote %s: %d control points, %.3g s, end (%.3f, %.3f, %.3f, yaw %.3f)\n",
              args.output.c_str(), r.trajectory.num_control_points(), r.trajectory.duration(),
              r.end(0), r.end(1), r.end(2), r.end(3));
}

struct SampleArgs {
  std::string input, output, tum_output;
  double rate = 100.0;
};

void RunSample(SampleArgs args, const Context& context) {
  PrepareOutputs({{"trajectory", args.input}}, {{"-o", &args.output, false, true},
                                                {"--tum", &args.tum_output, false, false, true}});
  const FlatTrajectory<double> trajectory = ReadTrajectoryFile(args.input);
  const std::vector<TrajectorySample> samples = SampleTrajectory(trajectory, args.rate);
  YAML::Node resolved;
  resolved["input"] = args.input;
  resolved["rate"] = yaml::Number(args.rate);
  resolved["tum"] = args.tum_output;
  std::vector<FileContents> companions;
  if (!args.tum_output.empty()) companions.emplace_back(args.tum_output, SamplesToTum(samples));
  WriteResultWithRecord(args.output, SamplesToCsv(samples), context.command_line, resolved,
                        std::move(companions));
  std::printf("wrote %s: %zu samples at %g Hz over [%g, %g] s\n", args.output.c_str(),
              samples.size(), args.rate, trajectory.t0(), trajectory.t_end());
}

}  // namespace

void AddTrajectoryCommands(CLI::App& app, const Context& context) {
  CLI::App* trajectory =
      app.add_subcommand("trajectory", "Flat-output trajectories: generate and sample");
  trajectory->require_subcommand(1);

  auto random_args = std::make_shared<RandomArgs>();
  CLI::App* random = trajectory->add_subcommand(
      "random", "Generate a random feasible trajectory (paper §VI-A): fixed start, random end");
  RandomArgs& r = *random_args;
  random->add_option("-o,--output", r.output, "Trajectory file to write (YAML)")->required();
  random
      ->add_option("--config", r.config_path,
                   "YAML file with a random_trajectory: section (flags override it)")
      ->check(CLI::ExistingFile);
  const RandomTrajectoryOptions defaults;
  r.seed_opt = random->add_option("--seed", r.seed, "Random seed, 0 … 2^64 − 1 (default 0)");
  r.order_opt = random->add_option("--order", r.order, "Spline order k")->capture_default_str();
  r.num_opt =
      random->add_option("--control-points", r.num_control_points, "Number of control points")
          ->capture_default_str();
  r.spacing_opt = random->add_option("--knot-spacing", r.knot_spacing, "Control point spacing [s]")
                      ->capture_default_str();
  r.start.Add(random, "--start", "Fixed start", defaults.start);
  r.end_min.Add(random, "--end-min", "Lower corner of the end box", defaults.end_min);
  r.end_max.Add(random, "--end-max", "Upper corner of the end box", defaults.end_max);
  r.excursion.Add(random, "--excursion", "Half-width of the free control points' perturbation",
                  defaults.excursion);
  r.v_max.Add(random, "--v-max", "Per-axis velocity limit", defaults.limits.v_max);
  r.a_max.Add(random, "--a-max", "Per-axis acceleration limit", defaults.limits.a_max);
  r.epsilon.Add(random, "--epsilon", "Start/end tolerance ε", defaults.limits.epsilon);
  random->callback([random_args, &context] { RunRandom(*random_args, context); });

  auto sample_args = std::make_shared<SampleArgs>();
  CLI::App* sample = trajectory->add_subcommand(
      "sample", "Sample a trajectory to a CSV of (t, state, ideal IMU input)");
  sample->add_option("trajectory", sample_args->input, "Trajectory file (YAML)")->required();
  sample->add_option("-o,--output", sample_args->output, "CSV file to write")->required();
  sample->add_option("--rate", sample_args->rate, "Sampling rate [Hz]")->capture_default_str();
  sample->add_option("--tum", sample_args->tum_output,
                     "Also write the poses in TUM format (t px py pz qx qy qz qw)");
  sample->callback([sample_args, &context] { RunSample(*sample_args, context); });
}

}  // namespace oat::cli
