#include "oat/experiment/records.h"

#include <cmath>
#include <limits>

#include "oat/common/column_archive.h"
#include "oat/common/error.h"
#include "oat/common/limits.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/experiment/metrics.h"
#include "oat/experiment/protocol.h"

namespace oat::experiment {

std::optional<double> Finite(double value) {
  return std::isfinite(value) ? std::optional<double>(value) : std::nullopt;
}

std::optional<Eigen::Vector3d> Finite(const Eigen::Vector3d& value) {
  return value.allFinite() ? std::optional<Eigen::Vector3d>(value) : std::nullopt;
}

FinalExtrinsics FinalExtrinsics::Of(const estimation::EvaluationSummary& s,
                                    const estimation::EstimateSample& last,
                                    bool calibrated_time_offset) {
  FinalExtrinsics f;
  f.err_p = s.final_p_IC_error;
  f.err_p_norm = s.final_p_IC_error_norm;
  f.err_q_deg = s.final_q_IC_error * kRadToDeg;
  const auto& P = last.covariance;
  if (P.allFinite()) {
    f.sigma_p = Eigen::Vector3d(P.block<3, 3>(15, 15).diagonal().cwiseMax(0.0).cwiseSqrt());
    f.sigma_q = Eigen::Vector3d(P.block<3, 3>(18, 18).diagonal().cwiseMax(0.0).cwiseSqrt());
  }
  if (calibrated_time_offset) {
    f.err_t_d = Finite(s.final_t_d_error);
    const double var_td = P(estimation::kOffsetTimeOffset, estimation::kOffsetTimeOffset);
    if (std::isfinite(var_td)) f.sigma_t_d = std::sqrt(std::max(var_td, 0.0));
  }
  return f;
}

const std::vector<std::string>& MetricValues::Names() {
  const std::vector<std::string>& names = TrajectoryMetricNames();
  if (static_cast<int>(names.size()) != kCount) {
    throw Error("MetricValues: " + std::to_string(names.size()) + " metric names, not " +
                std::to_string(kCount));
  }
  return names;
}

std::vector<double> MetricValues::ToVector() const {
  std::vector<double> out;
  for (const std::optional<double>& v : values) {
    out.push_back(v ? *v : std::numeric_limits<double>::quiet_NaN());
  }
  return out;
}

MetricValues MetricValues::FromVector(const std::vector<double>& values) {
  MetricValues m;
  for (size_t i = 0; i < values.size() && i < m.values.size(); ++i) m.values[i] = Finite(values[i]);
  return m;
}

void RunStatus::CheckFigures(const std::string& path) const {
  if (!ok()) return;
  const auto require = [&](bool present, const char* field) {
    if (!present) throw Error(path + ": " + field + ": missing (the run is recorded ok)");
  };
  require(acceleration_cost.has_value(), "acceleration_cost");
  require(sse_p_IC.has_value(), "sse_p_IC");
  require(final.err_p.has_value(), "final_err_p");
  require(final.err_p_norm.has_value(), "final_err_p_norm");
  require(final.err_q_deg.has_value(), "final_err_q_deg");
  if (batch && batch->status != "failed") {
    require(batch->final.err_p_norm.has_value(), "batch.final_err_p_norm");
    require(batch->final.err_q_deg.has_value(), "batch.final_err_q_deg");
  }
}

std::string RunStatusText(const RunStatus& status, const std::string& config) {
  YAML::Node node = WriteYaml(status);
  // A fresh node per run: yaml-cpp nodes share memory on assignment and are not thread-safe.
  if (!config.empty()) node["config"] = YAML::Load(config);
  return yaml::Emit(node);
}

RunStatus ReadRunStatus(const std::string& path) {
  const YAML::Node file = yaml::ParseFile(path, limits::kMaxRunRecordBytes);
  if (!file.IsMap()) throw Error(path + ": expected a map of keys (a run's status)");
  // The record's own fields: every key but config:, and no NEES of .nan (written as such
  // before issue 29, when no sample had one; now left out).
  YAML::Node fields(YAML::NodeType::Map);
  for (const auto& entry : file) {
    const std::string key = entry.first.as<std::string>();
    if (key == "config") continue;
    if ((key == "mean_nees_pose" || key == "mean_nees_extrinsics") && entry.second.IsScalar()) {
      const std::string& text = entry.second.Scalar();
      if (text == ".nan" || text == "nan") continue;
    }
    fields[key] = entry.second;
  }
  RunStatus status;
  ReadYaml(fields, path, &status);
  return status;
}

MethodRow MethodRow::Of(const MethodSpec& m) {
  MethodRow row;
  row.name = m.name;
  row.label = m.label;
  for (char& c : row.label) {
    if (c == ',') c = ';';
  }
  row.paper = m.paper;
  row.planner = m.plan ? std::string(PlannerMethodName(m.planner.method)) : "none";
  row.marginal = m.plan && m.planner.observability.metric.marginal;
  if (m.budget_factor > 0.0) row.budget_factor = m.budget_factor;
  if (m.match) {
    row.match_method = m.match->method;
    if (m.match->factor > 0.0) row.match_factor = m.match->factor;
  }
  if (m.plan) row.model = std::string(EnumName(m.planner.observability.model));
  return row;
}

template <typename T>
std::string TableCsv(const std::vector<T>& records) {
  const auto join = [](const std::vector<std::string>& cells) {
    std::string line;
    for (size_t i = 0; i < cells.size(); ++i) {
      if (i > 0) line += ',';
      line += cells[i];
    }
    return line + "\n";
  };
  // A WhenRecorded column that no record sets is left out (column_archive.h).
  const std::vector<std::string> names = ColumnNames<T>();
  const std::vector<bool> when_recorded = ColumnsWhenRecorded<T>();
  std::vector<std::vector<std::string>> rows;
  rows.reserve(records.size());
  for (const T& record : records) rows.push_back(ColumnCells(record));
  std::vector<bool> keep(names.size(), true);
  for (size_t c = 0; c < names.size(); ++c) {
    if (!when_recorded[c]) continue;
    keep[c] = false;
    for (const std::vector<std::string>& row : rows) keep[c] = keep[c] || !row[c].empty();
  }
  const auto kept = [&keep](const std::vector<std::string>& cells) {
    std::vector<std::string> out;
    for (size_t c = 0; c < cells.size(); ++c) {
      if (keep[c]) out.push_back(cells[c]);
    }
    return out;
  };
  std::string text = join(kept(names));
  for (const std::vector<std::string>& row : rows) text += join(kept(row));
  return text;
}

template std::string TableCsv(const std::vector<RunStatus>&);
template std::string TableCsv(const std::vector<MethodRow>&);

}  // namespace oat::experiment
