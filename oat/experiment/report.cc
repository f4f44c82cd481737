// The report files of an experiment directory, and merging shard directories.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/limits.h"
#include "oat/common/run_record.h"
#include "oat/common/yaml.h"
#include "oat/experiment/runner.h"

namespace oat::experiment {
namespace fs = std::filesystem;
namespace {

std::string Number(double value) { return ToString(value); }

/// The paper's Table I (Grebe, Wise & Kelly), low / medium / high = 4 / 40 / 400 landmarks.
constexpr const char* kPaperTable =
    "| method | norm. cost | SSE [m²], low | SSE, med. | SSE, high | cost × error, low | med. | "
    "high |\n"
    "|---|---|---|---|---|---|---|---|\n"
    "| Random | 0.20 | 4.50 | 0.88 | 0.72 | 0.90 | 0.18 | 0.14 |\n"
    "| Min. Max. Accel. | **0.02** | 4.79 | 1.54 | 1.17 | **0.10** | **0.03** | **0.02** |\n"
    "| Deterministic | 1.00 | 4.32 | **0.85** | **0.59** | 4.32 | 0.85 | 0.59 |\n"
    "| Stochastic | 0.10 | **4.27** | 0.96 | 0.70 | 0.43 | 0.10 | 0.07 |\n";

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// With the batch estimator in the study: per method and level, the final |p_IC| error under
/// each estimator (median over the trials both finished) and the median of the paired ratio
/// MSCKF / batch; the confidence intervals and tests are the statistics section's.
std::string EstimatorMarkdown(const std::vector<RunStatus>& rows, const ExperimentOptions& options,
                              const std::vector<int>& levels) {
  std::string md =
      "## MSCKF against the batch estimator\n\nThe final |p̂_IC − p_IC| [mm] of the same flights "
      "under the MSCKF and under the batch estimator (docs/estimation.md, \"The batch "
      "estimator\"): medians over the trials where both finished and the batch converged, the "
      "median of the paired ratio MSCKF / batch (> 1: the batch calibrates better), and the "
      "number of pairs (with the batch runs that did not converge or failed, left out).\n\n"
      "| method | landmarks | MSCKF | batch | MSCKF / batch | n (not converged, failed) |\n"
      "|---|---|---|---|---|---|\n";
  for (const MethodSpec& m : options.methods) {
    for (const int level : levels) {
      const std::vector<int>& own = m.landmark_levels;
      if (!own.empty() && std::find(own.begin(), own.end(), level) == own.end()) continue;
      std::vector<double> msckf, batch, ratio;
      int not_converged = 0, failed = 0;
      for (const RunStatus& r : rows) {
        if (!r.ok() || r.method != m.name || r.landmarks != level || !r.batch) continue;
        if (r.batch->status == "not_converged") ++not_converged;
        if (r.batch->status == "failed") ++failed;
        if (r.batch->status != "ok") continue;
        const double msckf_error = r.final.err_p_norm.value();
        const double batch_error = r.batch->final.err_p_norm.value();
        msckf.push_back(1e3 * msckf_error);
        batch.push_back(1e3 * batch_error);
        if (batch_error > 0.0) ratio.push_back(msckf_error / batch_error);
      }
      char line[256];
      if (msckf.empty()) {
        std::snprintf(line, sizeof line, "| %s | %d | – | – | – | 0 (%d, %d) |\n", m.label.c_str(),
                      level, not_converged, failed);
      } else {
        std::snprintf(line, sizeof line, "| %s | %d | %.2f | %.2f | %.2f | %zu (%d, %d) |\n",
                      m.label.c_str(), level, Median(msckf), Median(batch),
                      ratio.empty() ? std::nan("") : Median(ratio), msckf.size(), not_converged,
                      failed);
      }
      md += line;
    }
  }
  return md + "\n";
}

/// The headline: the final |p_IC| error per method and level, median and mean over the
/// trials [mm]. The paper's SSE over the whole flight is dominated by the first second,
/// before the filter's first update (docs/experiment.md).
std::string FinalErrorMarkdown(const std::vector<RunStatus>& rows, const ExperimentOptions& options,
                               const std::vector<int>& levels) {
  std::string md =
      "## Final extrinsic translation error\n\n|p̂_IC − p_IC| at the end of the flight [mm]: "
      "median (mean) over the trials that finished, and their number.\n\n| method |";
  std::string rule = "|---|";
  for (const int level : levels) {
    md += ' ';
    md += std::to_string(level);
    md += " landmarks |";
    rule += "---|";
  }
  md += '\n';
  md += rule;
  md += '\n';
  for (const MethodSpec& m : options.methods) {
    md += "| ";
    md += m.label;
    md += " |";
    for (const int level : levels) {
      std::vector<double> errors;
      for (const RunStatus& r : rows) {
        if (r.ok() && r.method == m.name && r.landmarks == level) {
          errors.push_back(1e3 * r.final.err_p_norm.value());
        }
      }
      if (errors.empty()) {
        md += " – |";
        continue;
      }
      const size_t n = errors.size();
      const double median = Median(errors);
      double mean = 0.0;
      for (const double e : errors) mean += e / static_cast<double>(n);
      char cell[96];
      std::snprintf(cell, sizeof(cell), " %.1f (%.1f), n = %zu |", median, mean, n);
      md += cell;
    }
    md += "\n";
  }
  return md;
}

}  // namespace

std::vector<TableRow> WriteReport(const ExperimentOptions& options, const std::string& dir) {
  int missing = 0;
  std::vector<RunStatus> rows = CollectRuns(options, dir, &missing);
  NormalizeCosts(&rows);

  std::vector<MethodRow> method_rows;
  std::vector<std::pair<std::string, std::string>> methods;
  for (const MethodSpec& m : options.methods) {
    method_rows.push_back(MethodRow::Of(m));
    methods.emplace_back(m.name, m.label);
  }
  std::vector<FileContents> files;
  files.emplace_back((fs::path(dir) / "report.md").string(), std::string());
  files.emplace_back((fs::path(dir) / "methods.csv").string(), TableCsv(method_rows));
  files.emplace_back((fs::path(dir) / "summary.csv").string(), TableCsv(rows));
  int ok = 0, failed = 0;
  for (const RunStatus& r : rows) ++(r.ok() ? ok : failed);

  std::vector<int> levels = options.landmark_levels;
  std::sort(levels.begin(), levels.end());
  const std::vector<TableRow> table = BuildTable(rows, methods, levels);
  const std::string table_md = TableMarkdown(table, levels);
  files.emplace_back((fs::path(dir) / "table.md").string(),
                     "# Table I: calibration of the extrinsic translation\n\n" + table_md);

  std::string report = "# OAT experiment report\n\n";
  report +=
      std::to_string(options.trials) + " trials × " + std::to_string(options.methods.size()) +
      " methods × " + std::to_string(levels.size()) + " landmark levels: " + std::to_string(ok) +
      " runs finished, " + std::to_string(failed) + " failed, " + std::to_string(missing) +
      " not run (yet). Seed " + std::to_string(options.seed) + ", trajectories of " +
      Number(options.random_trajectory.num_control_points) + " control points over " +
      Number((options.random_trajectory.num_control_points - options.random_trajectory.order + 1) *
             options.random_trajectory.knot_spacing) +
      " s.\n\n";
  report += FinalErrorMarkdown(rows, options, levels);
  if (options.RunsBatch()) report += "\n" + EstimatorMarkdown(rows, options, levels);
  report +=
      "\n<!-- oat-statistics:begin -->\n## Statistics\n\nNot computed yet: "
      "`python3 -m oat.study DIR` (the Python package oat) writes them here and to "
      "statistics.csv (oat experiment runs it when the package is built and /usr/bin/python3 "
      "has numpy, scipy and statsmodels).\n"
      "<!-- oat-statistics:end -->\n\n";
  report +=
      "## Table I, this run\n\nNormalised cost: the finite-difference knot-acceleration cost, "
      "divided by the mean cost of the most expensive method (no unit). SSE: Σ‖p̂_IC − p_IC‖² over "
      "the estimates at the camera rate, mean over trials, in m² (the paper's unit, so that "
      "the two tables compare directly; 1 m² = 10⁶ mm²). Cost × error: the product of the two "
      "means, in m². Bold: the best of each column.\n\n" +
      table_md;
  report +=
      "\n## Table I, the paper (Grebe, Wise & Kelly)\n\nLow, medium, high: 4, 40, 400 "
      "landmarks per frame; six trials; OpenVINS in Gazebo/RotorS.\n\n";
  report += kPaperTable;
  report +=
      "\nThe absolute SSE depends on the trajectory's duration, the estimator and the initial "
      "extrinsic error, so compare the ordering of the methods and the ratios between levels "
      "rather than the raw values; docs/experiment.md discusses where OAT agrees with the "
      "paper and where it does not.\n";
  report += "\n## Figures\n\n";
  report +=
      "Trajectories of one trial (start ○, goal "
      "☆):\n\n![trajectories](figures/trajectories.png)\n\n";
  // The figure draws a 1σ band from five trials on, each trial's curve below (oat.study's MIN_N).
  report += std::string("Extrinsic translation error per axis [mm], ") +
            (options.trials >= 5 ? "mean ± 1σ over trials" : "the mean and each trial") +
            ", the paper's four methods at " + std::to_string(levels.back()) +
            " landmarks:\n\n"
            "![extrinsic error](figures/extrinsic_error.png)\n\n";
  report +=
      "Sensitivity to the landmark count (deterministic and stochastic), mean |p_IC| error "
      "over trials [mm]:\n\n"
      "![sensitivity](figures/sensitivity.png)\n\n";
  report +=
      "Final translation error per method and level [mm], one dot per trial:\n\n![final "
      "errors](figures/final_errors.png)\n\n";
  report +=
      "Per-run figures are in summary.csv; each run's settings and status in "
      "runs/trial_T/<method>_lm<N>.yaml. The figures are drawn by `python3 -m oat.study DIR` "
      "(oat experiment runs it when the Python package oat is built and /usr/bin/python3 has "
      "matplotlib).\n";
  // The report and its tables as one unit (report.md is the set's primary file).
  files.front().second = std::move(report);
  WriteFilesAtomically(files);
  return table;
}

namespace {

/// A study's files are read within these: a trajectory file's cap (a run's status is far
/// smaller), and a trajectory's samples at the most experiment.sample_rate allows (1e6 rows of
/// ~410 bytes; a run's errors CSV is smaller).
constexpr std::uintmax_t kMaxStudyYamlBytes =
    static_cast<std::uintmax_t>(limits::kMaxTrajectoryFileBytes);
constexpr std::uintmax_t kMaxStudyCsvBytes =
    static_cast<std::uintmax_t>(limits::kMaxEstimatesFileBytes);

/// A run or a trajectory of a study directory: its status or trajectory file (which marks it
/// complete) and the CSV of the same name beside it, if any.
struct StudyUnit {
  fs::path yaml;  ///< absolute
  std::optional<fs::path> csv;
};

/// The units of the study directory `dir`, by path relative to it (`runs/trial_0/random_lm4`),
/// each checked against the study `digest`. Only `<name>.yaml` and `<name>.csv` under
/// trajectories/trial_T and runs/trial_T are a study's: anything else (a temporary, a journal,
/// a stray file, a CSV whose status file is missing: a run that did not finish) is not copied.
std::map<fs::path, StudyUnit> StudyUnits(const std::string& dir, const std::string& digest,
                                         bool record_matched) {
  std::map<fs::path, StudyUnit> units;
  for (const char* sub : {"trajectories", "runs"}) {
    const fs::path root = fs::path(dir) / sub;
    std::error_code ec;
    if (!fs::is_directory(fs::symlink_status(root, ec))) continue;
    for (const fs::directory_entry& entry : fs::recursive_directory_iterator(root)) {
      const fs::path& path = entry.path();
      const std::string name = path.filename().string();
      if (IsStagedTemporary(name)) continue;
      if (path.extension() == ".commit") {
        throw Error("journal '" + path.string() +
                    "': OAT writes no journal in a study's runs/ or trajectories/; not merged "
                    "(remove it if OAT did not write it)");
      }
      const bool study_file = path.extension() == ".yaml" || path.extension() == ".csv";
      if (study_file && (entry.is_symlink() || !entry.is_regular_file())) {
        throw Error("file '" + path.string() +
                    "': a symbolic link or not a regular file where a study writes one; not "
                    "merged");
      }
      if (path.extension() != ".yaml" ||
          path.parent_path().filename().string().rfind("trial_", 0) != 0) {
        continue;
      }
      const YAML::Node file = yaml::ParseFile(path.string(), kMaxStudyYamlBytes);
      CheckStudyFile(path.string(), file, digest, record_matched);
      const fs::path csv_path = fs::path(path).replace_extension(".csv");
      const fs::file_status csv_status = fs::symlink_status(csv_path, ec);
      if (fs::exists(csv_status) && !fs::is_regular_file(csv_status)) {
        throw Error("file '" + csv_path.string() +
                    "': a symbolic link or not a regular file where a study writes one; not "
                    "merged");
      }
      CheckStudyCsv(path.string(), file);  // the CSV half of the unit is its own
      StudyUnit unit{path, std::nullopt};
      const fs::path csv = fs::path(path).replace_extension(".csv");
      if (fs::is_regular_file(fs::symlink_status(csv, ec))) unit.csv = csv;
      units[fs::relative(path, dir).replace_extension()] = unit;
    }
  }
  return units;
}

std::string UnitText(const StudyUnit& unit) {
  return ReadFile(unit.yaml.string(), kMaxStudyYamlBytes) + "\n--- csv ---\n" +
         (unit.csv ? ReadFile(unit.csv->string(), kMaxStudyCsvBytes) : std::string());
}

}  // namespace

void MergeExperiments(const ExperimentOptions& options, const std::vector<std::string>& sources,
                      const std::string& output, const std::string& command_line) {
  if (sources.empty()) throw Error("experiment merge: give at least one directory");
  const YAML::Node resolved = ResolvedConfiguration(options);
  const std::string resolved_text = yaml::Emit(resolved);
  const std::string digest = StudyDigest(resolved_text);
  // Every source and the output are held for the merge: none may be written meanwhile.
  std::vector<std::unique_ptr<DirectoryLock>> locks;
  std::vector<std::map<fs::path, StudyUnit>> source_units;
  for (const std::string& source : sources) {
    if (!fs::exists(source)) throw Error("experiment merge: '" + source + "': not found");
    if (!fs::is_directory(source))
      throw Error("experiment merge: '" + source + "' is not a directory");
    locks.push_back(std::make_unique<DirectoryLock>(source));  // shared if named twice
    const std::string record = RunRecordPath((fs::path(source) / "experiment").string());
    if (!fs::exists(record)) {
      throw Error("experiment merge: " + record + ": not found (not an experiment directory?)");
    }
    if (ReadRecordedStudy(record, resolved_text) != RecordedStudy::kThis) {
      throw Error("experiment merge: " + record + " records a different experiment");
    }
    source_units.push_back(StudyUnits(source, digest, /*record_matched=*/true));
  }
  // The output may be a source (the others are merged into it), but not inside one, nor hold
  // one: a study would be nested in another's directory.
  for (const std::string& source : sources) {
    if (IsWithin(output, source, /*strictly=*/true) ||
        IsWithin(source, output, /*strictly=*/true)) {
      throw Error("experiment merge: the output '" + output + "' and the source '" + source +
                  "' lie one inside the other; merge into a directory of its own (or into a "
                  "source itself)");
    }
  }
  locks.push_back(std::make_unique<DirectoryLock>(output));  // shared if it is a source
  // The output is held: what killed writes left in it is recovered before it is read.
  CheckExperimentDirectory(output);
  RecoverDirectory(*locks.back(), output, {ReportFileNames()}, {"trajectories", "runs"});
  const std::string output_record = RunRecordPath((fs::path(output) / "experiment").string());
  const RecordedStudy output_study = ReadRecordedStudy(output_record, resolved_text);
  if (output_study == RecordedStudy::kOther) {
    throw Error("experiment merge: " + output_record +
                " records a different experiment; merge into another directory");
  }
  // The output's own runs must be this study's too, whatever its record says (it may be
  // missing, empty or damaged): the report would include them.
  std::map<fs::path, StudyUnit> chosen =
      StudyUnits(output, digest, output_study == RecordedStudy::kThis);
  std::set<fs::path> from_output;
  for (const auto& [relative, unit] : chosen) from_output.insert(relative);
  // Decide every unit's copy first, so that a conflict leaves `output` untouched.
  const auto reconcile = [](const fs::path& relative, const StudyUnit& kept,
                            const StudyUnit& other) {
    // Returns whether `other` replaces `kept`; throws for a conflict.
    const std::string kept_text = UnitText(kept), other_text = UnitText(other);
    if (kept_text == other_text) return false;
    const std::string where = kept.yaml.string() + " and " + other.yaml.string();
    if (relative.begin()->string() == "runs") {
      // Two copies of one run: a finished one is kept over a failed one; two finished
      // copies must agree except for their run time.
      const YAML::Node a = yaml::ParseFile(kept.yaml.string(), kMaxStudyYamlBytes);
      const YAML::Node b = yaml::ParseFile(other.yaml.string(), kMaxStudyYamlBytes);
      const auto ok = [](const YAML::Node& n) {
        return n.IsMap() && n["status"] && n["status"].IsScalar() && n["status"].Scalar() == "ok";
      };
      if (ok(a) != ok(b)) return ok(b);
      if (!ok(a)) return false;  // two failures: either is rerun on resume
      YAML::Node a_rest = YAML::Clone(a), b_rest = YAML::Clone(b);
      a_rest.remove("runtime_s");
      b_rest.remove("runtime_s");
      const bool same_csv = (kept.csv ? ReadFile(kept.csv->string(), kMaxStudyCsvBytes) : "") ==
                            (other.csv ? ReadFile(other.csv->string(), kMaxStudyCsvBytes) : "");
      if (yaml::Emit(a_rest) == yaml::Emit(b_rest) && same_csv) return false;
    }
    throw Error("experiment merge: conflicting copies of " + relative.string() + ".yaml (" + where +
                "); were they run with different configurations or software?");
  };
  for (const std::map<fs::path, StudyUnit>& units : source_units) {
    for (const auto& [relative, unit] : units) {
      const auto it = chosen.find(relative);
      if (it == chosen.end()) {
        chosen[relative] = unit;
      } else if (it->second.yaml != unit.yaml && reconcile(relative, it->second, unit)) {
        it->second = unit;
        from_output.erase(relative);
      }
    }
  }
  // The output is this study's from here on: its record first (no run files without it),
  // then what killed writes left removed, then the units, each CSV before the file that
  // marks it complete, then the report.
  WriteRunRecord((fs::path(output) / "experiment").string(), command_line, resolved);
  for (const auto& [relative, unit] : chosen) {
    if (from_output.count(relative) > 0) continue;  // already there
    const fs::path target = fs::path(output) / relative;
    const std::string stem = target.string();
    std::error_code ec;
    if (unit.csv) {
      WriteFileAtomically(stem + ".csv", ReadFile(unit.csv->string(), kMaxStudyCsvBytes));
    } else if (fs::exists(stem + ".csv", ec)) {
      fs::remove(stem + ".csv", ec);  // a stale CSV of the unit it replaces
    }
    WriteFileAtomically(stem + ".yaml", ReadFile(unit.yaml.string(), kMaxStudyYamlBytes));
  }
  WriteReport(options, output);
}

}  // namespace oat::experiment
