#include "oat/objective/test_reference.h"

#include <array>
#include <cmath>
#include <vector>

#include "oat/model/imu_error_dynamics.h"
#include "oat/model/visual_inertial_model.h"
#include "oat/objective/flat_samples.h"
#include "oat/observability/information.h"
#include "oat/observability/observability_matrix.h"
#include "oat/observability/weights.h"

namespace oat::testing {
namespace {

using Vi = VisualInertialModel;
using ViState = Eigen::Matrix<double, Vi::kStateDim, 1>;
using ViInput = Eigen::Matrix<double, Vi::kInputDim, 1>;
using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

/// Rows p, θ, v of the window transition over columns p, θ, v, b_g, b_a; the rest of Φ is
/// the identity (oat/model/imu_error_dynamics.h).
using TransitionBlock =
    Eigen::Matrix<double, ImuErrorDynamics<double>::kMovingRows, ImuErrorDynamics<double>::kDim>;
/// Rows θ of a partial transition product (what the reverse pass reads of it).
using PartialRows = Eigen::Matrix<double, 3, ImuErrorDynamics<double>::kDim>;

Eigen::MatrixXd FullTransition(const TransitionBlock& T) {
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(21, 21);
  Phi.block<9, 15>(0, 0) = T;
  return Phi;
}

/// The model's state and input at a flat state: zero nominal biases, nominal extrinsics.
template <typename T>
void StateAndInput(const FlatState<T>& x, const sensor::RigidTransform& T_IC,
                   Eigen::Matrix<T, 23, 1>* z, Eigen::Matrix<T, 6, 1>* u) {
  z->template segment<3>(Vi::kP) = x.p_WI;
  z->template segment<4>(Vi::kQ) = x.q_WI.coeffs();
  z->template segment<3>(Vi::kV) = x.v_W;
  for (int i = 0; i < 6; ++i) (*z)(Vi::kBg + i) = T(0.0);
  for (int i = 0; i < 3; ++i) (*z)(Vi::kPic + i) = T(T_IC.p(i));
  for (int i = 0; i < 4; ++i) (*z)(Vi::kQic + i) = T(T_IC.q.coeffs()(i));
  u->template head<3>() = x.omega_I;
  u->template tail<3>() = x.a_m;
}

}  // namespace

struct ReferenceObjective::Impl {
  ObservabilityOptions options;
  int num_points = 0;
  sensor::RigidTransform nominal;  // rig.T_IC_initial, normalised
  std::vector<double> starts;
  std::vector<SampleWeights> window_weights;            // at t̄_n, derivatives 0 … 4
  std::vector<std::vector<SampleWeights>> imu_weights;  // at t̄_n + kΔt, derivatives 0 … 3
  Eigen::MatrixXd W1;
  std::vector<Eigen::MatrixXd> W2;  // per window
  Eigen::MatrixXd noise;            // G Q_c Gᵀ
  Eigen::MatrixXd P0;
  std::vector<int> selection;  // tangent indices
  double dt = 0.0;             // IMU period

  // The metric's columns of O and where the selection sits among them.
  std::vector<int> Columns() const {
    if (options.metric.marginal || options.method == InformationMethod::kStochastic) {
      return AllColumns(Vi::kTangentDim);
    }
    return selection;
  }
  std::vector<int> SelectionInColumns() const {
    if (options.metric.marginal || options.method == InformationMethod::kStochastic) {
      return selection;
    }
    return AllColumns(static_cast<int>(selection.size()));
  }

  // O_n through the model's Lie derivatives, in doubles and with the 14 flat-output jets.
  Eigen::MatrixXd WindowO(const Eigen::Matrix4Xd& c, int n, const std::vector<int>& columns) const {
    const FlatState<double> x =
        FlatnessMap(FlatOutputs(c, window_weights[n], starts[n]), AngularAcceleration::kSkip);
    ViState z;
    ViInput u;
    StateAndInput(x, nominal, &z, &u);
    return ObservabilityMatrix<Vi, double>(Vi{}, z, u, options.order, columns);
  }
  Eigen::Matrix<LocalJet, Eigen::Dynamic, Eigen::Dynamic> WindowOJet(
      const Eigen::Matrix4Xd& c, int n, const std::vector<int>& columns) const {
    const FlatState<LocalJet> x =
        FlatnessMap(SeededFlatOutputs(FlatOutputs(c, window_weights[n], starts[n])),
                    AngularAcceleration::kSkip);
    Eigen::Matrix<LocalJet, 23, 1> z;
    Eigen::Matrix<LocalJet, 6, 1> u;
    StateAndInput(x, nominal, &z, &u);
    return ObservabilityMatrix<Vi, LocalJet>(Vi{}, z, u, options.order, columns);
  }

  // Adds ⟨Ō, dO/dc⟩ for window n to `gradient`.
  void AccumulateO(const Eigen::Matrix<LocalJet, Eigen::Dynamic, Eigen::Dynamic>& O,
                   const Eigen::MatrixXd& O_bar, int n, Eigen::Matrix4Xd* gradient) const {
    std::array<double, kFlatParams> g{};
    for (Eigen::Index col = 0; col < O.cols(); ++col) {
      for (Eigen::Index r = 0; r < O.rows(); ++r) {
        const LocalJet& o = O(r, col);
        const double w = O_bar(r, col);
        for (int p = 0; p < o.n; ++p) g[p] += w * o.v[p];
      }
    }
    ChainToControlPoints(g, window_weights[n], 1.0, gradient);
  }

  // Φ_n's block by the full flatness map at every IMU step, and in `partials` the θ rows of
  // the partial products before each step.
  TransitionBlock WindowTransition(const Eigen::Matrix4Xd& c, int n,
                                   std::vector<PartialRows>* partials) const {
    TransitionBlock T = TransitionBlock::Zero();
    T.leftCols<9>().setIdentity();
    const std::vector<SampleWeights>& steps = imu_weights[n];
    if (partials != nullptr) partials->resize(steps.size());
    for (size_t k = 0; k < steps.size(); ++k) {
      if (partials != nullptr) (*partials)[k] = T.middleRows<3>(3);
      const double t = starts[n] + static_cast<double>(k) * dt;
      const FlatState<double> x =
          FlatnessMap(FlatOutputs(c, steps[k], t), AngularAcceleration::kSkip);
      ImuErrorDynamics<double>(x.R_WI, x.omega_I, x.a_m).EulerStep(dt, &T);
    }
    return T;
  }

  std::vector<StochasticWindow> StochasticWindows(
      const Eigen::Matrix4Xd& c, std::vector<std::vector<PartialRows>>* partials) const {
    std::vector<StochasticWindow> windows(starts.size());
    if (partials != nullptr) partials->resize(starts.size());
    const std::vector<int> columns = AllColumns(Vi::kTangentDim);
    for (size_t n = 0; n < starts.size(); ++n) {
      windows[n].Phi = FullTransition(
          WindowTransition(c, static_cast<int>(n), partials ? &(*partials)[n] : nullptr));
      windows[n].noise = noise;
      windows[n].O = WindowO(c, static_cast<int>(n), columns);
      windows[n].W2 = W2[n];
    }
    return windows;
  }

  // Reverse through window n's transition product, contracting Φ̄ (rows p, θ, v over the IMU
  // columns) with dF/dc: at each step ψ = Δt (−⟨Ā_θθ, [ω]×⟩ − ⟨Ā_vθ, R [a_m]×⟩ − ⟨Ā_v,ba, R⟩)
  // with Ā_k = Λ_k R_kᵀ, differentiated by FlatJets through the flatness map.
  void AccumulateTransition(const Eigen::Matrix4Xd& c, int n, const TransitionBlock& Phi_bar,
                            const std::vector<PartialRows>& partials,
                            Eigen::Matrix4Xd* gradient) const {
    TransitionBlock Lambda = Phi_bar;  // Λ_k = (A_{K−1} ⋯ A_{k+1})ᵀ Φ̄ on rows p, θ, v
    const std::vector<SampleWeights>& steps = imu_weights[n];
    for (size_t kk = steps.size(); kk-- > 0;) {
      const double t = starts[n] + static_cast<double>(kk) * dt;
      const SampleWeights& s = steps[kk];
      // R_k rows θ = partials[k]; R_k rows b_a are identity rows.
      const PartialRows& R_theta = partials[kk];
      const Mat3 A_theta_theta = Lambda.middleRows<3>(3) * R_theta.transpose();
      const Mat3 A_v_theta = Lambda.middleRows<3>(6) * R_theta.transpose();
      const Mat3 A_v_ba = Lambda.block<3, 3>(6, 12);
      const FlatState<FlatJet> x =
          FlatnessMap(SeededAttitudeOutputs(FlatOutputs(c, s, t)), AngularAcceleration::kSkip);
      const FlatJet psi = ImuErrorDynamics<FlatJet>(x.R_WI, x.omega_I, x.a_m)
                              .InnerProductWithVaryingBlocks(A_theta_theta, A_v_theta, A_v_ba);
      std::array<double, 8> d;
      for (int p = 0; p < 8; ++p) d[p] = psi.derivative(p);
      const Mat3 R = x.R_WI.unaryExpr([](const FlatJet& e) { return e.a; });
      const Vec3 omega(x.omega_I(0).a, x.omega_I(1).a, x.omega_I(2).a);
      const Vec3 accel(x.a_m(0).a, x.a_m(1).a, x.a_m(2).a);
      ChainAttitudeToControlPoints(d, s, dt, gradient);
      // Λ_{k−1} = A_kᵀ Λ_k with F_k at the double values.
      ImuErrorDynamics<double>(R, omega, accel).EulerStepTranspose(dt, &Lambda);
    }
  }
};

ReferenceObjective::ReferenceObjective(const ObservabilityOptions& options,
                                       const sensor::Calibration& rig,
                                       const sensor::PriorStdDevs& prior,
                                       const FlatTrajectory<double>& layout)
    : impl_(std::make_unique<Impl>()) {
  const ObservabilityObjective checked(options, rig, prior, layout);  // throws as it does
  if (options.model != ObservationModel::kPose) {
    throw Error("ReferenceObjective: the pose model only (model: landmarks has no reference)");
  }
  Impl& m = *impl_;
  m.options = options;
  m.num_points = layout.num_control_points();
  m.nominal = rig.T_IC_initial;
  m.nominal.q.normalize();
  m.starts = WindowStarts(layout.t0(), layout.duration(), options.window);
  for (const std::string& name : options.selection) {
    const StateBlock& b = FindBlock(Vi::kBlocks, name);
    for (int i = 0; i < b.tangent_size; ++i) m.selection.push_back(b.tangent_offset + i);
  }
  const auto& spline = layout.spline();
  for (const double t : m.starts) m.window_weights.push_back(WeightsAt(spline, t, 4));
  Eigen::MatrixXd Lambda = Eigen::MatrixXd::Identity(Vi::kOutputDim, Vi::kOutputDim);
  if (options.weight_by_measurement_noise) {
    const double sp = rig.pose_position_noise;
    const double sq = 0.5 * rig.pose_orientation_noise;
    Lambda.topLeftCorner<3, 3>() /= sp * sp;
    Lambda.bottomRightCorner<4, 4>() /= sq * sq;
  }
  m.W1 = KroneckerWeight(E2logCoefficients(options.order, options.window), Lambda);
  if (options.method == InformationMethod::kStochastic) {
    m.dt = 1.0 / rig.imu_rate;
    const int steps = static_cast<int>(std::round(options.window * rig.imu_rate));
    m.imu_weights.resize(m.starts.size());
    for (size_t n = 0; n < m.starts.size(); ++n) {
      for (int k = 0; k < steps; ++k) {
        m.imu_weights[n].push_back(WeightsAt(spline, m.starts[n] + k * m.dt, 3));
      }
      const std::vector<double> offsets =
          MeasurementOffsets(rig.camera_rate, static_cast<int>(n), options.window);
      m.W2.push_back(KroneckerWeight(IntervalCoefficients(options.order, offsets), Lambda));
    }
    m.noise = Eigen::MatrixXd::Zero(21, 21);
    m.noise.diagonal().head<ImuErrorDynamics<double>::kDim>() = ImuNoiseIntensity(rig.imu_noise);
    const Eigen::Matrix<double, 21, 1> sigma = prior.WithExtrinsics(rig);
    m.P0 = sigma.array().square().matrix().asDiagonal();
  }
}

ReferenceObjective::~ReferenceObjective() = default;

double ReferenceObjective::Evaluate(const Eigen::Matrix4Xd& c, Eigen::Matrix4Xd* gradient) const {
  const Impl& m = *impl_;
  if (c.cols() != m.num_points || !c.allFinite()) {
    ThrowFieldError("control_points (count)", c.cols(),
                    "must be " + std::to_string(m.num_points) + " finite points");
  }
  const int N = static_cast<int>(m.starts.size());
  if (gradient != nullptr) *gradient = Eigen::Matrix4Xd::Zero(4, c.cols());

  if (m.options.method == InformationMethod::kDeterministic) {
    const std::vector<int> columns = m.Columns();
    const int n_cols = static_cast<int>(columns.size());
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n_cols, n_cols);
    if (gradient == nullptr) {
      for (int n = 0; n < N; ++n) {
        const Eigen::MatrixXd O = m.WindowO(c, n, columns);
        A.noalias() += O.transpose() * m.W1 * O;
      }
      return EvaluateMetric(A, m.SelectionInColumns(), m.options.metric);
    }
    std::vector<Eigen::Matrix<LocalJet, Eigen::Dynamic, Eigen::Dynamic>> O_jets(N);
    std::vector<Eigen::MatrixXd> O_values(N);
    for (int n = 0; n < N; ++n) {
      O_jets[n] = m.WindowOJet(c, n, columns);
      O_values[n] = O_jets[n].unaryExpr([](const LocalJet& e) { return e.a; });
      A.noalias() += O_values[n].transpose() * m.W1 * O_values[n];
    }
    Eigen::MatrixXd G_bar;
    const double J = EvaluateMetric(A, m.SelectionInColumns(), m.options.metric, &G_bar);
    for (int n = 0; n < N; ++n) {
      m.AccumulateO(O_jets[n], 2.0 * m.W1 * O_values[n] * G_bar, n, gradient);
    }
    return J;
  }

  std::vector<std::vector<PartialRows>> partials;
  const std::vector<StochasticWindow> windows =
      m.StochasticWindows(c, gradient != nullptr ? &partials : nullptr);
  const Eigen::MatrixXd B = StochasticInformation(windows, m.P0, m.options.window);
  if (gradient == nullptr) return EvaluateMetric(B, m.selection, m.options.metric);
  Eigen::MatrixXd B_bar;
  const double J = EvaluateMetric(B, m.selection, m.options.metric, &B_bar);
  const StochasticAdjoint adjoint =
      StochasticInformationAdjoint(windows, m.P0, m.options.window, B_bar);
  const std::vector<int> columns = AllColumns(Vi::kTangentDim);
  for (int n = 0; n < N; ++n) {
    m.AccumulateO(m.WindowOJet(c, n, columns), adjoint.O[n], n, gradient);
    m.AccumulateTransition(c, n, adjoint.Phi[n].block<9, 15>(0, 0), partials[n], gradient);
  }
  return J;
}

}  // namespace oat::testing
