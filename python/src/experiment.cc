// oat.run_experiment and oat.merge_experiments: a study (docs/experiment.md) from a YAML
// path, a dict or an ExperimentOptions, run, resumed or merged as `oat experiment` does.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/yaml.h"
#include "oat/experiment/experiment_file.h"
#include "oat/experiment/metrics.h"
#include "oat/experiment/runner.h"
#include "python/src/options.h"

namespace oat::python {

namespace {

namespace fs = std::filesystem;

// A study from an experiment file's path (with `fields` merged into its root before it is
// read, as an edit of the file would be), a dict of its root, or an ExperimentOptions.
experiment::ExperimentOptions StudyArg(py::handle config, const py::dict& fields) {
  if (config.is_none()) {
    throw Error(
        "config: give an experiment file's path, a dict of its root or an "
        "ExperimentOptions (configs/paper.yaml is the paper's protocol)");
  }
  if (PyUnicode_Check(config.ptr()) || py::hasattr(config, "__fspath__")) {
    const std::string path = PathArg(config, "config");
    YAML::Node root = yaml::ParseFile(path);
    if (!fields.empty()) root = MergeYaml(root, ToYamlNode(fields, path + ":"));
    return experiment::ReadExperimentOptions(root, path + ":");
  }
  return ToOptions<experiment::ExperimentOptions>(config, fields);
}

std::string CommandLine(const std::string& what) { return "python: oat." + what; }

}  // namespace

void BindExperiment(py::module_& m) {
  m.def(
      "summary_columns", [] { return experiment::SummaryCsvColumns(); },
      "The columns of a study's summary.csv, in order: the run record's field list "
      "(docs/file_formats.md). Readers of summary.csv take the names from here.");
  m.def(
      "methods_columns", [] { return experiment::MethodsCsvColumns(); },
      "The columns of a study's methods.csv, in order: the method's field list.");
  m.def(
      "trajectory_metric_names", [] { return experiment::TrajectoryMetricNames(); },
      "The 12 observability metrics recorded per trajectory, in order: "
      "<e2log|stochastic>_<subblock|marginal>_<trace|min_eig|log_det>; summary.csv's "
      "columns metric_<name>.");
  m.def(
      "run_experiment",
      [](py::handle config, py::handle output_path, const std::string& shard, py::handle jobs,
         py::object progress, py::kwargs fields) {
        if (!progress.is_none() && !PyCallable_Check(progress.ptr())) {
          throw Error("progress: expected a callable progress(done, total) or None, got " +
                      std::string(py::repr(progress)));
        }
        const std::string output = PathArg(output_path, "output");
        experiment::ExperimentOptions options = StudyArg(config, fields);
        if (!jobs.is_none()) {
          // Checked here too, since the folder is claimed (and so made) before RunExperiment
          // validates: a bad count must leave nothing behind.
          options.jobs = IntArg(jobs, "jobs");
          options.Validate();
        }
        const experiment::Shard s = experiment::Shard::Parse(shard, "shard");
        experiment::ProgressCallback callback;
        if (!progress.is_none()) {
          callback = [progress](int done, int total) {
            py::gil_scoped_acquire acquire;
            progress(done, total);
          };
        }
        experiment::ExperimentSummary summary;
        {
          py::gil_scoped_release release;
          // Another thread's study, or merge, of this folder is refused (DirectoryLock).
          const DirectoryLock lock(output);
          summary = experiment::RunExperiment(options, output, s, CommandLine("run_experiment"),
                                              callback);
        }
        py::dict out;
        out["runs"] = summary.runs;
        out["skipped"] = summary.skipped;
        out["failed"] = summary.failed;
        out["plans"] = summary.plans;
        out["wall_time"] = summary.wall_time;
        out["failures"] = summary.failures;
        out["directory"] = output;
        out["seed"] = options.seed;  // of the study, and so of its statistics' bootstraps
        out["report"] = (fs::path(output) / "report.md").string();
        out["summary_csv"] = (fs::path(output) / "summary.csv").string();
        return Namespace(out);
      },
      py::arg("config"), py::arg("output"), py::arg("shard") = "1/1", py::arg("jobs") = py::none(),
      py::arg("progress") = py::none(),
      "Runs a study into the folder `output`, as `oat experiment CONFIG -o OUTPUT` does, and "
      "resumes it when the folder holds it already (finished runs are kept). config: an "
      "experiment file's path, a dict of its root (experiment:, methods:, ...) or an "
      "ExperimentOptions; keyword arguments override root sections (experiment={'trials': "
      "4}). shard 'I/N' runs one slice; jobs threads (0: all cores); progress(done, total) is "
      "called as the study's steps finish (trajectories planned and runs flown; not at all "
      "when nothing is left to run). Failed runs are recorded, not raised: see `failed` and "
      "`failures` in the returned namespace, with the directory, the report's path and the "
      "study's seed. This is the compiled study alone: oat.run_experiment, the package's, "
      "also writes the statistics and figures. The GIL is released while it runs.");
  m.def(
      "merge_experiments",
      [](const py::iterable& source_paths, py::handle output_path) {
        if (PyUnicode_Check(source_paths.ptr())) {
          throw Error("sources: expected a list of shard folders, got the string " +
                      std::string(py::repr(source_paths)));
        }
        std::vector<std::string> sources;
        for (const py::handle source : source_paths) {
          sources.push_back(PathArg(source, "sources[" + std::to_string(sources.size()) + "]"));
        }
        if (sources.empty()) throw Error("merge_experiments: give the shard directories");
        const std::string output = PathArg(output_path, "output");
        const experiment::ExperimentOptions options =
            experiment::ReadRecordedExperiment(sources[0]);
        py::gil_scoped_release release;
        const bool existed = fs::exists(output);
        const DirectoryLock lock(output);
        try {
          experiment::MergeExperiments(options, sources, output, CommandLine("merge_experiments"));
        } catch (const Error&) {
          std::error_code ec;
          if (!existed) fs::remove(output, ec);  // only if still empty
          throw;
        }
        py::gil_scoped_acquire acquire;
        py::dict out;
        out["directory"] = output;
        out["seed"] = options.seed;
        return Namespace(out);
      },
      py::arg("sources"), py::arg("output"),
      "Merges shard folders of one study into `output`, as `oat experiment merge` does, and "
      "returns a namespace of its directory and the study's seed.");
  m.def(
      "experiment_configuration",
      [](py::handle config, py::kwargs fields) {
        return yaml::Emit(experiment::ResolvedConfiguration(StudyArg(config, fields)));
      },
      py::arg("config"),
      "The study's fully resolved configuration as YAML: what its experiment.run.yaml "
      "records and what resume and merge compare.");
}

}  // namespace oat::python
