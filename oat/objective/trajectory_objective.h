#pragma once

/// Observability objectives of a quadrotor's flat-output trajectory, for the paper's
/// visual-inertial extrinsic-calibration model (docs/math.md §1–6), with exact gradients
/// with respect to every control point.
///
/// The trajectory gives, through the flatness map, the state and ideal IMU input at any
/// time; the model is evaluated there with zero nominal biases and the sensor rig's
/// *nominal* extrinsics (the estimator's initial guess, never the truth). Per window n
/// (t̄_n = t0 + nH):
///   deterministic   A_Ξ = Σ_n O_nᵀ W1 O_n                                 (E²LOG)
///   stochastic      B_Ξ by the interval information filter of information.h, with
///                   Φ_n = Π_k (I + Δt F(t_k)) over the IMU steps t_k = t̄_n + kΔt,
///                   Q_c from the rig's IMU noise densities, W2 from the rig's camera
///                   times, and B_0 = P_0⁻¹ from the estimator's prior.
/// and J = metric(A_Ξ or B_Ξ) on the selected blocks (metrics.h). Planning maximises J.
///
/// With `model: landmarks` the measurement is not the paper's pose but the stereo pixels of
/// unknown landmarks drawn from the camera's distribution (docs/math.md §13): the pose term
/// Oᵀ W O of each window is replaced by the landmark information I_n of
/// oat/observability/landmark_information.h, in E²LOG and in the interval filter alike, with
/// its gradient through the flatness map's jets. PredictionOptions and PredictedStdDevs turn
/// either model's information into the predicted posterior σ of the selected states.
///
/// How (since issue 13; docs/math.md §2, §5, §12): O_n is the VI model's observability
/// matrix written out (VisualInertialObservabilityMatrix), B_Ξ the information-form filter
/// of imu_interval_filter.h. Each model gives its window terms and their adjoints through one
/// interface (window_information.h), which E²LOG and the filter consume. Gradients: O_n
/// carries its derivatives with respect to the 8 flat outputs that shape it (a, jerk, ψ, ψ̇)
/// as forward-mode jets; the stochastic method reverses the filter
/// (ImuIntervalFilter::Backward), then each window's transition product and, at every IMU
/// step, the flatness map's R, ω, c by hand (FlatAttitude::Adjoint). F and G are those of
/// oat/model/imu_error_dynamics.h, the same as the filter's; the IMU noise is isotropic per
/// sensor, so G Q_c Gᵀ does not depend on the attitude and contributes no gradient. The
/// implementation before issue 13 (jets through the Lie derivatives, the covariance-form
/// recursion of information.h) is the tests' reference, testing::ReferenceObjective of
/// test_reference.h (tests and benchmarks only).
///
///     oat::ObservabilityOptions options;            // E²LOG, r = 2, H = 0.2 s, tr(p_IC)
///     oat::sensor::Calibration rig;                 // or a dataset's calibration.yaml
///     rig.T_IC_initial = {p_IC, q_IC};              // the nominal extrinsics
///     const oat::ObservabilityObjective objective(options, rig, {}, trajectory);
///     Eigen::Matrix4Xd gradient;
///     const double J = objective.Evaluate(trajectory.control_points(), &gradient);

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "oat/model/system_model.h"
#include "oat/observability/landmark_information.h"
#include "oat/observability/metrics.h"
#include "oat/sensor/calibration.h"
#include "oat/trajectory/flat_trajectory.h"

namespace oat {

enum class InformationMethod { kDeterministic, kStochastic };
template <>
struct EnumNames<InformationMethod> {
  static constexpr std::array<std::pair<InformationMethod, std::string_view>, 2> kValues{
      {{InformationMethod::kDeterministic, "deterministic"},
       {InformationMethod::kStochastic, "stochastic"}}};
};
inline std::string_view InformationMethodName(InformationMethod method) { return EnumName(method); }
/// "deterministic" | "stochastic"; throws Error naming `field` otherwise.
inline InformationMethod ParseInformationMethod(std::string_view text,
                                                std::string_view field = "method") {
  return ParseEnum<InformationMethod>(text, field);
}

/// What the camera is modelled to measure: the paper's indirect pose (h₁ = p + R p_IC,
/// h₂ = q ⊗ q_IC), or the stereo pixels of landmarks that are themselves unknown
/// (oat/observability/landmark_information.h; docs/math.md §13).
enum class ObservationModel { kPose, kLandmarks };
template <>
struct EnumNames<ObservationModel> {
  static constexpr std::array<std::pair<ObservationModel, std::string_view>, 2> kValues{
      {{ObservationModel::kPose, "pose"}, {ObservationModel::kLandmarks, "landmarks"}}};
};

struct ObservabilityOptions {
  /// E²LOG (Preiss et al.) or the interval information filter (Frey et al.).
  InformationMethod method = InformationMethod::kDeterministic;
  /// The paper's pose measurement, or the landmark-based stereo model.
  ObservationModel model = ObservationModel::kPose;
  /// The landmark distribution of the landmark model (ignored by the pose model). Its
  /// pixels are always weighted by the rig's pixel noise.
  LandmarkModelOptions landmarks;
  /// Highest Lie derivative order r (0 … 4).
  int order = 2;
  /// Window length H [s] (the paper's 0.2 s). With the stochastic method, H times the rig's
  /// IMU rate must be an integer.
  double window = 0.2;
  /// Tangent blocks the metric acts on: any of p_WI, q_WI, v_W, b_g, b_a, p_IC, q_IC, and
  /// t_d with time_offset.
  std::vector<std::string> selection = {"p_IC"};
  /// Which scalar, on the sub-block or the marginal.
  MetricOptions metric;
  /// Beyond the paper: weight the outputs by R⁻¹ instead of I_m, with the rig's pose-sensor
  /// noise: position σ_p per axis, and (σ_θ / 2)² for each of the quaternion output's four
  /// components.
  bool weight_by_measurement_noise = false;
  /// Beyond the paper (issue 32): the model includes the camera–IMU time offset t_d (a
  /// frame stamped t taken at IMU time t + t_d) as a 22nd state, after q_IC — a nuisance the
  /// metric's marginal accounts for unless the selection names `t_d` — with the prior σ
  /// rig.TimeOffsetPriorStd() in the stochastic filter's B_0: the pose model's O gains the
  /// column L^{i+1} (docs/math.md §1, §2), the landmark model's information is over
  /// [δz, t_d] (§13.6). Absent (the default, and absent from a written configuration):
  /// false, the 21-state model.
  std::optional<bool> time_offset;

  /// time_offset, false when absent.
  bool HasTimeOffset() const { return time_offset.value_or(false); }
  /// The tangent dimension of the model: 21, or 22 with the time offset.
  int TangentDim() const { return HasTimeOffset() ? 22 : 21; }

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("method", &method);
    a->Visit("model", &model);
    a->Visit("landmarks", &landmarks);
    a->Visit("order", &order, InRange{0, kMaxLieOrder});
    a->Visit("window", &window, Positive());
    a->Visit("selection", &selection);
    a->Visit("metric", &metric);
    a->Visit("weight_by_measurement_noise", &weight_by_measurement_noise);
    a->Visit("time_offset", &time_offset);
  }
  /// Throws Error naming the first invalid field (an unknown or repeated block in
  /// selection, an order outside [0, 4], …). The rig's fields are checked by the objective.
  void Validate() const;
};

/// The full information of a trajectory, for reports.
struct InformationReport {
  Eigen::MatrixXd information;              ///< 21 × 21 (22 × 22 with t_d): A_Ξ or B_Ξ
  std::vector<double> window_starts;        ///< t̄_n
  std::vector<Eigen::MatrixXd> per_window;  ///< Ã_n (deterministic) or B_{n+1} (stochastic)
  std::vector<int> selection;               ///< tangent indices the metric acts on
  Eigen::VectorXd scale;  ///< the metric's s per selected coordinate; empty: unit (metrics.h)
  double metric = 0.0;    ///< EvaluateScaledMetric(information, selection, …, scale)
};

/// `options` as a prediction uses them (docs/math.md §13): the stochastic method, with the
/// outputs weighted by their measurement noise.
ObservabilityOptions PredictionOptions(ObservabilityOptions options);

/// The predicted posterior standard deviation of each selected tangent coordinate
/// (report.selection order; SI units, radians for attitudes): the square roots of the
/// diagonal of the inverse of the marginal information of the selection, which for the
/// stochastic method is the selection's block of B_Ξ⁻¹. Throws Error if that information is
/// not positive definite.
Eigen::VectorXd PredictedStdDevs(const InformationReport& report);

class ObservabilityObjective {
 public:
  /// Binds the options, the sensor rig and the prior to a trajectory layout (order, t0,
  /// spacing and number of control points of `layout`); Evaluate() then takes any control
  /// points of that layout. From the rig it uses the nominal extrinsic T_IC_initial (never
  /// the truth), and for the stochastic method the IMU rate and noise densities, the camera
  /// rate and, with the IMU-state prior, the extrinsic prior σ; with
  /// weight_by_measurement_noise, the pose sensor's noise. Throws Error for invalid options,
  /// an invalid rig or prior, or a trajectory with no window.
  ObservabilityObjective(ObservabilityOptions options, const sensor::Calibration& rig,
                         const sensor::PriorStdDevs& prior, const FlatTrajectory<double>& layout);
  ~ObservabilityObjective();
  ObservabilityObjective(ObservabilityObjective&&) noexcept;
  ObservabilityObjective& operator=(ObservabilityObjective&&) noexcept;

  /// J(control points); with `gradient`, also ∂J/∂(control points), 4 × N.
  double Evaluate(const Eigen::Matrix4Xd& control_points,
                  Eigen::Matrix4Xd* gradient = nullptr) const;

  /// The full information matrix, per-window contributions and the metric.
  InformationReport Report(const Eigen::Matrix4Xd& control_points) const;

  const ObservabilityOptions& options() const;
  const sensor::Calibration& rig() const;
  const sensor::PriorStdDevs& prior() const;
  int num_windows() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oat
