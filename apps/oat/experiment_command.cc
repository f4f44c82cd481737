// oat experiment: the paper's experiment end to end (docs/math.md §11) — trials × methods ×
// landmark levels, planned, flown, estimated and evaluated in parallel, resumable and
// shardable; and `oat experiment merge` to combine shard directories.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "apps/oat/commands.h"
#include "apps/oat/progress.h"
#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/limits.h"
#include "oat/common/yaml.h"
#include "oat/experiment/experiment_file.h"
#include "oat/experiment/runner.h"

// The folders that hold the Python package oat (with oat.study): the build tree's, when the
// package is built (OAT_PYTHON), and the installed one.
#ifndef OAT_PYTHON_PACKAGE_DIR
#define OAT_PYTHON_PACKAGE_DIR ""
#endif
#ifndef OAT_INSTALLED_PYTHON_PACKAGE_DIR
#define OAT_INSTALLED_PYTHON_PACKAGE_DIR ""
#endif

namespace oat::cli {
namespace fs = std::filesystem;
namespace {

struct ExperimentArgs {
  std::string config_path, output, shard = "1/1";
  int jobs = 0;
  CLI::Option* jobs_opt = nullptr;
  bool no_figures = false;
  bool no_statistics = false;
  std::vector<std::string> sources;
  std::string merge_output;
  CLI::App* merge = nullptr;
};

/// The built-in short study of the README's main job: two trials of the full protocol.
experiment::ExperimentOptions QuickExperiment() {
  experiment::ExperimentOptions options;
  options.trials = 2;
  return options;
}

/// A progress bar on stderr: redrawn in place on a terminal; in a log a line per tenth of the
/// tasks and at least every 10 s (ProgressClock).
class ProgressBar {
 public:
  void operator()(int done, int total) {
    const double elapsed = clock_.elapsed();
    const double eta = done > 0 ? elapsed * (total - done) / done : 0.0;
    const int width = 30;
    const int filled = total > 0 ? width * done / total : width;
    std::string bar(static_cast<size_t>(filled), '=');
    bar.resize(width, ' ');
    const int tenth = total > 0 ? 10 * done / total : 10;
    const bool milestone = done == total || (!clock_.tty() && tenth > last_tenth_);
    if (!clock_.Due(milestone)) return;
    last_tenth_ = tenth;
    clock_.Print("[" + bar + "] " + std::to_string(done) + "/" + std::to_string(total) +
                 " tasks  elapsed " + Clock(elapsed) + "  ETA " + Clock(eta));
    if (done == total) clock_.Finish();
  }

 private:
  ProgressClock clock_;
  int last_tenth_ = 0;
};

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// The folder that holds the package oat.study, from the build tree or the installed copy,
/// or empty.
std::string PythonPackageDir() {
  for (const char* candidate : {OAT_PYTHON_PACKAGE_DIR, OAT_INSTALLED_PYTHON_PACKAGE_DIR}) {
    if (candidate[0] != '\0' && fs::exists(fs::path(candidate) / "oat" / "study" / "__main__.py")) {
      return candidate;
    }
  }
  return "";
}

/// The analysis of the study directory `dir`: `python3 -m oat.study`
/// (docs/experiment_statistics.md) under Debian's Python, which writes statistics.csv, the report's
/// statistics section and (unless `no_figures`) every figure; `no_statistics` draws the figures
/// alone. A warning, not an error, if the package, the interpreter or its numpy, scipy, statsmodels
/// or matplotlib are missing or it fails: the study's numbers are all written already. Each warning
/// names the command to run by hand.
void Analyse(const std::string& dir, std::uint64_t seed, bool no_figures, bool no_statistics) {
  if (no_figures && no_statistics) return;
  const std::string arguments = Quote(dir) + " --seed " + std::to_string(seed) +
                                (no_figures ? " --no-figures" : "") +
                                (no_statistics ? " --no-statistics" : "");
  const char* what = no_statistics ? "figures"
                     : no_figures  ? "statistics"
                                   : "statistics and figures";
  const std::string package = PythonPackageDir();
  if (package.empty() || !fs::exists("/usr/bin/python3")) {
    std::fprintf(
        stderr,
        "oat: warning: %s not written (%s); run PYTHONPATH=<build>/python /usr/bin/python3 "
        "-m oat.study %s\n",
        what,
        package.empty() ? "the Python package oat is not built: configure with -DOAT_PYTHON=ON"
                        : "no /usr/bin/python3",
        arguments.c_str());
    return;
  }
  const std::string command =
      "PYTHONPATH=" + Quote(package) + " /usr/bin/python3 -m oat.study " + arguments;
  if (std::system((command + " >/dev/null").c_str()) != 0) {
    std::fprintf(stderr,
                 "oat: warning: writing the %s failed (does /usr/bin/python3 have numpy, scipy, "
                 "statsmodels and matplotlib? scripts/install_deps.sh); run by hand: %s\n",
                 what, command.c_str());
    return;
  }
  if (!no_statistics) {
    std::printf("wrote %s/statistics.csv and the statistics of report.md\n", dir.c_str());
  }
  if (!no_figures) std::printf("wrote %s/figures/*.png, *.pdf\n", dir.c_str());
}

void PrintTable(const std::string& dir) {
  std::printf("%s", ReadFile((fs::path(dir) / "table.md").string()).c_str());
}

void RunExperimentCommand(ExperimentArgs args, const Context& context) {
  if (args.merge->parsed()) return;
  if (args.output.empty()) throw Error("oat experiment: -o DIR is required");
  PrepareOutputs({{"config", args.config_path}}, {{"-o", &args.output, true}});
  experiment::ExperimentOptions options =
      args.config_path.empty() ? QuickExperiment()
                               : experiment::ReadExperimentOptions(
                                     yaml::ParseFile(args.config_path), args.config_path + ":");
  if (args.jobs_opt->count() > 0) options.jobs = args.jobs;
  if (args.jobs_opt->count() > 0 && args.jobs < 0) {
    ThrowFieldError("--jobs", args.jobs, "must be >= 0 (0: every core)");
  }
  if (args.jobs > limits::kMaxJobs) {
    ThrowFieldError("--jobs", args.jobs,
                    "must be at most " + std::to_string(limits::kMaxJobs) + " (more than " +
                        std::to_string(limits::kJobsPerCore) + " per core are not used)");
  }
  const experiment::Shard shard = experiment::Shard::Parse(args.shard, "--shard");

  // Held until the figures and statistics are written too (RunExperiment shares it).
  const DirectoryLock lock(args.output);
  const std::vector<experiment::RunSpec> runs = experiment::ShardRuns(options, shard);
  std::printf(
      "oat experiment: %zu runs (shard %s of %zu) into %s, %d trials x %zu methods x %zu levels\n",
      runs.size(), shard.ToString().c_str(), experiment::RunList(options).size(),
      args.output.c_str(), options.trials, options.methods.size(), options.landmark_levels.size());
  std::fflush(stdout);
  ProgressBar bar;
  const experiment::ExperimentSummary summary =
      experiment::RunExperiment(options, args.output, shard, context.command_line, std::ref(bar));
  std::printf("%d runs: %d done before, %d failed, %d trajectories planned, %.1f s\n", summary.runs,
              summary.skipped, summary.failed, summary.plans, summary.wall_time);
  PrintTable(args.output);
  Analyse(args.output, options.seed, args.no_figures, args.no_statistics);
  std::printf("wrote %s/{summary.csv,table.md,report.md}\n", args.output.c_str());
  if (summary.failed > 0) {
    // Everything that could be written is; the exit status says the study is incomplete.
    const size_t shown = std::min<size_t>(summary.failures.size(), 5);
    for (size_t i = 0; i < shown; ++i) {
      std::fprintf(stderr, "oat: failed run: %s\n", summary.failures[i].c_str());
    }
    throw Error(
        std::to_string(summary.failed) + " of " + std::to_string(summary.runs) + " runs failed" +
        (summary.failures.size() > shown ? " (the first " + std::to_string(shown) + " above)"
                                         : std::string()) +
        "; each one's error is in its status file, " + args.output +
        "/runs/trial_T/<method>_lm<N>.yaml; a rerun of the same command retries them");
  }
}

void RunMerge(ExperimentArgs args, const Context& context) {
  if (args.sources.empty()) throw Error("oat experiment merge: give the shard directories");
  args.merge_output = ResolvePath(args.merge_output, "merge -o");
  // The study is the one the first directory records; the library checks every directory
  // against it.
  const experiment::ExperimentOptions options = [&] {
    try {
      return experiment::ReadRecordedExperiment(args.sources.front());
    } catch (const Error& e) {
      throw Error(std::string("oat experiment merge: ") + e.what());
    }
  }();
  // Held through the analysis (MergeExperiments shares it); a refused merge leaves no
  // output directory behind.
  const bool existed = fs::exists(args.merge_output);
  const DirectoryLock lock(args.merge_output);
  try {
    experiment::MergeExperiments(options, args.sources, args.merge_output, context.command_line);
  } catch (const Error&) {
    std::error_code ec;
    if (!existed) fs::remove(args.merge_output, ec);  // only if still empty
    throw;
  }
  int missing = 0;
  experiment::CollectRuns(options, args.merge_output, &missing);
  PrintTable(args.merge_output);
  Analyse(args.merge_output, options.seed, args.no_figures, args.no_statistics);
  std::printf("merged %zu directories into %s", args.sources.size(), args.merge_output.c_str());
  if (missing > 0) std::printf(" (%d runs still missing)", missing);
  std::printf("\n");
}

}  // namespace

void AddExperimentCommand(CLI::App& app, const Context& context) {
  auto args = std::make_shared<ExperimentArgs>();
  CLI::App* cmd = app.add_subcommand(
      "experiment",
      "The paper's experiment: trials x methods x landmark levels, planned, flown, estimated;\n"
      "without CONFIG a built-in two-trial study (configs/paper.yaml is the full protocol)");
  cmd->add_option("config", args->config_path, "Experiment configuration (YAML)")
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", args->output,
                  "Experiment directory (created; resumed if it exists)");
  cmd->add_option("--shard", args->shard, "Run only slice I of N of the run list, e.g. 2/4")
      ->capture_default_str();
  args->jobs_opt = cmd->add_option("-j,--jobs", args->jobs,
                                   "Worker threads (default: the config's, 0 = all cores)");
  cmd->add_flag("--no-figures", args->no_figures,
                "Do not draw the figures (the statistics are still computed)");
  cmd->add_flag("--no-statistics", args->no_statistics,
                "Do not compute the statistics (python3 -m oat.study: statistics.csv and the "
                "report's statistics section)");
  cmd->require_subcommand(0, 1);
  args->merge = cmd->add_subcommand("merge", "Combine shard directories into one report");
  args->merge->add_option("directories", args->sources, "Shard directories")->required();
  args->merge->add_option("-o,--output", args->merge_output, "Merged directory")->required();
  args->merge->add_flag("--no-figures", args->no_figures, "Do not draw the figures");
  args->merge->add_flag("--no-statistics", args->no_statistics, "Do not compute the statistics");
  args->merge->callback([args, &context] { RunMerge(*args, context); });
  cmd->callback([args, &context] { RunExperimentCommand(*args, context); });
}

}  // namespace oat::cli
