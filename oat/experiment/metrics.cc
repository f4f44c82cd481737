#include "oat/experiment/metrics.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include "oat/common/error.h"

namespace oat::experiment {

const std::vector<std::string>& TrajectoryMetricNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const char* information : {"e2log", "stochastic"}) {
      for (const char* block : {"subblock", "marginal"}) {
        for (const char* kind : {"trace", "min_eig", "log_det"}) {
          out.push_back(std::string(information) + "_" + block + "_" + kind);
        }
      }
    }
    return out;
  }();
  return names;
}

PredictedSigma PredictedExtrinsicStdDevs(const ObservabilityOptions& base,
                                         const FlatTrajectory<double>& trajectory,
                                         const sensor::Calibration& rig,
                                         const sensor::PriorStdDevs& prior, int landmarks,
                                         double min_depth, double max_depth, bool time_offset) {
  ObservabilityOptions options = PredictionOptions(base);
  options.model = ObservationModel::kLandmarks;
  options.landmarks.per_frame = landmarks;
  options.landmarks.min_depth = min_depth;
  options.landmarks.max_depth = max_depth;
  options.selection = {"p_IC", "q_IC"};
  // Absent, not false, without t_d: the configuration the prediction had before issue 32.
  options.time_offset = time_offset ? std::optional<bool>(true) : std::nullopt;
  if (time_offset) options.selection.push_back("t_d");
  const ObservabilityObjective objective(options, rig, prior, trajectory);
  const Eigen::VectorXd sigma = PredictedStdDevs(objective.Report(trajectory.control_points()));
  PredictedSigma predicted;
  predicted.p_IC = Eigen::Vector3d(sigma.head<3>());
  predicted.q_IC = Eigen::Vector3d(sigma.segment<3>(3));
  if (time_offset) predicted.t_d = sigma(6);
  return predicted;
}

std::vector<double> TrajectoryMetrics(const ObservabilityOptions& base,
                                      const FlatTrajectory<double>& trajectory,
                                      const sensor::Calibration& rig,
                                      const sensor::PriorStdDevs& prior, std::string* first_error) {
  std::vector<double> values;
  const auto note = [&](const std::string& what, const Error& e) {
    if (first_error != nullptr && first_error->empty()) *first_error = what + ": " + e.what();
  };
  for (const InformationMethod method :
       {InformationMethod::kDeterministic, InformationMethod::kStochastic}) {
    ObservabilityOptions options = base;
    options.method = method;
    // One information matrix per method; the six metrics are scalars of it.
    std::optional<InformationReport> report;
    try {
      report = ObservabilityObjective(options, rig, prior, trajectory)
                   .Report(trajectory.control_points());
    } catch (const Error& e) {
      note(std::string(InformationMethodName(method)), e);
    }
    for (const bool marginal : {false, true}) {
      for (const MetricKind kind : {MetricKind::kTrace, MetricKind::kMinEig, MetricKind::kLogDet}) {
        MetricOptions metric = base.metric;
        metric.marginal = marginal;
        metric.kind = kind;
        double value = std::numeric_limits<double>::quiet_NaN();
        if (report) {
          try {
            value =
                EvaluateScaledMetric(report->information, report->selection, metric, report->scale);
          } catch (const Error& e) {
            note(std::string(InformationMethodName(method)) + " " +
                     std::string(MetricKindName(kind)) + (marginal ? " (marginal)" : ""),
                 e);
          }
        }
        values.push_back(value);
      }
    }
  }
  return values;
}

double SumSquaredError(const std::vector<Eigen::Vector3d>& errors) {
  double sum = 0.0;
  for (const Eigen::Vector3d& e : errors) sum += e.squaredNorm();
  return sum;
}

void NormalizeCosts(std::vector<RunStatus>* rows) {
  // One cost per (trial, method): every level flies the same trajectory.
  std::map<std::string, std::map<int, double>> costs;
  for (const RunStatus& r : *rows) {
    if (r.ok()) costs[r.method][r.trial] = r.acceleration_cost.value();
  }
  double reference = 0.0;
  for (const auto& [method, by_trial] : costs) {
    double sum = 0.0;
    for (const auto& [trial, cost] : by_trial) sum += cost;
    reference = std::max(reference, sum / static_cast<double>(by_trial.size()));
  }
  for (RunStatus& r : *rows) {
    if (!r.ok()) continue;
    r.normalized_cost = reference > 0.0 ? r.acceleration_cost.value() / reference : 0.0;
    r.cost_x_error = *r.normalized_cost * r.sse_p_IC.value();
  }
}

std::vector<TableRow> BuildTable(const std::vector<RunStatus>& rows,
                                 const std::vector<std::pair<std::string, std::string>>& methods,
                                 const std::vector<int>& levels) {
  std::vector<TableRow> table;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& [name, label] : methods) {
    TableRow row;
    row.method = name;
    row.label = label;
    std::map<int, double> cost_by_trial;
    for (const RunStatus& r : rows) {
      if (r.ok() && r.method == name) cost_by_trial[r.trial] = r.normalized_cost.value();
    }
    double cost_sum = 0.0;
    for (const auto& [trial, cost] : cost_by_trial) cost_sum += cost;
    row.normalized_cost =
        cost_by_trial.empty() ? nan : cost_sum / static_cast<double>(cost_by_trial.size());
    for (const int level : levels) {
      double sum = 0.0;
      int count = 0;
      for (const RunStatus& r : rows) {
        if (r.ok() && r.method == name && r.landmarks == level) {
          sum += r.sse_p_IC.value();
          ++count;
        }
      }
      const double sse = count > 0 ? sum / count : nan;
      row.sse.push_back(sse);
      row.cost_x_error.push_back(row.normalized_cost * sse);
      row.trials.push_back(count);
    }
    table.push_back(row);
  }
  return table;
}

namespace {

std::string Format(double value, bool bold) {
  if (!std::isfinite(value)) return "–";
  char buffer[64];
  // Three significant figures, as small as the numbers get.
  std::snprintf(buffer, sizeof(buffer), std::abs(value) >= 0.01 || value == 0.0 ? "%.3f" : "%.3g",
                value);
  return bold ? "**" + std::string(buffer) + "**" : std::string(buffer);
}

double ColumnMin(const std::vector<TableRow>& table,
                 const std::function<double(const TableRow&)>& get) {
  double best = std::numeric_limits<double>::infinity();
  for (const TableRow& r : table) {
    const double v = get(r);
    if (std::isfinite(v)) best = std::min(best, v);
  }
  return best;
}

}  // namespace

std::string TableMarkdown(const std::vector<TableRow>& table, const std::vector<int>& levels) {
  std::string out = "| method | norm. cost |";
  for (const int level : levels) out += " SSE [m²], " + std::to_string(level) + " lm |";
  for (const int level : levels) out += " cost × error, " + std::to_string(level) + " lm |";
  out += "\n|---|---|";
  for (size_t i = 0; i < 2 * levels.size(); ++i) out += "---|";
  out += "\n";
  const double best_cost = ColumnMin(table, [](const TableRow& r) { return r.normalized_cost; });
  std::vector<double> best_sse, best_product;
  for (size_t j = 0; j < levels.size(); ++j) {
    best_sse.push_back(ColumnMin(table, [j](const TableRow& r) { return r.sse[j]; }));
    best_product.push_back(ColumnMin(table, [j](const TableRow& r) { return r.cost_x_error[j]; }));
  }
  for (const TableRow& r : table) {
    out +=
        "| " + r.label + " | " + Format(r.normalized_cost, r.normalized_cost == best_cost) + " |";
    // Appended piece by piece: `" " + std::string` trips GCC 12's false -Warray-bounds.
    const auto append_cell = [&out](const std::string& cell) {
      out += ' ';
      out += cell;
      out += " |";
    };
    for (size_t j = 0; j < levels.size(); ++j)
      append_cell(Format(r.sse[j], r.sse[j] == best_sse[j]));
    for (size_t j = 0; j < levels.size(); ++j) {
      append_cell(Format(r.cost_x_error[j], r.cost_x_error[j] == best_product[j]));
    }
    out += "\n";
  }
  return out;
}

}  // namespace oat::experiment
