#include "oat/objective/trajectory_objective.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <mutex>
#include <optional>

#include "oat/common/limits.h"
#include "oat/common/so3.h"
#include "oat/model/imu_error_dynamics.h"
#include "oat/model/visual_inertial_model.h"
#include "oat/objective/flat_samples.h"
#include "oat/objective/window_information.h"
#include "oat/observability/imu_interval_filter.h"
#include "oat/observability/observability_matrix.h"
#include "oat/observability/weights.h"

namespace oat {
namespace {

using Vi = VisualInertialModel;
using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

/// Rows p, θ, v of the window transition over columns p, θ, v, b_g, b_a (tangent indices
/// 0 … 14). The remaining rows are those of the identity and the extrinsic columns are
/// untouched, because F has no non-zero entry there (oat/model/imu_error_dynamics.h).
using TransitionBlock = ImuIntervalFilter::Transition;
/// Rows θ of a partial transition product (what the reverse pass reads of it).
using PartialRows = Eigen::Matrix<double, 3, ImuErrorDynamics<double>::kDim>;

/// What one evaluation keeps between its forward and its reverse pass. The objective keeps
/// one between calls: reallocating it at every iterate cost the planners tens of thousands of
/// page faults per plan.
struct Workspace {
  std::vector<Eigen::MatrixXd> O;  // E²LOG: each window's factor, for Ō = 2 W O Ḡ
  std::vector<ImuIntervalFilter::Window> windows;  // the interval filter's
  std::vector<std::vector<PartialRows>> partials;
  ImuIntervalFilter::Tape tape;
  ImuIntervalFilter::Adjoint adjoint;
};

/// A method: the information M (A_Ξ or B_Ξ) of a model's window terms, and its reverse.
class Method {
 public:
  virtual ~Method() = default;
  /// The columns of the terms that a metric on `selection` needs.
  virtual std::vector<int> Needed(const std::vector<int>& selection,
                                  const MetricOptions& metric) const = 0;
  /// M over `columns`; each window's contribution in *per_window if given (Ã_n, or B_{n+1}
  /// of the filter); with `record`, what Backward() needs in *w.
  virtual Eigen::MatrixXd Forward(const Eigen::Matrix4Xd& c, const WindowInformation& model,
                                  const std::vector<int>& columns, bool record, Workspace* w,
                                  std::vector<Eigen::MatrixXd>* per_window) const = 0;
  /// Given M̄ = ∂J/∂M and *w from Forward(record = true), adds ∂J/∂c to *gradient.
  virtual void Backward(const Eigen::Matrix4Xd& c, const WindowInformation& model,
                        const std::vector<int>& columns, const Eigen::MatrixXd& M_bar, Workspace* w,
                        Eigen::Matrix4Xd* gradient) const = 0;
};

/// E²LOG (docs/math.md §4): A_Ξ = Σ_n O_nᵀ W_n O_n + I_n; Ō_n = 2 W_n O_n Ḡ, Ī_n = Ḡ (§12.3).
class E2logMethod final : public Method {
 public:
  /// `dim`: the model's tangent dimension, 21 or 22.
  explicit E2logMethod(int dim) : dim_(dim) {}

  /// A sub-block's metric reads only its own columns; the marginal reads all.
  std::vector<int> Needed(const std::vector<int>& selection,
                          const MetricOptions& metric) const override {
    return metric.marginal ? AllColumns(dim_) : selection;
  }

  Eigen::MatrixXd Forward(const Eigen::Matrix4Xd& c, const WindowInformation& model,
                          const std::vector<int>& columns, bool record, Workspace* w,
                          std::vector<Eigen::MatrixXd>* per_window) const override {
    const int N = model.num_windows();
    const int k = static_cast<int>(columns.size());
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(k, k);
    // With the gradient to follow only O in doubles is kept, no window's jets: Backward()
    // computes each window's O with its derivatives and contracts them at once.
    if (record) w->O.resize(N);
    WindowInformation::Factor O_n;
    WindowInformation::Matrix I_n;
    for (int n = 0; n < N; ++n) {
      model.Value(c, n, columns, &O_n, &I_n);
      Eigen::MatrixXd term;
      if (O_n.rows() > 0) {
        Eigen::MatrixXd O = O_n;
        term = O.transpose() * model.Weight(n) * O;
        if (record) w->O[n] = std::move(O);
      } else {
        term = I_n;
      }
      A += term;
      if (per_window != nullptr) per_window->push_back(std::move(term));
    }
    return A;
  }

  void Backward(const Eigen::Matrix4Xd& c, const WindowInformation& model,
                const std::vector<int>& columns, const Eigen::MatrixXd& G_bar, Workspace* w,
                Eigen::Matrix4Xd* gradient) const override {
    const Eigen::MatrixXd none;
    for (int n = 0; n < model.num_windows(); ++n) {
      if (w->O[n].size() > 0) {
        const Eigen::MatrixXd O_bar = 2.0 * model.Weight(n) * w->O[n] * G_bar;
        model.Adjoint(c, n, columns, O_bar, none, gradient);
      } else {
        model.Adjoint(c, n, columns, none, G_bar, gradient);
      }
    }
  }

 private:
  int dim_;  // the model's tangent dimension
};

/// The interval information filter (docs/math.md §5) in information form
/// (ImuIntervalFilter), Φ_n from the IMU steps of the window, and its reverse (§12.4):
/// the filter's adjoint gives each window's Ō_n, Ī_n and Φ̄_n; Φ̄_n is pulled back through
/// the transition product and the flatness map's R, ω, c at every IMU step.
class IntervalFilterMethod final : public Method {
 public:
  /// `W2`: each window's interval weight (WindowInformation::Weight); `prior_sigma`: P_0's σ,
  /// 21, or 22 with t_d.
  IntervalFilterMethod(const sensor::Calibration& rig, const Eigen::VectorXd& prior_sigma,
                       double window, const FlatTrajectory<double>& layout,
                       std::vector<double> starts, std::vector<Eigen::MatrixXd> W2)
      : filter_(prior_sigma, ImuNoiseIntensity(rig.imu_noise), window, std::move(W2)),
        dim_(static_cast<int>(prior_sigma.size())),
        starts_(std::move(starts)),
        dt_(1.0 / rig.imu_rate) {
    const int steps = static_cast<int>(std::round(window * rig.imu_rate));
    imu_weights_.resize(starts_.size());
    for (size_t n = 0; n < starts_.size(); ++n) {
      for (int k = 0; k < steps; ++k) {
        imu_weights_[n].push_back(WeightsAt(layout.spline(), starts_[n] + k * dt_, 3));
      }
    }
  }

  std::vector<int> Needed(const std::vector<int>&, const MetricOptions&) const override {
    return AllColumns(dim_);
  }

  Eigen::MatrixXd Forward(const Eigen::Matrix4Xd& c, const WindowInformation& model,
                          const std::vector<int>& columns, bool record, Workspace* w,
                          std::vector<Eigen::MatrixXd>* per_window) const override {
    std::vector<ImuIntervalFilter::Window>& windows = w->windows;
    windows.resize(starts_.size());
    if (record) w->partials.resize(starts_.size());
    WindowInformation::Factor O_n;
    for (size_t n = 0; n < starts_.size(); ++n) {
      const int i = static_cast<int>(n);
      windows[n].T = WindowTransition(c, i, record ? &w->partials[n] : nullptr);
      model.Value(c, i, columns, &O_n, &windows[n].information);
      windows[n].O_n = O_n;
    }
    return filter_.Information(windows, per_window, record ? &w->tape : nullptr);
  }

  void Backward(const Eigen::Matrix4Xd& c, const WindowInformation& model,
                const std::vector<int>& columns, const Eigen::MatrixXd& B_bar, Workspace* w,
                Eigen::Matrix4Xd* gradient) const override {
    filter_.Backward(w->windows, w->tape, B_bar, &w->adjoint);
    const ImuIntervalFilter::Adjoint& adjoint = w->adjoint;
    for (int n = 0; n < static_cast<int>(starts_.size()); ++n) {
      model.Adjoint(c, n, columns, adjoint.O_n[n], adjoint.information[n], gradient);
      AccumulateTransition(c, n, adjoint.T[n], w->partials[n], gradient);
    }
  }

 private:
  // Φ_n's block, and in `partials` the θ rows of the partial products before each step (all
  // the reverse pass reads), with R, ω, c from FlatAttitude.
  TransitionBlock WindowTransition(const Eigen::Matrix4Xd& c, int n,
                                   std::vector<PartialRows>* partials) const {
    TransitionBlock T = TransitionBlock::Zero();
    T.leftCols<9>().setIdentity();
    const std::vector<SampleWeights>& steps = imu_weights_[n];
    if (partials != nullptr) partials->resize(steps.size());
    for (size_t k = 0; k < steps.size(); ++k) {
      if (partials != nullptr) (*partials)[k] = T.middleRows<3>(3);
      const double t = starts_[n] + static_cast<double>(k) * dt_;
      const FlatAttitude x(AttitudeOutputs(c, steps[k], t));
      ImuErrorDynamics<double>(x.R(), x.omega(), Vec3(0.0, 0.0, x.thrust())).EulerStep(dt_, &T);
    }
    return T;
  }

  // Reverse through window n's transition product, contracting Φ̄ (given on its rows p, θ, v
  // over the IMU columns, all that F reaches) with dF/dc. With Ā_k = Λ_k R_kᵀ on F's varying
  // blocks and a_m = (0, 0, c), each step contributes
  //   ψ = Δt (−⟨Ā_θθ, [ω]×⟩ − ⟨Ā_vθ, R [a_m]×⟩ − ⟨Ā_v,ba, R⟩),
  // differentiated with respect to (a, jerk, ψ, ψ̇) by the reverse pass of the flatness map
  // (FlatAttitude) with
  //   ∂ψ/∂ω = −Δt vee(Ā_θθ − Ā_θθᵀ),  ∂ψ/∂R = Δt (Ā_vθ [a_m]× − Ā_v,ba),
  //   ∂ψ/∂c = −Δt (X₂₁ − X₁₂),  X = Rᵀ Ā_vθ.
  void AccumulateTransition(const Eigen::Matrix4Xd& c, int n, const TransitionBlock& Phi_bar,
                            const std::vector<PartialRows>& partials,
                            Eigen::Matrix4Xd* gradient) const {
    // Λ_k = (A_{K−1} ⋯ A_{k+1})ᵀ Φ̄ on rows p, θ, v. The step acts on Λ's rows, column by
    // column, and only its θ, b_g and b_a columns are read (Φ_{<k}'s θ rows vanish in the p, v
    // and b_a columns), so those 9 are kept.
    Eigen::Matrix<double, 9, 9> reduced;
    reduced << Phi_bar.middleCols<3>(3), Phi_bar.middleCols<6>(9);
    const std::vector<SampleWeights>& steps = imu_weights_[n];
    for (size_t kk = steps.size(); kk-- > 0;) {
      const double t = starts_[n] + static_cast<double>(kk) * dt_;
      const SampleWeights& s = steps[kk];
      // R_k rows θ = partials[k]; R_k rows b_a are identity rows.
      const PartialRows& R_theta = partials[kk];
      Eigen::Matrix<double, 3, 6> R6;
      R6 << R_theta.middleCols<3>(3), R_theta.middleCols<3>(9);
      const Mat3 A_theta_theta = reduced.block<3, 6>(3, 0) * R6.transpose();
      const Mat3 A_v_theta = reduced.block<3, 6>(6, 0) * R6.transpose();
      const Mat3 A_v_ba = reduced.block<3, 3>(6, 6);
      const FlatAttitude x(AttitudeOutputs(c, s, t));
      const Mat3 R = x.R();
      const Vec3 omega = x.omega();
      const Vec3 accel(0.0, 0.0, x.thrust());
      const Vec3 omega_bar(A_theta_theta(1, 2) - A_theta_theta(2, 1),
                           A_theta_theta(2, 0) - A_theta_theta(0, 2),
                           A_theta_theta(0, 1) - A_theta_theta(1, 0));
      const Mat3 X = R.transpose() * A_v_theta;
      const std::array<double, 8> d =
          x.Adjoint(A_v_theta * Skew<double>(accel) - A_v_ba, omega_bar, X(0, 1) - X(1, 0));
      ChainAttitudeToControlPoints(d, s, dt_, gradient);
      // Λ_{k−1} = A_kᵀ Λ_k with F_k at the double values.
      ImuErrorDynamics<double>(R, omega, accel).EulerStepTranspose(dt_, &reduced);
    }
  }

  ImuIntervalFilter filter_;
  int dim_;  // the model's tangent dimension
  std::vector<double> starts_;
  std::vector<std::vector<SampleWeights>> imu_weights_;  // at t̄_n + kΔt, derivatives 0 … 3
  double dt_;                                            // IMU period
};

/// The pose model with the method's weights: W1 in every window, or W2_n of each window's
/// camera times (docs/math.md §4, §5); Λ = I₇ or R⁻¹ of the pose sensor.
std::unique_ptr<WindowInformation> PoseModel(const ObservabilityOptions& o,
                                             const sensor::Calibration& rig,
                                             const sensor::RigidTransform& nominal,
                                             const FlatTrajectory<double>& layout,
                                             const std::vector<double>& starts) {
  Eigen::MatrixXd Lambda = Eigen::MatrixXd::Identity(Vi::kOutputDim, Vi::kOutputDim);
  if (o.weight_by_measurement_noise) {
    const double sp = rig.pose_position_noise;
    const double sq = 0.5 * rig.pose_orientation_noise;
    Lambda.topLeftCorner<3, 3>() /= sp * sp;
    Lambda.bottomRightCorner<4, 4>() /= sq * sq;
  }
  std::vector<Eigen::MatrixXd> W;
  for (size_t n = 0; n < starts.size(); ++n) {
    if (o.method == InformationMethod::kDeterministic) {
      W.push_back(KroneckerWeight(E2logCoefficients(o.order, o.window), Lambda));
    } else {
      const std::vector<double> offsets =
          MeasurementOffsets(rig.camera_rate, static_cast<int>(n), o.window);
      W.push_back(KroneckerWeight(IntervalCoefficients(o.order, offsets), Lambda));
    }
  }
  return std::make_unique<PoseWindowInformation>(layout, starts, nominal, o.order, std::move(W));
}

/// The landmark model (docs/math.md §13.3): a landmark is tracked for L from its window's
/// start, to the trajectory's end at most; its coefficients integrate over the track (E²LOG)
/// or sum over its camera times (the filter), and window n starts the share s_n of the N
/// landmarks that keeps N per frame (H / L, or the window's frames over a track's).
std::unique_ptr<WindowInformation> LandmarkModel(const ObservabilityOptions& o,
                                                 const sensor::Calibration& rig,
                                                 const FlatTrajectory<double>& layout,
                                                 const std::vector<double>& starts) {
  std::optional<LandmarkInformation> landmarks;
  try {
    landmarks.emplace(rig, o.landmarks, o.order, o.HasTimeOffset());
  } catch (const Error& e) {
    throw Error(std::string("observability rig: ") + e.what());
  }
  const double track = o.landmarks.track_length > 0.0 ? o.landmarks.track_length : o.window;
  const double end = layout.duration();  // relative to t0
  const auto track_of = [&](size_t n) {
    return std::min(track, end - static_cast<double>(n) * o.window);
  };
  std::vector<Eigen::MatrixXd> coefficients;
  std::vector<double> scale;
  for (size_t n = 0; n < starts.size(); ++n) {
    if (o.method == InformationMethod::kDeterministic) {
      coefficients.push_back(E2logCoefficients(o.order, track_of(n)));
      scale.push_back(o.window / track);  // N per unit time
    } else {
      const int i = static_cast<int>(n);
      // N landmarks per frame: the window's frames over an (uncut) track's.
      const double frames =
          static_cast<double>(MeasurementOffsets(rig.camera_rate, i, o.window).size());
      const double per_track =
          static_cast<double>(MeasurementOffsets(rig.camera_rate, i, o.window, track).size());
      scale.push_back(per_track > 0.0 ? frames / per_track : 0.0);
      coefficients.push_back(IntervalCoefficients(
          o.order, MeasurementOffsets(rig.camera_rate, i, o.window, track_of(n))));
    }
  }
  return std::make_unique<LandmarkWindowInformation>(layout, starts, std::move(*landmarks),
                                                     std::move(coefficients), std::move(scale));
}

/// A block of the model, t_d included (ObservabilityOptions::Validate has checked the name).
const StateBlock& ModelBlock(std::string_view name) {
  return FindBlock(Vi::kBlocksWithTimeOffset, name);
}

/// The prior σ of every tangent coordinate: the estimator's IMU-state σ, the rig's extrinsic
/// σ and, with the time offset, the rig's σ of t_d (what B_0 and the prior scales use).
Eigen::VectorXd PriorSigma(const ObservabilityOptions& o, const sensor::Calibration& rig,
                           const sensor::PriorStdDevs& prior) {
  const Eigen::Matrix<double, 21, 1> sigma = prior.WithExtrinsics(rig);
  if (!o.HasTimeOffset()) return sigma;
  Eigen::VectorXd with_td(22);
  with_td << sigma, rig.TimeOffsetPriorStd();
  return with_td;
}

/// The metric's scales per selected coordinate (metrics.h): empty (unit), or the prior σ;
/// absent, prior exactly when the selection names t_d.
Eigen::VectorXd MetricScales(const ObservabilityOptions& o, const std::vector<int>& selection,
                             const Eigen::VectorXd& prior_sigma) {
  bool has_td = false;
  for (const std::string& name : o.selection) has_td = has_td || name == "t_d";
  const MetricScale scale =
      o.metric.scale.value_or(has_td ? MetricScale::kPrior : MetricScale::kUnit);
  if (scale == MetricScale::kUnit) return {};
  Eigen::VectorXd s(static_cast<Eigen::Index>(selection.size()));
  for (size_t p = 0; p < selection.size(); ++p) {
    const double sigma = prior_sigma(selection[p]);
    if (!(sigma > 0.0)) {  // the deterministic method allows a zero extrinsic σ
      const std::string field =
          selection[p] < 18 ? "extrinsics.prior_std_p_IC" : "extrinsics.prior_std_q_IC";
      ThrowFieldError("observability rig: " + field, sigma,
                      "must be > 0 for metric.scale: prior (the metric's scale is the prior σ)");
    }
    s(static_cast<Eigen::Index>(p)) = sigma;
  }
  return s;
}

}  // namespace

void ObservabilityOptions::Validate() const {
  ValidateFields(*this);
  if (model == ObservationModel::kLandmarks) {
    try {
      landmarks.Validate();
    } catch (const Error& e) {
      throw Error(std::string("landmarks.") + e.what());
    }
  }
  if (selection.empty()) throw Error("selection: must name at least one block");
  for (size_t i = 0; i < selection.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (selection[i] == selection[j]) {
        throw Error("selection: block '" + selection[i] + "' is named twice");
      }
    }
  }
  for (const std::string& name : selection) {
    bool known = false;
    for (const StateBlock& b : Vi::kBlocksWithTimeOffset) known = known || b.name == name;
    if (!known) {
      throw Error("selection: unknown block '" + name +
                  "' (p_WI, q_WI, v_W, b_g, b_a, p_IC, q_IC, t_d)");
    }
    if (name == "t_d" && !HasTimeOffset()) {
      throw Error(std::string("selection: block 't_d' needs time_offset: true (time_offset is ") +
                  (time_offset ? "false" : "absent") + ")");
    }
  }
}

/// The rig's and the prior's checks that the method needs, in the rig's field names.
void CheckRig(const ObservabilityOptions& o, const sensor::Calibration& rig,
              const sensor::PriorStdDevs& prior) {
  try {
    rig.Validate();
    prior.Validate("prior");
  } catch (const Error& e) {
    throw Error(std::string("observability rig: ") + e.what());
  }
  const auto fail = [](const std::string& message) {
    throw Error("observability rig: " + message);
  };
  if (o.method == InformationMethod::kStochastic) {
    const double steps = o.window * rig.imu_rate;
    if (steps > 1e5) {
      fail("imu.rate = " + ToString(rig.imu_rate) + ": more than 1e5 IMU steps per window");
    }
    if (std::abs(steps - std::round(steps)) > 1e-6 || std::round(steps) < 1) {
      fail("imu.rate = " + ToString(rig.imu_rate) + ": window * imu.rate = " + ToString(steps) +
           " must be a positive integer");
    }
    if (o.window * rig.camera_rate > 1e5) {
      fail("camera.rate = " + ToString(rig.camera_rate) +
           ": must be at most 1e5 measurements per window");
    }
    // B_0 = P_0⁻¹ needs a proper prior on T_IC too.
    if (!(rig.prior_std_p_IC > 0.0)) {
      ThrowFieldError("observability rig: extrinsics.prior_std_p_IC", rig.prior_std_p_IC,
                      "must be > 0 for the stochastic method (B_0 = P_0⁻¹)");
    }
    if (!(rig.prior_std_q_IC > 0.0)) {
      ThrowFieldError("observability rig: extrinsics.prior_std_q_IC", rig.prior_std_q_IC,
                      "must be > 0 for the stochastic method (B_0 = P_0⁻¹)");
    }
  }
  if (o.model == ObservationModel::kLandmarks && !(rig.pixel_noise > 0.0)) {
    ThrowFieldError("observability rig: camera.pixel_noise", rig.pixel_noise,
                    "must be > 0 for the landmark model (its pixels are weighted by 1 / σ²)");
  }
  if (o.model == ObservationModel::kPose && o.weight_by_measurement_noise &&
      !(rig.pose_position_noise > 0.0 && rig.pose_orientation_noise > 0.0)) {
    fail(
        "pose_sensor.position_noise, pose_sensor.orientation_noise: must be > 0 to weight by "
        "the measurement noise");
  }
}

struct ObservabilityObjective::Impl {
  ObservabilityOptions options;
  sensor::Calibration rig;
  sensor::PriorStdDevs prior;
  int num_points = 0;
  std::vector<double> starts;
  std::vector<int> selection;                // tangent indices
  std::unique_ptr<WindowInformation> model;  // the pose or the landmark model
  std::unique_ptr<Method> method;            // E²LOG or the interval filter
  std::vector<int> columns;                  // of the terms, for the metric
  std::vector<int> selection_in_columns;     // where the selection sits among them
  Eigen::VectorXd scale;                     // the metric's s per selected coordinate
  // A call that finds the workspace in use (another thread evaluating the same objective)
  // works in its own.
  mutable std::mutex workspace_mutex;
  mutable Workspace workspace;

  void CheckLayout(const Eigen::Matrix4Xd& c) const {
    if (c.cols() != num_points) {
      ThrowFieldError("control_points (count)", c.cols(),
                      "the objective was built for " + std::to_string(num_points));
    }
    if (!c.allFinite()) throw Error("control_points: must be finite numbers");
  }
};

ObservabilityObjective::ObservabilityObjective(ObservabilityOptions options,
                                               const sensor::Calibration& rig,
                                               const sensor::PriorStdDevs& prior,
                                               const FlatTrajectory<double>& layout)
    : impl_(std::make_unique<Impl>()) {
  try {
    options.Validate();
  } catch (const Error& e) {
    throw Error(std::string("observability options: ") + e.what());
  }
  CheckRig(options, rig, prior);
  Impl& m = *impl_;
  m.options = std::move(options);
  m.rig = rig;
  m.prior = prior;
  sensor::RigidTransform nominal = rig.T_IC_initial;
  if (!(nominal.p.norm() < 1e6)) {
    throw Error("observability rig: extrinsics.initial.p_IC = (" + ToString(nominal.p.transpose()) +
                "): must be finite and within 1e6 m");
  }
  nominal.q.normalize();
  m.num_points = layout.num_control_points();
  limits::CheckWorkSize("observability.window", ToString(m.options.window),
                        layout.duration() / m.options.window,
                        "windows over " + ToString(layout.duration()) + " s", limits::kMaxWindows);
  m.starts = WindowStarts(layout.t0(), layout.duration(), m.options.window);
  if (m.starts.empty()) {
    throw Error("observability.window = " + ToString(m.options.window) +
                ": longer than the trajectory (" + ToString(layout.duration()) +
                " s): the metric needs at least one window");
  }
  for (const std::string& name : m.options.selection) {
    const StateBlock& b = ModelBlock(name);
    for (int i = 0; i < b.tangent_size; ++i) m.selection.push_back(b.tangent_offset + i);
  }

  m.model = m.options.model == ObservationModel::kLandmarks
                ? LandmarkModel(m.options, rig, layout, m.starts)
                : PoseModel(m.options, rig, nominal, layout, m.starts);
  const Eigen::VectorXd prior_sigma = PriorSigma(m.options, rig, prior);
  m.scale = MetricScales(m.options, m.selection, prior_sigma);
  if (m.options.method == InformationMethod::kDeterministic) {
    m.method = std::make_unique<E2logMethod>(m.options.TangentDim());
  } else {
    std::vector<Eigen::MatrixXd> W2;
    for (int n = 0; n < m.model->num_windows(); ++n) W2.push_back(m.model->Weight(n));
    m.method = std::make_unique<IntervalFilterMethod>(rig, prior_sigma, m.options.window, layout,
                                                      m.starts, std::move(W2));
  }
  m.columns = m.model->Columns(m.method->Needed(m.selection, m.options.metric));
  for (const int i : m.selection) {
    m.selection_in_columns.push_back(
        static_cast<int>(std::find(m.columns.begin(), m.columns.end(), i) - m.columns.begin()));
  }
}

ObservabilityObjective::~ObservabilityObjective() = default;
ObservabilityObjective::ObservabilityObjective(ObservabilityObjective&&) noexcept = default;
ObservabilityObjective& ObservabilityObjective::operator=(ObservabilityObjective&&) noexcept =
    default;

const ObservabilityOptions& ObservabilityObjective::options() const { return impl_->options; }
const sensor::Calibration& ObservabilityObjective::rig() const { return impl_->rig; }
const sensor::PriorStdDevs& ObservabilityObjective::prior() const { return impl_->prior; }
int ObservabilityObjective::num_windows() const { return static_cast<int>(impl_->starts.size()); }

double ObservabilityObjective::Evaluate(const Eigen::Matrix4Xd& c,
                                        Eigen::Matrix4Xd* gradient) const {
  const Impl& m = *impl_;
  m.CheckLayout(c);
  if (gradient != nullptr) *gradient = Eigen::Matrix4Xd::Zero(4, c.cols());
  const std::unique_lock<std::mutex> lock(m.workspace_mutex, std::try_to_lock);
  Workspace own;
  Workspace& w = lock.owns_lock() ? m.workspace : own;
  const Eigen::MatrixXd M =
      m.method->Forward(c, *m.model, m.columns, gradient != nullptr, &w, nullptr);
  if (gradient == nullptr) {
    return EvaluateScaledMetric(M, m.selection_in_columns, m.options.metric, m.scale);
  }
  Eigen::MatrixXd M_bar;
  const double J =
      EvaluateScaledMetric(M, m.selection_in_columns, m.options.metric, m.scale, &M_bar);
  m.method->Backward(c, *m.model, m.columns, M_bar, &w, gradient);
  return J;
}

InformationReport ObservabilityObjective::Report(const Eigen::Matrix4Xd& c) const {
  const Impl& m = *impl_;
  m.CheckLayout(c);
  InformationReport report;
  report.window_starts = m.starts;
  report.selection = m.selection;
  report.scale = m.scale;
  Workspace w;
  report.information = m.method->Forward(c, *m.model, AllColumns(m.options.TangentDim()), false, &w,
                                         &report.per_window);
  report.metric = EvaluateScaledMetric(report.information, m.selection, m.options.metric, m.scale);
  return report;
}

ObservabilityOptions PredictionOptions(ObservabilityOptions options) {
  options.method = InformationMethod::kStochastic;
  options.weight_by_measurement_noise = true;
  return options;
}

Eigen::VectorXd PredictedStdDevs(const InformationReport& report) {
  MetricOptions marginal;
  marginal.marginal = true;
  marginal.marginal_regularization = 0.0;
  const std::string unobservable =
      "predicted σ: the marginal information of the selection is not positive definite (the "
      "selection or another state is unobservable; the stochastic method's prior bounds them)";
  Eigen::MatrixXd A;
  try {
    A = SelectedInformation(report.information, report.selection, marginal);
  } catch (const Error&) {
    throw Error(unobservable);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  if (llt.info() != Eigen::Success) throw Error(unobservable);
  const Eigen::MatrixXd P = llt.solve(Eigen::MatrixXd::Identity(A.rows(), A.cols()));
  return P.diagonal().cwiseMax(0.0).cwiseSqrt();
}

}  // namespace oat
