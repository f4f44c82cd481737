// oat metric: the observability metric of a trajectory file, and optionally its full
// information matrix and per-window contributions as JSON (docs/file_formats.md).

#include <cstdio>
#include <memory>

#include "apps/oat/commands.h"
#include "apps/oat/observability_flags.h"
#include "oat/common/constants.h"
#include "oat/common/file_io.h"
#include "oat/common/format.h"
#include "oat/common/run_record.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/objective/observability_section.h"
#include "oat/objective/trajectory_objective.h"
#include "oat/sensor/dataset.h"
#include "oat/trajectory/acceleration_cost.h"
#include "oat/trajectory/trajectory_io.h"

namespace oat::cli {
namespace {

struct MetricArgs {
  std::string input, config_path, output, method;
  ObservabilityFlags observability;
  bool predict = false;
  std::vector<double> p_IC, q_IC;
  CLI::Option *p_opt, *q_opt;
};

// A block's σ in the units a reader thinks in: mm for positions, degrees for attitudes.
struct DisplayUnit {
  double scale;
  const char* name;
};
DisplayUnit UnitOf(std::string_view block) {
  if (block == "p_WI" || block == "p_IC") return {1e3, "mm"};
  if (block == "q_WI" || block == "q_IC") return {kRadToDeg, "deg"};
  if (block == "v_W") return {1e3, "mm/s"};
  if (block == "b_g") return {kRadToDeg, "deg/s"};
  if (block == "t_d") return {1e3, "ms"};
  return {1.0, "m/s^2"};  // b_a
}

std::string Number(double x) {
  if (!std::isfinite(x)) return "null";  // JSON has no nan or inf
  return FormatShortest(x);
}

std::string Matrix(const Eigen::MatrixXd& M) {
  std::string out = "[";
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    out += r ? ",\n    [" : "\n    [";
    for (Eigen::Index c = 0; c < M.cols(); ++c) out += (c ? ", " : "") + Number(M(r, c));
    out += "]";
  }
  return out + "]";
}

std::string ReportJson(const InformationReport& report, const ObservabilityOptions& options,
                       const Eigen::VectorXd* predicted) {
  std::string out = "{\n";
  out += "  \"method\": \"" + std::string(InformationMethodName(options.method)) + "\",\n";
  out += "  \"model\": \"" + std::string(EnumName(options.model)) + "\",\n";
  if (predicted != nullptr) {
    out += "  \"predicted_std\": [";  // SI: m, rad, m/s, rad/s, m/s²
    for (Eigen::Index i = 0; i < predicted->size(); ++i) {
      out += (i ? ", " : "") + Number((*predicted)(i));
    }
    out += "],\n";
  }
  out += "  \"metric_kind\": \"" + std::string(MetricKindName(options.metric.kind)) + "\",\n";
  out += std::string("  \"marginal\": ") + (options.metric.marginal ? "true" : "false") + ",\n";
  out += "  \"metric\": " + Number(report.metric) + ",\n";
  if (report.scale.size() > 0) {  // the metric's D (absent when unit, as before issue 32)
    out += "  \"metric_scale\": [";
    for (Eigen::Index i = 0; i < report.scale.size(); ++i) {
      out += (i ? ", " : "") + Number(report.scale(i));
    }
    out += "],\n";
  }
  out += "  \"state_blocks\": [\"p_WI\", \"q_WI\", \"v_W\", \"b_g\", \"b_a\", \"p_IC\", \"q_IC\"";
  out += options.HasTimeOffset() ? ", \"t_d\"],\n" : "],\n";
  out += "  \"selection\": [";
  for (size_t i = 0; i < report.selection.size(); ++i) {
    out += (i ? ", " : "") + std::to_string(report.selection[i]);
  }
  out += "],\n  \"window_starts\": [";
  for (size_t i = 0; i < report.window_starts.size(); ++i) {
    out += (i ? ", " : "") + Number(report.window_starts[i]);
  }
  out += "],\n  \"information\": " + Matrix(report.information) + ",\n";
  out += "  \"per_window\": [";
  for (size_t i = 0; i < report.per_window.size(); ++i) {
    out += (i ? ",\n  " : "\n  ") + Matrix(report.per_window[i]);
  }
  out += "]\n}\n";
  return out;
}

void RunMetric(MetricArgs args, const Context& context) {
  PrepareOutputs({{"trajectory", args.input},
                  {"--config", args.config_path},
                  {"--rig", args.observability.rig}},
                 {{"-o", &args.output, false, true, true}});
  ObservabilityOptions options;
  sensor::Calibration rig;
  sensor::PriorStdDevs prior;
  if (!args.config_path.empty()) {
    const YAML::Node root = yaml::ParseFile(args.config_path);
    const std::string where = args.config_path + ":";
    yaml::CheckKeys(root, where, {"observability", "rig", "prior", "nominal_extrinsics"});
    ReadObservabilitySections(root, where, &options, &rig, &prior);
  }
  if (!args.method.empty()) options.method = ParseInformationMethod(args.method, "--method");
  args.observability.Apply(&options);
  if (args.predict) {
    options = PredictionOptions(options);
    if (args.observability.selection.empty()) {
      options.selection = {"p_IC", "q_IC"};
      if (options.HasTimeOffset()) options.selection.push_back("t_d");
    }
  }
  args.observability.ReadRig(&rig);
  if (args.p_opt->count() > 0)
    rig.T_IC_initial.p = Eigen::Vector3d(args.p_IC[0], args.p_IC[1], args.p_IC[2]);
  if (args.q_opt->count() > 0) {
    // The rule of every section (sensor::CheckUnitQuaternion): unit norm within 1e-6.
    rig.T_IC_initial.q = Eigen::Quaterniond(args.q_IC[3], args.q_IC[0], args.q_IC[1], args.q_IC[2]);
    sensor::CheckUnitQuaternion("--q-ic", rig.T_IC_initial.q);
  }

  const FlatTrajectory<double> trajectory = ReadTrajectoryFile(args.input);
  const ObservabilityObjective objective(options, rig, prior, trajectory);
  const InformationReport report = objective.Report(trajectory.control_points());
  // The acceleration cost a planner's --accel-budget bounds, so that "random's own cost" can
  // be read here (or given as oat optimize --accel-budget-factor 1).
  std::printf("J_knot %.6g m^2/s^4 (the knot acceleration cost --accel-budget bounds)\n",
              KnotAccelerationCost(trajectory));
  std::printf("%s %s%s of [", std::string(InformationMethodName(options.method)).c_str(),
              std::string(MetricKindName(options.metric.kind)).c_str(),
              options.metric.marginal ? " (marginal)" : "");
  for (size_t i = 0; i < options.selection.size(); ++i) {
    std::printf("%s%s", i ? ", " : "", options.selection[i].c_str());
  }
  std::printf("] over %d windows: %.10g\n", objective.num_windows(), report.metric);
  Eigen::VectorXd predicted;
  if (args.predict) {
    predicted = PredictedStdDevs(report);
    std::printf("predicted posterior sigma after %.6g s (%s model", trajectory.duration(),
                std::string(EnumName(options.model)).c_str());
    if (options.model == ObservationModel::kLandmarks) {
      std::printf(", %d landmarks per frame", options.landmarks.per_frame);
    }
    std::printf("):\n");
    int i = 0;
    for (const std::string& name : options.selection) {
      const DisplayUnit unit = UnitOf(name);
      std::printf("  %-5s", name.c_str());
      if (name == "t_d") {  // a scalar
        std::printf("  %.4g %s", unit.scale * predicted(i++), unit.name);
      } else {
        for (const char* axis : {"x", "y", "z"}) {
          std::printf("  %s %.4g %s", axis, unit.scale * predicted(i++), unit.name);
        }
      }
      std::printf("\n");
    }
  }
  if (!args.output.empty()) {
    YAML::Node resolved;
    resolved["input"] = args.input;
    resolved["observability"] = WriteYaml(options);
    resolved["rig"] = WriteYaml(rig);
    resolved["prior"] = WriteYaml(prior);
    WriteResultWithRecord(args.output,
                          ReportJson(report, options, args.predict ? &predicted : nullptr),
                          context.command_line, resolved);
    std::printf("wrote %s\n", args.output.c_str());
  }
}

}  // namespace

void AddMetricCommand(CLI::App& app, const Context& context) {
  auto args = std::make_shared<MetricArgs>();
  CLI::App* metric = app.add_subcommand(
      "metric", "Observability metric of a trajectory (E2LOG or interval information filter)");
  metric->add_option("trajectory", args->input, "Trajectory file (YAML)")->required();
  metric
      ->add_option("--config", args->config_path,
                   "YAML with observability:, rig: and prior: sections (flags override)")
      ->check(CLI::ExistingFile);
  metric->add_option("--method", args->method, "deterministic (default) or stochastic");
  args->observability.Add(metric);
  metric->add_flag("--predict", args->predict,
                   "Print the predicted posterior sigma of each selected state (mm, deg, ms): the "
                   "stochastic information with noise weighting; default selection p_IC q_IC "
                   "(and t_d with --time-offset)");
  args->p_opt =
      metric->add_option("--p-ic", args->p_IC, "Nominal p_IC (x y z) [m]; default the rig's")
          ->expected(3);
  args->q_opt =
      metric->add_option("--q-ic", args->q_IC, "Nominal q_IC (x y z w); default the rig's")
          ->expected(4);
  metric->add_option("-o,--output", args->output,
                     "Write the information matrix and per-window contributions (JSON)");
  metric->callback([args, &context] { RunMetric(*args, context); });
}

}  // namespace oat::cli
