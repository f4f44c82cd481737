// oat estimate: run the MSCKF (stereo datasets) or the pose EKF (pose datasets) over a
// sensor dataset, or the batch estimator (stereo datasets, --estimator batch), and write the
// estimates; oat evaluate: their errors against the dataset's ground truth, and the
// estimator's consistency (NEES).

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "apps/oat/commands.h"
#include "apps/oat/progress.h"
#include "oat/common/constants.h"
#include "oat/common/run_record.h"
#include "oat/common/yaml.h"
#include "oat/estimation/estimate_io.h"
#include "oat/estimation/estimator.h"
#include "oat/estimation/evaluation.h"
#include "oat/sensor/dataset.h"
#include "oat/sensor/kalibr.h"

namespace oat::cli {
namespace {

struct EstimateArgs {
  std::string dataset, output, config_path, rig, calibrated, kalibr;
  bool kalibr_given = false;
  std::string estimator = "filter";
  bool fixed_extrinsics = false;
  bool time_offset = false;
};

struct EvaluateArgs {
  std::string dataset, estimates, output;
};

void RunEstimate(EstimateArgs args, const Context& context) {
  KalibrPaths kalibr;
  std::vector<Output> outputs{{"-o", &args.output, false, true},
                              {"--calibrated", &args.calibrated, false, true, true}};
  if (args.kalibr_given) {
    kalibr = KalibrPathsOf(args.kalibr, "--kalibr");
    if (args.calibrated.empty()) throw Error("--kalibr PREFIX needs --calibrated FILE");
    outputs.push_back({"--kalibr (camchain)", &kalibr.camchain, false, true});
    outputs.push_back({"--kalibr (imu)", &kalibr.imu});
  }
  PrepareOutputs(
      {{"dataset", args.dataset, true}, {"--config", args.config_path}, {"--rig", args.rig}},
      outputs);
  estimation::EstimatorOptions options;
  if (!args.config_path.empty()) {
    const YAML::Node root = yaml::ParseFile(args.config_path);
    const std::string where = args.config_path + ":";
    yaml::CheckKeys(root, where, {"estimator"});
    if (root["estimator"]) {
      options =
          estimation::ReadEstimatorOptions(root["estimator"], yaml::Field(where, "estimator"));
    }
  }
  options.estimator = ParseEnum<estimation::EstimatorKind>(args.estimator, "--estimator");
  if (args.fixed_extrinsics) {
    options.msckf.calibrate_extrinsics = false;
    options.pose_ekf.calibrate_extrinsics = false;
    options.batch.calibrate_extrinsics = false;
  }
  if (args.time_offset) {
    options.msckf.calibrate_time_offset = true;
    options.batch.calibrate_time_offset = true;
  }
  sensor::Dataset dataset = sensor::ReadDataset(args.dataset);
  if (!args.rig.empty()) {
    // The estimator's rig (noise figures, intrinsics, the guess of T_IC and its prior) from
    // the file; the dataset's own measurements, and its ground truth for oat evaluate, stay.
    sensor::ReplaceRig(&dataset, sensor::ReadRigFile(args.rig), args.rig);
  }
  // The batch solve can take tens of seconds: its iterations as a progress line.
  ProgressClock clock;
  options.batch.progress = [&clock](int iteration, double cost) {
    if (!clock.Due()) return;
    char line[120];
    std::snprintf(line, sizeof(line), "batch: iteration %d, cost %.6g, %s", iteration, cost,
                  Clock(clock.elapsed()).c_str());
    clock.Print(line);
  };
  options.progress = [&clock](double t, double t_end) {
    if (!clock.Due()) return;
    char line[120];
    std::snprintf(line, sizeof(line), "filter: t = %.1f of %.1f s, %s", t, t_end,
                  Clock(clock.elapsed()).c_str());
    clock.Print(line);
  };
  const estimation::EstimatorRun run = estimation::RunEstimator(dataset, options);
  clock.Finish();
  const bool stereo = run.mode == sensor::SensorMode::kStereo;
  const bool batch = options.estimator == estimation::EstimatorKind::kBatch;
  const char* name = batch ? "batch" : stereo ? "msckf" : "pose_ekf";
  std::printf("%s: %s\n", batch ? "batch" : stereo ? "msckf" : "pose ekf", run.report.c_str());
  for (const std::string& w : run.warnings) std::fprintf(stderr, "oat: warning: %s\n", w.c_str());
  YAML::Node resolved;
  resolved["dataset"] = args.dataset;
  resolved["filter"] = name;
  if (batch) {
    // The solve's outcome, beside the options: a run that did not converge says so here too.
    YAML::Node solve;
    solve["status"] = run.batch.converged ? "converged" : "not_converged";
    solve["termination"] = run.batch.termination;
    solve["iterations"] = run.batch.iterations;
    solve["covariance"] = std::string(EnumName(run.batch.covariance));
    solve["initial_cost"] = yaml::Number(run.batch.initial_cost);
    solve["final_cost"] = yaml::Number(run.batch.final_cost);
    resolved["batch_solve"] = solve;
  }
  resolved["estimator"] = estimation::EstimatorSection(options, run.mode);
  // The calibrated rig before anything is written: a calibration that calibrated nothing is
  // refused with no file left behind.
  std::optional<estimation::CalibratedRig> calibrated;
  if (!args.calibrated.empty()) {
    if (run.estimates.empty()) throw Error("--calibrated: the estimator gave no estimate");
    calibrated = estimation::Calibrate(dataset.calibration, run.estimates.back());
  }
  WriteResultWithRecord(args.output, estimation::EstimatesToCsv(run.estimates),
                        context.command_line, resolved);
  if (!run.estimates.empty()) {
    const estimation::EstimateSample& last = run.estimates.back();
    // The calibration, in the units a reader checks a rig in: mm and degrees.
    std::printf("final p_IC [%.2f %.2f %.2f] mm (σ %.2g %.2g %.2g mm)\n", 1e3 * last.p_IC.x(),
                1e3 * last.p_IC.y(), 1e3 * last.p_IC.z(), 1e3 * std::sqrt(last.covariance(15, 15)),
                1e3 * std::sqrt(last.covariance(16, 16)), 1e3 * std::sqrt(last.covariance(17, 17)));
    std::printf("final q_IC [%.6f %.6f %.6f %.6f] (x y z w) (σ %.2g %.2g %.2g deg)\n",
                last.q_IC.x(), last.q_IC.y(), last.q_IC.z(), last.q_IC.w(),
                kRadToDeg * std::sqrt(last.covariance(18, 18)),
                kRadToDeg * std::sqrt(last.covariance(19, 19)),
                kRadToDeg * std::sqrt(last.covariance(20, 20)));
  }
  std::printf("wrote %s (%zu estimates)\n", args.output.c_str(), run.estimates.size());
  if (calibrated) {
    // The calibrated rig: the estimator's rig with the final T_IC as its best guess (initial
    // and true, as an imported rig), its σ (the largest per axis) as the prior of the next
    // use, and the per-axis σ and the 6 x 6 covariance in the metadata (docs/file_formats.md,
    // "The calibrated rig").
    YAML::Node origin;
    origin["dataset"] = args.dataset;
    origin["estimator"] = name;
    YAML::Node record;
    record["dataset"] = args.dataset;
    record["estimates"] = args.output;
    const std::string text = estimation::CalibratedRigText(*calibrated, origin);
    WriteResultWithRecord(args.calibrated, text, context.command_line, record);
    std::printf("wrote %s (the calibrated rig)\n", args.calibrated.c_str());
    if (args.kalibr_given) {
      const sensor::KalibrFiles files = sensor::ExportKalibr(calibrated->rig);
      WriteResultWithRecord(kalibr.camchain, files.camchain, context.command_line, record,
                            {{kalibr.imu, files.imu}});
      std::printf("wrote %s and %s (Kalibr's files of the calibrated rig)\n",
                  kalibr.camchain.c_str(), kalibr.imu.c_str());
    }
  }
}

void RunEvaluate(EvaluateArgs args, const Context& context) {
  PrepareOutputs({{"dataset", args.dataset, true}, {"estimates", args.estimates}},
                 {{"-o", &args.output, false, true, true}});
  const sensor::Dataset dataset = sensor::ReadDataset(args.dataset);
  const std::vector<estimation::EstimateSample> estimates =
      estimation::ReadEstimates(args.estimates);
  const estimation::Evaluation evaluation = estimation::EvaluateEstimates(estimates, dataset);
  const estimation::EvaluationSummary& s = evaluation.summary;
  std::printf("%d estimates against the ground truth of %s\n", s.samples, args.dataset.c_str());
  std::printf("  IMU position   RMS %.4g m, final %.4g m\n", s.rms_position_error,
              s.final_position_error);
  std::printf("  IMU attitude   RMS %.4g deg\n", s.rms_orientation_error * kRadToDeg);
  std::printf("  p_IC final     [%+.4f %+.4f %+.4f] m, |e| %.4g m; SSE %.4g m^2\n",
              s.final_p_IC_error.x(), s.final_p_IC_error.y(), s.final_p_IC_error.z(),
              s.final_p_IC_error_norm, s.sum_squared_p_IC_error);
  std::printf("  q_IC final     %.4g deg\n", s.final_q_IC_error * kRadToDeg);
  std::printf("  mean NEES      pose %.3g (6 dof), T_IC %.3g (6 dof)\n", s.mean_nees_pose,
              s.mean_nees_extrinsics);
  if (!args.output.empty()) {
    YAML::Node resolved;
    resolved["dataset"] = args.dataset;
    resolved["estimates"] = args.estimates;
    WriteResultWithRecord(args.output, estimation::ErrorsToCsv(evaluation), context.command_line,
                          resolved);
    std::printf("wrote %s\n", args.output.c_str());
  }
}

}  // namespace

void AddEstimateCommands(CLI::App& app, const Context& context) {
  auto est = std::make_shared<EstimateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "estimate",
      "Run the MSCKF (stereo) or pose EKF (pose), or the batch estimator (--estimator batch), "
      "with online T_IC calibration on a dataset");
  cmd->add_option("dataset", est->dataset, "Dataset folder (oat simulate -o)")->required();
  cmd->add_option("--config", est->config_path,
                  "YAML with an estimator: section (docs/estimation.md; pose_ekf: for pose data, "
                  "batch: for the batch estimator)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--estimator", est->estimator,
                  "filter: the MSCKF (stereo) or pose EKF (pose); batch: the Ceres batch "
                  "estimator over the whole recording (stereo; docs/estimation.md)");

  cmd->add_option("--rig", est->rig,
                  "Estimate with this rig (noise, intrinsics, the T_IC guess and its prior) "
                  "instead of the dataset's calibration.yaml")
      ->check(CLI::ExistingFile);
  cmd->add_option("--calibrated", est->calibrated,
                  "Write the calibrated rig: the rig with the final T_IC and its sigma (what "
                  "--rig reads)");
  CLI::Option* kalibr = cmd->add_option("--kalibr", est->kalibr,
                                        "With --calibrated: also write it as Kalibr's "
                                        "PREFIX-camchain.yaml and PREFIX-imu.yaml");
  cmd->add_flag("--fixed-extrinsics", est->fixed_extrinsics, "Keep T_IC at its initial guess");
  cmd->add_flag("--time-offset", est->time_offset,
                "Estimate the camera-IMU time offset t_d from the rig's timeshift_cam_imu "
                "(estimator: calibrate_time_offset: true; stereo data; docs/estimation.md)");
  cmd->add_option("-o,--output", est->output, "Estimates CSV to write")->required();
  cmd->callback([est, kalibr, &context] {
    est->kalibr_given = kalibr->count() > 0;
    RunEstimate(*est, context);
  });

  auto eval = std::make_shared<EvaluateArgs>();
  CLI::App* ev = app.add_subcommand(
      "evaluate", "Errors and NEES of estimates against a dataset's ground truth");
  ev->add_option("dataset", eval->dataset, "Dataset folder with ground_truth.csv")->required();
  ev->add_option("estimates", eval->estimates, "Estimates CSV (oat estimate -o)")
      ->required()
      ->check(CLI::ExistingFile);
  ev->add_option("-o,--output", eval->output, "Per-estimate errors CSV to write");
  ev->callback([eval, &context] { RunEvaluate(*eval, context); });
}

}  // namespace oat::cli
