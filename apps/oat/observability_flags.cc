#include "apps/oat/observability_flags.h"

#include "oat/sensor/dataset.h"

namespace oat::cli {

void ObservabilityFlags::Add(CLI::App* command) {
  command
      ->add_option("--rig,--calibration", rig,
                   "The rig: a rig file (oat defaults rig) or a dataset's calibration.yaml; "
                   "replaces the config's rig:")
      ->check(CLI::ExistingFile);
  command->add_option("--model", model,
                      "Observation model: pose (the paper's, default) or landmarks (stereo "
                      "pixels of unknown landmarks)");
  landmarks_opt =
      command->add_option("--landmarks", landmarks,
                          "Landmarks per frame of the landmark model (implies --model landmarks)");
  command->add_option("--metric", metric,
                      "trace (default), min_eig, log_det, inverse_cond, a_optimal");
  marginal_opt =
      command->add_flag("--marginal", marginal, "Metric of the marginal (Schur) information");
  command->add_option("--metric-scale", metric_scale,
                      "unit or prior: the metric of D M D, D the selection's prior sigma "
                      "(default: prior when t_d is selected, else unit)");
  command->add_option("--select", selection,
                      "Tangent blocks: p_WI q_WI v_W b_g b_a p_IC q_IC, t_d with --time-offset "
                      "(default p_IC)");
  time_offset_opt = command->add_flag(
      "--time-offset", time_offset,
      "Model the camera-IMU time offset t_d as a 22nd state (observability.time_offset)");
  order_opt =
      command->add_option("--order", order, "Lie derivative order r (0-4)")->capture_default_str();
  window_opt = command->add_option("--window", window, "Window H [s]")->capture_default_str();
}

void ObservabilityFlags::Apply(ObservabilityOptions* options) const {
  if (!metric.empty()) options->metric.kind = ParseMetricKind(metric, "--metric");
  if (!model.empty()) options->model = ParseEnum<ObservationModel>(model, "--model");
  if (landmarks_opt->count() > 0 && !model.empty() &&
      options->model != ObservationModel::kLandmarks) {
    throw Error("--landmarks " + std::to_string(landmarks) +
                " is the landmark model's count; --model " + model + " contradicts it");
  }
  if (landmarks_opt->count() > 0) {
    options->model = ObservationModel::kLandmarks;
    options->landmarks.per_frame = landmarks;
  }
  if (!metric_scale.empty()) {
    options->metric.scale = ParseEnum<MetricScale>(metric_scale, "--metric-scale");
  }
  if (time_offset_opt->count() > 0) options->time_offset = true;
  if (!selection.empty()) options->selection = selection;
  if (marginal_opt->count() > 0) options->metric.marginal = true;
  if (order_opt->count() > 0) options->order = order;
  if (window_opt->count() > 0) options->window = window;
}

void ObservabilityFlags::ReadRig(sensor::Calibration* out) const {
  if (rig.empty()) return;
  *out = sensor::ReadRigFile(rig);
}

}  // namespace oat::cli
