#pragma once

/// Observability objectives of a quadrotor's flat-output trajectory, for the paper's
/// visual-inertial extrinsic-calibration model (DESIGN.md §4.1–4.6), with exact gradients
/// with respect to every control point.
///
/// The trajectory gives, through the flatness map, the state and ideal IMU input at any
/// time; the model is evaluated there with zero nominal biases and the *nominal* extrinsics
/// (the estimator's initial guess, never the truth). Per window n (t̄_n = t0 + nH):
///   deterministic   A_Ξ = Σ_n O_nᵀ W1 O_n                                 (E²LOG)
///   stochastic      B_Ξ by the interval information filter of information.h, with
///                   Φ_n = Π_k (I + Δt F(t_k)) over the IMU steps t_k = t̄_n + kΔt,
///                   Q_c from the IMU noise densities, W2 from the camera times, and
///                   B_0 = P_0⁻¹ from the estimator's prior.
/// and J = metric(A_Ξ or B_Ξ) on the selected blocks (metrics.h). Planning maximises J.
///
/// Gradients: deterministic by forward-mode jets over the control points that shape each
/// window (O carries their derivatives); stochastic by the adjoint of the recursion
/// (StochasticInformationAdjoint), then reverse through each window's transition product
/// and forward-mode jets through the flatness map at every IMU step. The IMU noise is
/// isotropic per sensor, so G Q_c Gᵀ = diag(σ_g² I, σ_a² I, σ_bg² I, σ_ba² I, 0) does not
/// depend on the attitude and contributes no gradient.
///
///     oat::ObservabilityOptions options;            // E²LOG, r = 2, H = 0.2 s, tr(p_IC)
///     oat::Extrinsics nominal{p_IC, q_IC};
///     const oat::ObservabilityObjective objective(options, nominal, trajectory);
///     Eigen::Matrix4Xd gradient;
///     const double J = objective.Evaluate(trajectory.control_points(), &gradient);

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "oat/observability/lie_derivatives.h"
#include "oat/observability/metrics.h"
#include "oat/trajectory/flat_trajectory.h"

namespace oat {

enum class InformationMethod { kDeterministic, kStochastic };
std::string_view InformationMethodName(InformationMethod method);
/// "deterministic" | "stochastic"; throws Error naming `field` otherwise.
InformationMethod ParseInformationMethod(std::string_view text, std::string_view field = "method");

/// Continuous-time IMU noise densities (ADIS16448, RotorS defaults; DESIGN.md §4.9).
struct ImuNoiseDensities {
  double gyro = 3.39e-4;       ///< σ_g  [rad/s/√Hz]
  double accel = 4e-3;         ///< σ_a  [m/s²/√Hz]
  double gyro_bias = 3.88e-5;  ///< σ_bg [rad/s²/√Hz]
  double accel_bias = 6e-3;    ///< σ_ba [m/s³/√Hz]
};

/// Standard deviations of the estimator's initial covariance P_0 (DESIGN.md §4.10: the IMU
/// state starts at the truth, biases at zero, T_IC perturbed by 5 cm and 1° per axis).
struct PriorStdDevs {
  double position = 1e-3;               ///< [m]
  double orientation = 1e-3;            ///< [rad]
  double velocity = 1e-3;               ///< [m/s]
  double gyro_bias = 1e-2;              ///< [rad/s]
  double accel_bias = 1e-1;             ///< [m/s²]
  double p_IC = 0.05;                   ///< [m]
  double q_IC = 0.0174532925199432957;  ///< [rad] (1°)
};

struct ObservabilityOptions {
  /// E²LOG (Preiss et al.) or the interval information filter (Frey et al.).
  InformationMethod method = InformationMethod::kDeterministic;
  /// Highest Lie derivative order r (0 … 4).
  int order = 2;
  /// Window length H [s] (the paper's 0.2 s).
  double window = 0.2;
  /// How the Lie derivatives are computed (closed form for this model by default).
  LieMethod lie_method = LieMethod::kAuto;
  /// Tangent blocks the metric acts on: any of p_WI, q_WI, v_W, b_g, b_a, p_IC, q_IC.
  std::vector<std::string> selection = {"p_IC"};
  /// Which scalar, on the sub-block or the marginal.
  MetricOptions metric;
  /// IMU rate for the stochastic transition Φ_n [Hz]; H · imu_rate must be an integer.
  double imu_rate = 400.0;
  /// Exteroceptive (camera) rate for W2 [Hz], measurements at t0 + k / rate.
  double camera_rate = 10.0;
  ImuNoiseDensities imu_noise;
  PriorStdDevs prior;
  /// Beyond the paper: weight the outputs by R⁻¹ instead of I_m.
  bool weight_by_measurement_noise = false;
  /// Pose-measurement noise for that weighting: position [m], orientation [rad]; the
  /// quaternion output's four components get (σ_θ / 2)².
  double measurement_position_sigma = 0.01;
  double measurement_orientation_sigma = 0.01;

  bool IsValid(std::string* error) const;
};

/// The camera in the IMU frame.
struct Extrinsics {
  Eigen::Vector3d p_IC = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_IC = Eigen::Quaterniond::Identity();
};

/// The full information of a trajectory, for reports.
struct InformationReport {
  Eigen::MatrixXd information;              ///< 21 × 21: A_Ξ or B_Ξ
  std::vector<double> window_starts;        ///< t̄_n
  std::vector<Eigen::MatrixXd> per_window;  ///< Ã_n (deterministic) or B_{n+1} (stochastic)
  std::vector<int> selection;               ///< tangent indices the metric acts on
  double metric = 0.0;
};

class ObservabilityObjective {
 public:
  /// Binds the options and nominal extrinsics to a trajectory layout (order, t0, spacing and
  /// number of control points of `layout`); Evaluate() then takes any control points of
  /// that layout. Throws Error for invalid options or a trajectory with no window.
  ObservabilityObjective(ObservabilityOptions options, Extrinsics nominal,
                         const FlatTrajectory<double>& layout);
  ~ObservabilityObjective();
  ObservabilityObjective(ObservabilityObjective&&) noexcept;
  ObservabilityObjective& operator=(ObservabilityObjective&&) noexcept;

  /// J(control points); with `gradient`, also ∂J/∂(control points), 4 × N.
  double Evaluate(const Eigen::Matrix4Xd& control_points,
                  Eigen::Matrix4Xd* gradient = nullptr) const;

  /// The full information matrix, per-window contributions and the metric.
  InformationReport Report(const Eigen::Matrix4Xd& control_points) const;

  const ObservabilityOptions& options() const;
  int num_windows() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oat
