#include "oat/experiment/records.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "oat/common/column_archive.h"
#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/experiment/runner.h"

namespace oat::experiment {
namespace {

namespace fs = std::filesystem;

// summary.csv's header before issue 29, when its columns were listed by hand in three
// places (runner.cc, metrics.cc, report.cc): the record's field list must give it exactly.
constexpr const char* kSummaryHeaderBefore29 =
    "trial,method,landmarks,status,acceleration_cost,normalized_cost,sse_p_IC,cost_x_error,"
    "final_err_px,final_err_py,final_err_pz,final_err_p_norm,final_err_q_deg,"
    "metric_e2log_subblock_trace,metric_e2log_subblock_min_eig,metric_e2log_subblock_log_det,"
    "metric_e2log_marginal_trace,metric_e2log_marginal_min_eig,metric_e2log_marginal_log_det,"
    "metric_stochastic_subblock_trace,metric_stochastic_subblock_min_eig,"
    "metric_stochastic_subblock_log_det,metric_stochastic_marginal_trace,"
    "metric_stochastic_marginal_min_eig,metric_stochastic_marginal_log_det,"
    "final_sigma_px,final_sigma_py,final_sigma_pz,final_sigma_qx_deg,final_sigma_qy_deg,"
    "final_sigma_qz_deg,predicted_sigma_px,predicted_sigma_py,predicted_sigma_pz,"
    "predicted_sigma_qx_deg,predicted_sigma_qy_deg,predicted_sigma_qz_deg,batch_status,"
    "batch_final_err_p_norm,batch_final_err_q_deg,batch_final_sigma_px,batch_final_sigma_py,"
    "batch_final_sigma_pz";

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) out += (i > 0 ? "," : "") + names[i];
  return out;
}

RunStatus OkRun() {
  RunStatus r;
  r.trial = 3;
  r.method = "stochastic";
  r.landmarks = 40;
  r.study = "0123456789abcdef";
  r.sensor_seed = 42;
  r.initial_extrinsics = sensor::RigidTransform{};
  r.status = "ok";
  r.csv_digest = "fedcba9876543210";
  r.acceleration_cost = 12.5;
  r.sse_p_IC = 0.25;
  r.final.err_p = Eigen::Vector3d(1e-3, -2e-3, 3e-3);
  r.final.err_p_norm = r.final.err_p->norm();
  r.final.err_q_deg = 0.5;
  r.final.sigma_p = Eigen::Vector3d(1e-3, 2e-3, 3e-3);
  r.final.sigma_q = Eigen::Vector3d(0.01, 0.02, 0.03);  // [rad]
  std::vector<double> metrics(12);
  for (int i = 0; i < 12; ++i) metrics[static_cast<size_t>(i)] = i + 0.5;
  r.metrics = MetricValues::FromVector(metrics);
  r.predicted_sigma.emplace().p_IC = Eigen::Vector3d(4e-3, 5e-3, 6e-3);
  r.predicted_sigma->q_IC = Eigen::Vector3d(0.04, 0.05, 0.06);
  r.mean_nees_pose = 5.5;
  r.estimator = "msckf: 30 updates";
  return r;
}

TEST(Records, SummaryColumnsAreTheFieldListsAndKeepTheirNamesAndOrder) {
  // Every column the library may write: issue 29's, and the time offset's (issue 32), which
  // a table has only where some run recorded them.
  std::string all = kSummaryHeaderBefore29;
  all.insert(all.find(",predicted_sigma_px"), ",final_err_t_d_ms,final_sigma_t_d_ms");
  all.insert(all.find(",batch_status"), ",predicted_sigma_t_d_ms");
  all += ",batch_final_err_t_d_ms,batch_final_sigma_t_d_ms";
  EXPECT_EQ(Join(SummaryCsvColumns()), all);
  EXPECT_EQ(Join(MethodsCsvColumns()),
            "name,label,paper,planner,marginal,budget_factor,match_method,match_factor,model");
}

TEST(Records, CellsConvertUnitsAndLeaveWhatIsNotRecordedEmpty) {
  RunStatus r = OkRun();
  r.normalized_cost = 0.5;
  r.cost_x_error = 0.125;
  const std::vector<std::string> names = SummaryCsvColumns();
  const std::vector<std::string> cells = ColumnCells(r);
  ASSERT_EQ(cells.size(), names.size());
  const auto cell = [&](const std::string& name) {
    for (size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return cells[i];
    }
    ADD_FAILURE() << "no column " << name;
    return std::string();
  };
  EXPECT_EQ(cell("trial"), "3");
  EXPECT_EQ(cell("status"), "ok");
  EXPECT_EQ(cell("normalized_cost"), "0.5");
  EXPECT_EQ(cell("final_err_py"), "-0.002");
  EXPECT_EQ(cell("metric_e2log_subblock_trace"), "0.5");
  EXPECT_EQ(cell("metric_stochastic_marginal_log_det"), "11.5");
  // σ of θ_IC: radians in the file, degrees in the table (the same product as before).
  EXPECT_EQ(cell("final_sigma_qy_deg"), FormatShortest(kRadToDeg * 0.02));
  EXPECT_EQ(cell("predicted_sigma_qz_deg"), FormatShortest(kRadToDeg * 0.06));
  // No batch run: its columns are there, empty.
  EXPECT_EQ(cell("batch_status"), "");
  EXPECT_EQ(cell("batch_final_sigma_pz"), "");
  // A non-finite figure is not recorded: an empty cell.
  r.metrics->values[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ColumnCells(r)[13], "");
  // A failed run: trial, method, landmarks and status, every other cell empty.
  RunStatus failed;
  failed.trial = 1;
  failed.method = "random";
  failed.landmarks = 4;
  failed.error = "diverged";
  std::string row;
  for (const std::string& c : ColumnCells(failed)) row += c + ",";
  EXPECT_EQ(row, "1,random,4,failed," + std::string(names.size() - 4, ','));
}

TEST(Records, ARunStatusFileReadsBackToTheSameRecord) {
  const fs::path dir = fs::temp_directory_path() / "oat_records_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  RunStatus r = OkRun();
  r.batch.emplace();
  r.batch->status = "ok";
  r.batch->covariance = estimation::BatchCovariance::kRankDeficient;
  r.batch->final.err_p_norm = 2e-3;
  r.batch->final.err_q_deg = 0.1;
  r.normalized_cost = 0.5;  // the table's, not the file's
  const std::string path = (dir / "run.yaml").string();
  const std::string text = RunStatusText(r, "method: {name: stochastic}\n");
  WriteFileAtomically(path, text);
  EXPECT_EQ(text.find("normalized_cost"), std::string::npos) << text;
  EXPECT_NE(text.find("config:"), std::string::npos);
  const RunStatus back = ReadRunStatus(path);
  EXPECT_FALSE(back.normalized_cost.has_value());
  r.normalized_cost.reset();
  EXPECT_EQ(RunStatusText(back), RunStatusText(r));
  EXPECT_EQ(back.batch->covariance, estimation::BatchCovariance::kRankDeficient);
  back.CheckFigures(path);

  // An unknown key, a wrong type and a NaN figure name the file and the field.
  YAML::Node node = yaml::ParseFile(path);
  node["sse_p_IC"] = ".nan";
  WriteFileAtomically(path, yaml::Emit(node));
  EXPECT_THROW(
      {
        try {
          ReadRunStatus(path);
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("sse_p_IC"), std::string::npos) << e.what();
          throw;
        }
      },
      Error);
  node = yaml::ParseFile(path);
  node.remove("sse_p_IC");
  node["unknown_figure"] = 1;
  WriteFileAtomically(path, yaml::Emit(node));
  EXPECT_THROW(ReadRunStatus(path), Error);
  // An ok run without its figures is not finished.
  node.remove("unknown_figure");
  WriteFileAtomically(path, yaml::Emit(node));
  EXPECT_THROW(ReadRunStatus(path).CheckFigures(path), Error);
  // A NEES of .nan, as files before issue 29 wrote one without samples, reads as absent.
  node["sse_p_IC"] = 0.25;
  node["mean_nees_extrinsics"] = ".nan";
  WriteFileAtomically(path, yaml::Emit(node));
  EXPECT_FALSE(ReadRunStatus(path).mean_nees_extrinsics.has_value());
  fs::remove_all(dir);
}

// What a later issue does to add a per-run quantity: one field, with its Column, in the
// record's list. The file, its reader and the table's columns follow with no other edit;
// Python reads the names from oat.summary_columns().
struct RunStatusWithANewFigure : RunStatus {
  std::optional<double> final_err_scale;

  template <typename Archive>
  void Serialize(Archive* a) {
    RunStatus::Serialize(a);
    a->Visit("final_err_scale", &final_err_scale, Column("final_err_scale"));
  }
};

TEST(Records, ANewQuantityIsOneFieldInTheList) {
  RunStatusWithANewFigure r;
  static_cast<RunStatus&>(r) = OkRun();
  r.final_err_scale = 0.75;
  const std::vector<std::string> names = ColumnNames(r);
  ASSERT_EQ(names.size(), SummaryCsvColumns().size() + 1);
  EXPECT_EQ(names.back(), "final_err_scale");
  EXPECT_EQ(ColumnCells(r).back(), "0.75");
  const YAML::Node file = WriteYaml(r);
  EXPECT_EQ(file["final_err_scale"].Scalar(), "0.75");
  RunStatusWithANewFigure back;
  ReadYaml(file, "run.yaml", &back);
  EXPECT_EQ(back.final_err_scale, 0.75);
  EXPECT_EQ(ColumnCells(back), ColumnCells(r));
}

// Issue 32: the time offset's columns are in summary.csv only where a run recorded them, so
// a study that does not calibrate t_d (configs/paper.yaml) writes the table it wrote before;
// its figures are in milliseconds, in the file in seconds.
TEST(Records, TheTimeOffsetsColumnsAreInTheTableOnlyWhereARunRecordedThem) {
  std::vector<RunStatus> rows = {OkRun(), OkRun()};
  std::string csv = TableCsv(rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), kSummaryHeaderBefore29);
  rows[1].final.err_t_d = -2.5e-4;
  rows[1].final.sigma_t_d = 1e-4;
  csv = TableCsv(rows);
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_NE(header.find(",final_sigma_qz_deg,final_err_t_d_ms,final_sigma_t_d_ms,predicted_"),
            std::string::npos)
      << header;
  EXPECT_EQ(header.find("batch_final_err_t_d_ms"), std::string::npos) << header;
  EXPECT_EQ(header.find("predicted_sigma_t_d_ms"), std::string::npos) << header;
  // Row 1 has the cells empty, row 2 the figures in ms; each row as long as the header.
  std::vector<std::string> lines;
  for (size_t start = 0; start < csv.size();) {
    const size_t end = csv.find('\n', start);
    lines.push_back(csv.substr(start, end - start));
    start = end + 1;
  }
  ASSERT_EQ(lines.size(), 3u);
  const auto commas = [](const std::string& s) { return std::count(s.begin(), s.end(), ','); };
  EXPECT_EQ(commas(lines[1]), commas(header));
  EXPECT_EQ(commas(lines[2]), commas(header));
  EXPECT_NE(lines[2].find(",-0.25,0.1,"), std::string::npos) << lines[2];
  const YAML::Node file = WriteYaml(rows[1]);
  EXPECT_EQ(file["final_err_t_d"].as<double>(), -2.5e-4);
  RunStatus back;
  ReadYaml(file, "run.yaml", &back);
  EXPECT_EQ(back.final.sigma_t_d, 1e-4);

  // The prediction's σ(t_d), where it was predicted: after the predicted T_IC σ, in ms.
  rows[0].predicted_sigma->t_d = 2.5e-3;
  csv = TableCsv(rows);
  const std::string with_prediction = csv.substr(0, csv.find('\n'));
  EXPECT_NE(with_prediction.find(",predicted_sigma_qz_deg,predicted_sigma_t_d_ms,batch_status"),
            std::string::npos)
      << with_prediction;
  EXPECT_NE(csv.find(",2.5,"), std::string::npos) << csv;
  EXPECT_EQ(WriteYaml(rows[0])["predicted_sigma"]["t_d"].as<double>(), 2.5e-3);
}

TEST(Records, MethodRowsAreWhatTheStatisticsReadOfAMethod) {
  const std::vector<MethodSpec> methods = DefaultMethods();
  std::vector<MethodRow> rows;
  for (const MethodSpec& m : methods) rows.push_back(MethodRow::Of(m));
  const std::string csv = TableCsv(rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "name,label,paper,planner,marginal,budget_factor,match_method,match_factor,model");
  EXPECT_NE(csv.find("\nrandom,Random,1,none,0,,,,\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\nstochastic_marginal,"), std::string::npos) << csv;
  MethodSpec matched;
  matched.name = "random_matched";
  matched.label = "Random, matched";
  matched.plan = false;
  matched.match.emplace().factor = 1.5;
  const std::vector<std::string> cells = ColumnCells(MethodRow::Of(matched));
  EXPECT_EQ(cells[1], "Random; matched");
  EXPECT_EQ(cells[7], "1.5");
}

}  // namespace
}  // namespace oat::experiment
