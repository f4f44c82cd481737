#pragma once

/// The records a study writes, one field list each (oat/common/archive.h;
/// docs/file_formats.md, "Experiment directories"). A run's status file
/// (runs/trial_T/M_lmN.yaml) is RunStatus written by WriteYaml and read back by ReadYaml; its
/// row of summary.csv is RunStatus's `Column` fields (oat/common/column_archive.h), in its
/// list's order; `oat.summary_columns()` gives Python the same names. methods.csv is
/// MethodRow's columns. So a new per-run quantity is one field in RunStatus (with a Column
/// tag if the table shows it) and the line that computes it.
///
/// Every figure is optional: a run that failed records none, a run of an older version may
/// lack some, and a value that is not finite (a NEES without samples) is not recorded. In
/// summary.csv an absent figure is an empty cell.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "oat/common/archive.h"
#include "oat/common/constants.h"
#include "oat/estimation/batch_estimator.h"
#include "oat/estimation/estimate.h"
#include "oat/estimation/evaluation.h"
#include "oat/sensor/calibration.h"
#include "oat/sim/simulator.h"

namespace oat::experiment {

struct MethodSpec;

/// `value` if it is finite, else not recorded.
std::optional<double> Finite(double value);
std::optional<Eigen::Vector3d> Finite(const Eigen::Vector3d& value);

/// The final T_IC errors and σ an estimator reached on a flight (the last estimate's).
/// Plain values: the records that hold one list its fields, under the same keys.
struct FinalExtrinsics {
  std::optional<Eigen::Vector3d> err_p;    ///< estimated − true p_IC [m]
  std::optional<double> err_p_norm;        ///< [m]
  std::optional<double> err_q_deg;         ///< the attitude error's angle [deg]
  std::optional<Eigen::Vector3d> sigma_p;  ///< the estimator's σ of p_IC per axis [m]
  std::optional<Eigen::Vector3d> sigma_q;  ///< and of θ_IC [rad]; absent: not known
  /// Where the estimator calibrated the time offset (absent otherwise, and its columns then
  /// too): t̂_d − t_d [s] and the estimator's σ of t_d [s] (absent when not known).
  std::optional<double> err_t_d;
  std::optional<double> sigma_t_d;

  /// From an evaluation and the estimate it ends with (its covariance's T_IC blocks: σ are
  /// left out when that covariance is not finite, a rank-deficient batch covariance); the
  /// time offset's figures when the estimator calibrated it.
  static FinalExtrinsics Of(const estimation::EvaluationSummary& summary,
                            const estimation::EstimateSample& last, bool calibrated_time_offset);
};

/// The landmark model's predicted posterior σ of T_IC after the flight (docs/math.md §13)
/// and, where the estimator calibrated the time offset, of t_d (absent otherwise, and its
/// column then too).
struct PredictedSigma {
  std::optional<Eigen::Vector3d> p_IC;  ///< [m]
  std::optional<Eigen::Vector3d> q_IC;  ///< [rad]
  std::optional<double> t_d;            ///< [s]
  std::optional<std::string> error;     ///< why it could not be evaluated

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("p_IC", &p_IC, Column("sigma_p"));
    a->Visit("q_IC", &q_IC, Column("sigma_q", "_deg", kRadToDeg));
    // Prefixed with the record's "predicted_": predicted_sigma_t_d_ms.
    a->Visit("t_d", &t_d, Column("sigma_t_d", "_ms", kSecondsToMilliseconds).WhenRecorded());
    a->Visit("error", &error);
  }
};

/// The trajectory's observability metrics (TrajectoryMetricNames), by name.
struct MetricValues {
  static constexpr int kCount = 12;
  std::array<std::optional<double>, kCount> values;

  /// The recorded values in TrajectoryMetricNames's order, NaN where absent.
  std::vector<double> ToVector() const;
  static MetricValues FromVector(const std::vector<double>& values);

  template <typename Archive>
  void Serialize(Archive* a) {
    const std::vector<std::string>& names = Names();
    for (int i = 0; i < kCount; ++i) a->Visit(names[i], &values[i], Column(names[i]));
  }

 private:
  static const std::vector<std::string>& Names();
};

/// The batch estimator's run on a flight (a run status's `batch:`; docs/experiment.md,
/// "Two estimators"): ok, not_converged (the last iterate's figures, still recorded) or
/// failed (with the error; the run stays ok, its MSCKF figures are valid).
struct BatchRecord {
  std::string status;  ///< ok | not_converged | failed
  std::optional<std::string> error;
  std::optional<estimation::BatchCovariance> covariance;  ///< computed | rank_deficient
  FinalExtrinsics final;
  std::optional<int> iterations;
  std::optional<double> solve_s;       ///< [s]
  std::optional<double> covariance_s;  ///< [s]
  std::optional<std::string> report;   ///< BatchSummary::BriefReport

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("status", &status, Column("status"));
    a->Visit("error", &error);
    a->Visit("covariance", &covariance);
    a->Visit("final_err_p", &final.err_p);
    a->Visit("final_err_p_norm", &final.err_p_norm, Column("final_err_p_norm"));
    a->Visit("final_err_q_deg", &final.err_q_deg, Column("final_err_q_deg"));
    a->Visit("final_sigma_p_IC", &final.sigma_p, Column("final_sigma_p"));
    a->Visit("final_sigma_q_IC", &final.sigma_q);
    a->Visit("final_err_t_d", &final.err_t_d,
             Column("final_err_t_d", "_ms", kSecondsToMilliseconds).WhenRecorded());
    a->Visit("final_sigma_t_d", &final.sigma_t_d,
             Column("final_sigma_t_d", "_ms", kSecondsToMilliseconds).WhenRecorded());
    a->Visit("iterations", &iterations);
    a->Visit("solve_s", &solve_s);
    a->Visit("covariance_s", &covariance_s);
    a->Visit("report", &report);
  }
};

/// What one run records, and its row of summary.csv.
struct RunStatus {
  int trial = 0;
  std::string method;  ///< the method's name
  int landmarks = 0;   ///< per camera and frame
  std::string study;   ///< the study's digest (StudyDigest)
  std::optional<std::uint64_t> sensor_seed;
  std::optional<sensor::RigidTransform> initial_extrinsics;  ///< the estimator's start
  std::string status = "failed";                             ///< ok | failed
  std::optional<std::string> error;                          ///< why it failed
  std::optional<std::string> csv_digest;    ///< of the run's CSV beside it (CheckStudyCsv)
  std::optional<double> acceleration_cost;  ///< J = Σ‖a_i‖² at the knots [m²/s⁴]
  std::optional<double> normalized_cost;    ///< J / max over methods of mean J (the table's)
  std::optional<double> sse_p_IC;       ///< Σ_k ‖p̂_IC − p_IC‖² at the camera rate [m²]
  std::optional<double> cost_x_error;   ///< normalized_cost × sse_p_IC
  FinalExtrinsics final;                ///< the MSCKF's
  std::optional<MetricValues> metrics;  ///< the trajectory's (TrajectoryMetrics)
  std::optional<PredictedSigma> predicted_sigma;
  std::optional<double> rms_position_error;    ///< [m]
  std::optional<double> mean_nees_pose;        ///< (absent: no sample had one)
  std::optional<double> mean_nees_extrinsics;  ///< (absent: T_IC not estimated)
  std::optional<double> mean_nees_t_d;         ///< (absent: t_d not estimated)
  std::optional<double> tracking_rms;          ///< the controller's position RMS [m]
  std::optional<int> saturated_steps;          ///< physics steps with a rotor saturated
  /// What the simulated camera's effects did (absent: none was on; docs/simulation.md).
  std::optional<sim::CameraEffectsSummary> camera_effects;
  std::optional<std::string> estimator;  ///< MsckfSummary::BriefReport
  std::optional<double> runtime_s;       ///< [s]
  std::optional<BatchRecord> batch;      ///< with experiment.estimators: [msckf, batch]

  bool ok() const { return status == "ok"; }

  /// Throws Error naming `path` and the figure unless an ok run records every figure the
  /// report needs (its cost, error sum and final errors).
  void CheckFigures(const std::string& path) const;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("trial", &trial, Column("trial"));
    a->Visit("method", &method, Column("method"));
    a->Visit("landmarks", &landmarks, Column("landmarks"));
    a->Visit("study", &study);
    a->Visit("sensor_seed", &sensor_seed);
    a->Visit("initial_extrinsics", &initial_extrinsics);
    a->Visit("status", &status, Column("status"));
    a->Visit("error", &error);
    a->Visit("csv_digest", &csv_digest);
    a->Visit("acceleration_cost", &acceleration_cost, Column("acceleration_cost"));
    a->Visit("normalized_cost", &normalized_cost, Column("normalized_cost"), NotInFile());
    a->Visit("sse_p_IC", &sse_p_IC, Column("sse_p_IC"));
    a->Visit("cost_x_error", &cost_x_error, Column("cost_x_error"), NotInFile());
    a->Visit("final_err_p", &final.err_p, Column("final_err_p"));
    a->Visit("final_err_p_norm", &final.err_p_norm, Column("final_err_p_norm"));
    a->Visit("final_err_q_deg", &final.err_q_deg, Column("final_err_q_deg"));
    a->Visit("metrics", &metrics, Column("metric_"));
    a->Visit("final_sigma_p_IC", &final.sigma_p, Column("final_sigma_p"));
    a->Visit("final_sigma_q_IC", &final.sigma_q, Column("final_sigma_q", "_deg", kRadToDeg));
    a->Visit("final_err_t_d", &final.err_t_d,
             Column("final_err_t_d", "_ms", kSecondsToMilliseconds).WhenRecorded());
    a->Visit("final_sigma_t_d", &final.sigma_t_d,
             Column("final_sigma_t_d", "_ms", kSecondsToMilliseconds).WhenRecorded());
    a->Visit("predicted_sigma", &predicted_sigma, Column("predicted_"));
    a->Visit("rms_position_error", &rms_position_error);
    a->Visit("mean_nees_pose", &mean_nees_pose);
    a->Visit("mean_nees_extrinsics", &mean_nees_extrinsics);
    a->Visit("mean_nees_t_d", &mean_nees_t_d);
    a->Visit("tracking_rms", &tracking_rms);
    a->Visit("saturated_steps", &saturated_steps);
    a->Visit("camera_effects", &camera_effects);
    a->Visit("estimator", &estimator);
    a->Visit("runtime_s", &runtime_s);
    a->Visit("batch", &batch, Column("batch_"));
  }
};

/// A run status file's text: `status`'s fields, then `config:` (the method's resolved
/// configuration, YAML text) when given.
std::string RunStatusText(const RunStatus& status, const std::string& config = "");

/// Reads a run status file; throws Error naming the file and the field for one that does not
/// read (an unknown key, a wrong type, a number that is not finite). Its `config:` is not
/// read. Files before issue 29 recorded a NEES without samples as .nan: read as absent.
RunStatus ReadRunStatus(const std::string& path);

/// A method's row of methods.csv: what the statistics need to know of it.
struct MethodRow {
  std::string name;
  std::string label;  ///< with ',' written as ';'
  bool paper = false;
  std::string planner;  ///< none | mma | deterministic | stochastic
  bool marginal = false;
  std::optional<double> budget_factor;
  std::string match_method;
  std::optional<double> match_factor;
  std::string model;  ///< pose | landmarks, for a planner

  static MethodRow Of(const MethodSpec& method);

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("name", &name, Column("name"));
    a->Visit("label", &label, Column("label"));
    a->Visit("paper", &paper, Column("paper"));
    a->Visit("planner", &planner, Column("planner"));
    a->Visit("marginal", &marginal, Column("marginal"));
    a->Visit("budget_factor", &budget_factor, Column("budget_factor"));
    a->Visit("match_method", &match_method, Column("match_method"));
    a->Visit("match_factor", &match_factor, Column("match_factor"));
    a->Visit("model", &model, Column("model"));
  }
};

/// A table's text: the header of T's columns, then one row per record.
template <typename T>
std::string TableCsv(const std::vector<T>& records);

}  // namespace oat::experiment
