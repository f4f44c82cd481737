#include "oat/objective/trajectory_objective.h"

#include <Eigen/Cholesky>
#include <array>
#include <cmath>
#include <mutex>

#include "oat/common/jet.h"
#include "oat/common/limits.h"
#include "oat/model/imu_error_dynamics.h"
#include "oat/model/visual_inertial_model.h"
#include "oat/observability/imu_interval_filter.h"
#include "oat/observability/information.h"
#include "oat/observability/visual_inertial_observability.h"
#include "oat/observability/weights.h"

namespace oat {
namespace {

using Vi = VisualInertialModel;
using ViState = Eigen::Matrix<double, Vi::kStateDim, 1>;
using ViInput = Eigen::Matrix<double, Vi::kInputDim, 1>;
using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

/// Derivatives with respect to the flat outputs that shape the state and input at one time:
/// p (0–2), v (3–5), a (6–8), jerk (9–11), ψ (12), ψ̇ (13). The chain to the control points
/// is linear (the spline weights), so this keeps the jets small whatever the spline order.
constexpr int kFlatParams = 14;
using LocalJet = Jet<double, kFlatParams>;
/// Derivatives with respect to the flat outputs that shape F: a (0–2), jerk (3–5), ψ, ψ̇.
using FlatJet = Jet<double, 8>;

/// Cached spline weights of one sample time: derivative d of axis a is
/// Σ_j W(j, d) c(a, first + j).
struct SampleWeights {
  int first = 0;
  WeightMatrix W;
};

SampleWeights WeightsAt(const FlatTrajectory<double>::Spline& spline, double t, int max_d) {
  const BasisWeights w0 = spline.Weights(t, 0);
  SampleWeights s;
  s.first = w0.first;
  s.W.resize(spline.order(), max_d + 1);
  for (int d = 0; d <= max_d; ++d) s.W.col(d) = spline.Weights(t, d).weights;
  return s;
}

/// Flat outputs as doubles from cached weights.
FlatOutputDerivatives<double> FlatOutputs(const Eigen::Matrix4Xd& c, const SampleWeights& s,
                                          double t) {
  const int k = static_cast<int>(s.W.rows());
  const int num_d = static_cast<int>(s.W.cols());
  double d[4][5] = {};  // [axis][derivative], no heap
  for (int j = 0; j < k; ++j) {
    const auto point = c.col(s.first + j);
    for (int order = 0; order < num_d && order < 5; ++order) {
      const double w = s.W(j, order);
      for (int a = 0; a < 4; ++a) d[a][order] += w * point(a);
    }
  }
  FlatOutputDerivatives<double> y;
  y.t = t;
  y.p = Vec3(d[0][0], d[1][0], d[2][0]);
  y.v = Vec3(d[0][1], d[1][1], d[2][1]);
  y.a = Vec3(d[0][2], d[1][2], d[2][2]);
  y.j = Vec3(d[0][3], d[1][3], d[2][3]);
  y.s = Vec3(d[0][4], d[1][4], d[2][4]);
  y.yaw = d[kYaw][0];
  y.yaw_rate = d[kYaw][1];
  y.yaw_acceleration = d[kYaw][2];
  return y;
}

/// Only a, jerk, ψ and ψ̇ (what FlatAttitude reads; the rest zero) from cached weights with
/// derivatives 0 … 3: 40 products instead of FlatOutputs' 80, at every IMU step.
FlatOutputDerivatives<double> AttitudeOutputs(const Eigen::Matrix4Xd& c, const SampleWeights& s,
                                              double t) {
  const int k = static_cast<int>(s.W.rows());
  double a[3] = {}, j[3] = {}, yaw = 0.0, yaw_rate = 0.0;
  for (int i = 0; i < k; ++i) {
    const double* point = c.col(s.first + i).data();
    const double w2 = s.W(i, 2), w3 = s.W(i, 3);
    for (int axis = 0; axis < 3; ++axis) {
      a[axis] += w2 * point[axis];
      j[axis] += w3 * point[axis];
    }
    yaw += s.W(i, 0) * point[kYaw];
    yaw_rate += s.W(i, 1) * point[kYaw];
  }
  FlatOutputDerivatives<double> y;
  y.t = t;
  y.a = Vec3(a[0], a[1], a[2]);
  y.j = Vec3(j[0], j[1], j[2]);
  y.yaw = yaw;
  y.yaw_rate = yaw_rate;
  return y;
}

/// `y` with p, v, a, jerk, ψ, ψ̇ seeded as the 14 LocalJet variables.
FlatOutputDerivatives<LocalJet> SeededFlatOutputs(const FlatOutputDerivatives<double>& y) {
  FlatOutputDerivatives<LocalJet> r;
  r.t = y.t;
  for (int a = 0; a < 3; ++a) {
    r.p(a) = LocalJet::Variable(y.p(a), a, kFlatParams);
    r.v(a) = LocalJet::Variable(y.v(a), 3 + a, kFlatParams);
    r.a(a) = LocalJet::Variable(y.a(a), 6 + a, kFlatParams);
    r.j(a) = LocalJet::Variable(y.j(a), 9 + a, kFlatParams);
    r.s(a) = y.s(a);
  }
  r.yaw = LocalJet::Variable(y.yaw, 12, kFlatParams);
  r.yaw_rate = LocalJet::Variable(y.yaw_rate, 13, kFlatParams);
  r.yaw_acceleration = y.yaw_acceleration;
  return r;
}

/// Adds Σ_p g_p ∂y_p/∂c to `gradient`, for g over the 14 seeded flat outputs.
void ChainToControlPoints(const std::array<double, kFlatParams>& g, const SampleWeights& s,
                          double scale, Eigen::Matrix4Xd* gradient) {
  const int k = static_cast<int>(s.W.rows());
  for (int j = 0; j < k; ++j) {
    const int point = s.first + j;
    for (int a = 0; a < 3; ++a) {
      double sum = 0.0;
      for (int d = 0; d < 4 && d < s.W.cols(); ++d) sum += g[3 * d + a] * s.W(j, d);
      (*gradient)(a, point) += scale * sum;
    }
    (*gradient)(kYaw, point) += scale * (g[12] * s.W(j, 0) + g[13] * s.W(j, 1));
  }
}

/// `y` with a, jerk, ψ, ψ̇ seeded as the 8 FlatJet variables (all that R, ω and the specific
/// force depend on: the observability matrix and F).
FlatOutputDerivatives<FlatJet> SeededAttitudeOutputs(const FlatOutputDerivatives<double>& y) {
  FlatOutputDerivatives<FlatJet> r;
  r.t = y.t;
  for (int a = 0; a < 3; ++a) {
    r.p(a) = y.p(a);
    r.v(a) = y.v(a);
    r.s(a) = y.s(a);
    r.a(a) = FlatJet::Variable(y.a(a), a, 8);
    r.j(a) = FlatJet::Variable(y.j(a), 3 + a, 8);
  }
  r.yaw = FlatJet::Variable(y.yaw, 6, 8);
  r.yaw_rate = FlatJet::Variable(y.yaw_rate, 7, 8);
  r.yaw_acceleration = y.yaw_acceleration;
  return r;
}

/// Adds scale · Σ_p d_p ∂y_p/∂c for d over the 8 FlatJet variables (a, jerk: spline
/// derivatives 2 and 3 of x, y, z; ψ, ψ̇: derivatives 0 and 1 of the yaw).
void ChainAttitudeToControlPoints(const std::array<double, 8>& d, const SampleWeights& s,
                                  double scale, Eigen::Matrix4Xd* gradient) {
  const int k = static_cast<int>(s.W.rows());
  for (int j = 0; j < k; ++j) {
    const int point = s.first + j;
    const double w0 = s.W(j, 0), w1 = s.W(j, 1), w2 = s.W(j, 2), w3 = s.W(j, 3);
    for (int a = 0; a < 3; ++a) (*gradient)(a, point) += scale * (d[a] * w2 + d[3 + a] * w3);
    (*gradient)(kYaw, point) += scale * (d[6] * w0 + d[7] * w1);
  }
}

/// The closed-form observability matrix at a flat state (zero nominal biases).
/// `blocks`: the tangent blocks to fill (VisualInertialObservabilityMatrix), all by default.
template <typename T>
VisualInertialO<T> ClosedFormO(const FlatState<T>& x, const sensor::RigidTransform& T_IC, int order,
                               unsigned blocks = 0x7F) {
  return VisualInertialObservabilityMatrix<T>(x.R_WI, x.q_WI, x.omega_I, x.a_m, T_IC.p, T_IC.q,
                                              order, blocks);
}

/// The tangent blocks that hold `columns`.
unsigned BlocksOf(const std::vector<int>& columns) {
  unsigned blocks = 0;
  for (const int c : columns) blocks |= 1u << (c / 3);
  return blocks;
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

/// Rows p, θ, v of the window transition over columns p, θ, v, b_g, b_a (tangent indices
/// 0 … 14). The remaining rows are those of the identity and the extrinsic columns are
/// untouched, because F has no non-zero entry there (oat/model/imu_error_dynamics.h).
using TransitionBlock =
    Eigen::Matrix<double, ImuErrorDynamics<double>::kMovingRows, ImuErrorDynamics<double>::kDim>;

/// Rows θ of a partial transition product (what the reverse pass reads of it).
using PartialRows = Eigen::Matrix<double, 3, ImuErrorDynamics<double>::kDim>;

Eigen::MatrixXd FullTransition(const TransitionBlock& T) {
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(21, 21);
  Phi.block<9, 15>(0, 0) = T;
  return Phi;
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
    for (const StateBlock& b : Vi::kBlocks) known = known || b.name == name;
    if (!known) {
      throw Error("selection: unknown block '" + name +
                  "' (p_WI, q_WI, v_W, b_g, b_a, p_IC, q_IC)");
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
  sensor::RigidTransform nominal;  // rig.T_IC_initial, normalised
  int num_points = 0;
  std::vector<double> starts;
  std::vector<SampleWeights> window_weights;            // at t̄_n, derivatives 0 … 4
  std::vector<std::vector<SampleWeights>> imu_weights;  // at t̄_n + kΔt, derivatives 0 … 3
  std::vector<Eigen::MatrixXd> W2;                      // per window
  Eigen::MatrixXd W1;
  Eigen::MatrixXd noise;  // G Q_c Gᵀ (constant, see header)
  Eigen::MatrixXd P0;
  std::vector<int> selection;                 // tangent indices
  double dt = 0.0;                            // IMU period
  std::unique_ptr<ImuIntervalFilter> filter;  // the stochastic recursion
  // The landmark model: its information per window, with each window's coefficients
  // (E2logCoefficients, or the IntervalCoefficients of the window's camera times).
  std::unique_ptr<LandmarkInformation> landmark_model;
  std::vector<Eigen::MatrixXd> landmark_coefficients;
  std::vector<double> landmark_scale;  // per window: the share of the N landmarks it starts

  // What one stochastic evaluation allocates, kept between calls: reallocating it at every
  // iterate cost the planners tens of thousands of page faults per plan. A call that finds
  // it in use (another thread evaluating the same objective) works in its own.
  struct Workspace {
    std::vector<ImuIntervalFilter::Window> windows;
    std::vector<std::vector<PartialRows>> partials;
    ImuIntervalFilter::Tape tape;
    ImuIntervalFilter::Adjoint adjoint;
  };
  mutable std::mutex workspace_mutex;
  mutable Workspace workspace;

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

  void CheckLayout(const Eigen::Matrix4Xd& c) const {
    if (c.cols() != num_points) {
      ThrowFieldError("control_points (count)", c.cols(),
                      "the objective was built for " + std::to_string(num_points));
    }
    if (!c.allFinite()) throw Error("control_points: must be finite numbers");
  }

  // Window quantities for the value.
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

  // Φ_n's block, and in `partials` the θ rows of the partial products before each step (all
  // the reverse pass reads). The written-out path takes R, ω, c from FlatAttitude, the
  // reference from FlatnessMap.
  template <bool kWrittenOut = true>
  TransitionBlock WindowTransition(const Eigen::Matrix4Xd& c, int n,
                                   std::vector<PartialRows>* partials) const {
    TransitionBlock T = TransitionBlock::Zero();
    T.leftCols<9>().setIdentity();
    const std::vector<SampleWeights>& steps = imu_weights[n];
    if (partials != nullptr) partials->resize(steps.size());
    for (size_t k = 0; k < steps.size(); ++k) {
      if (partials != nullptr) (*partials)[k] = T.middleRows<3>(3);
      const double t = starts[n] + static_cast<double>(k) * dt;
      if constexpr (kWrittenOut) {
        const FlatAttitude x(AttitudeOutputs(c, steps[k], t));
        ImuErrorDynamics<double>(x.R(), x.omega(), Vec3(0.0, 0.0, x.thrust())).EulerStep(dt, &T);
      } else {
        const FlatState<double> x =
            FlatnessMap(FlatOutputs(c, steps[k], t), AngularAcceleration::kSkip);
        ImuErrorDynamics<double>(x.R_WI, x.omega_I, x.a_m).EulerStep(dt, &T);
      }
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
          WindowTransition<false>(c, static_cast<int>(n), partials ? &(*partials)[n] : nullptr));
      windows[n].noise = noise;
      windows[n].O = WindowO(c, static_cast<int>(n), columns);
      windows[n].W2 = W2[n];
    }
    return windows;
  }

  // The closed-form path (docs/math.md §2, §5): written-out O and the structured filter.
  FlatState<double> WindowState(const Eigen::Matrix4Xd& c, int n) const {
    return FlatnessMap(FlatOutputs(c, window_weights[n], starts[n]), AngularAcceleration::kSkip);
  }
  VisualInertialO<FlatJet> WindowOJetClosedForm(const Eigen::Matrix4Xd& c, int n,
                                                unsigned blocks = 0x7F) const {
    return ClosedFormO(
        FlatnessMap(SeededAttitudeOutputs(FlatOutputs(c, window_weights[n], starts[n])),
                    AngularAcceleration::kSkip),
        nominal, options.order, blocks);
  }
  // Adds ⟨Ō, dO/dc⟩ for window n, Ō over the given columns of O.
  void AccumulateClosedFormO(const VisualInertialO<FlatJet>& O, const Eigen::MatrixXd& O_bar,
                             const std::vector<int>& columns, int n,
                             Eigen::Matrix4Xd* gradient) const {
    std::array<double, 8> d{};
    for (size_t k = 0; k < columns.size(); ++k) {
      for (Eigen::Index r = 0; r < O.rows(); ++r) {
        const FlatJet& o = O(r, columns[k]);
        const double w = O_bar(r, static_cast<Eigen::Index>(k));
        for (int p = 0; p < o.n; ++p) d[p] += w * o.v[p];
      }
    }
    ChainAttitudeToControlPoints(d, window_weights[n], 1.0, gradient);
  }
  // Fills *windows (and *partials), reusing their storage: the pose model's O_n, or the
  // landmark model's information increment I_n.
  void FilterWindows(const Eigen::Matrix4Xd& c, std::vector<ImuIntervalFilter::Window>* windows,
                     std::vector<std::vector<PartialRows>>* partials) const {
    windows->resize(starts.size());
    if (partials != nullptr) partials->resize(starts.size());
    for (size_t n = 0; n < starts.size(); ++n) {
      const int i = static_cast<int>(n);
      (*windows)[n].T = WindowTransition(c, i, partials ? &(*partials)[n] : nullptr);
      if (landmark_model) {
        (*windows)[n].O_n.resize(0, Vi::kTangentDim);
        (*windows)[n].information = LandmarkWindow(c, i);
      } else {
        (*windows)[n].O_n = ClosedFormO(WindowState(c, i), nominal, options.order);
      }
    }
  }

  // The landmark model (docs/math.md §13): I_n from the flat state at the window start, and
  // its reverse through the flatness map's jets.
  template <typename T>
  static LandmarkWindowState<T> LandmarkState(const FlatState<T>& x) {
    return {x.R_WI, x.v_W, x.omega_I, x.a_m};
  }
  Eigen::MatrixXd LandmarkWindow(const Eigen::Matrix4Xd& c, int n) const {
    return landmark_scale[n] *
           landmark_model->Window(LandmarkState(WindowState(c, n)), landmark_coefficients[n]);
  }
  // The 14 flat-output jets of a state without the position's three (which the landmark
  // information does not depend on): LandmarkJet variable i is LocalJet variable 3 + i.
  static LandmarkJet WithoutPosition(const LocalJet& x) {
    LandmarkJet y(x.a);
    if (x.n == 0) return y;
    y.n = kLandmarkJetSize;
    for (int i = 0; i < kLandmarkJetSize; ++i) y.v[i] = x.derivative(3 + i);
    return y;
  }
  void AccumulateLandmarkWindow(const Eigen::Matrix4Xd& c, int n, const Eigen::MatrixXd& I_bar,
                                Eigen::Matrix4Xd* gradient) const {
    const FlatState<LocalJet> x =
        FlatnessMap(SeededFlatOutputs(FlatOutputs(c, window_weights[n], starts[n])),
                    AngularAcceleration::kSkip);
    const auto drop = [](const LocalJet& e) { return WithoutPosition(e); };
    const LandmarkWindowState<LandmarkJet> state{x.R_WI.unaryExpr(drop), x.v_W.unaryExpr(drop),
                                                 x.omega_I.unaryExpr(drop), x.a_m.unaryExpr(drop)};
    const std::array<double, kLandmarkJetSize> g =
        landmark_model->Adjoint(state, landmark_coefficients[n], landmark_scale[n] * I_bar);
    std::array<double, kFlatParams> full{};
    for (int i = 0; i < kLandmarkJetSize; ++i) full[3 + i] = g[i];
    ChainToControlPoints(full, window_weights[n], 1.0, gradient);
  }
  // E²LOG on the landmark model: A_Ξ = Σ_n I_n (the stochastic one shares Evaluate's filter).
  double EvaluateLandmarkE2log(const Eigen::Matrix4Xd& c, Eigen::Matrix4Xd* gradient) const {
    const int N = static_cast<int>(starts.size());
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(21, 21);
    for (int n = 0; n < N; ++n) A += LandmarkWindow(c, n);
    if (gradient == nullptr) return EvaluateMetric(A, selection, options.metric);
    Eigen::MatrixXd G_bar;
    const double J = EvaluateMetric(A, selection, options.metric, &G_bar);
    for (int n = 0; n < N; ++n) AccumulateLandmarkWindow(c, n, G_bar, gradient);
    return J;
  }

  // Reverse through window n's transition product, contracting Φ̄ (given on its rows p, θ, v
  // over the IMU columns, all that F reaches) with dF/dc. With Ā_k = Λ_k R_kᵀ on F's varying
  // blocks and a_m = (0, 0, c), each step contributes
  //   ψ = Δt (−⟨Ā_θθ, [ω]×⟩ − ⟨Ā_vθ, R [a_m]×⟩ − ⟨Ā_v,ba, R⟩),
  // differentiated with respect to (a, jerk, ψ, ψ̇): on the written-out path by the reverse
  // pass of the flatness map (FlatAttitude) with
  //   ∂ψ/∂ω = −Δt vee(Ā_θθ − Ā_θθᵀ),  ∂ψ/∂R = Δt (Ā_vθ [a_m]× − Ā_v,ba),
  //   ∂ψ/∂c = −Δt (X₂₁ − X₁₂),  X = Rᵀ Ā_vθ;
  // on the reference path by jets through FlatnessMap.
  template <bool kWrittenOut = true>
  void AccumulateTransition(const Eigen::Matrix4Xd& c, int n, const TransitionBlock& Phi_bar,
                            const std::vector<PartialRows>& partials,
                            Eigen::Matrix4Xd* gradient) const {
    // Λ_k = (A_{K−1} ⋯ A_{k+1})ᵀ Φ̄ on rows p, θ, v. The step acts on Λ's rows, column by
    // column, and only its θ, b_g and b_a columns are read (Φ_{<k}'s θ rows vanish in the p, v
    // and b_a columns), so the written-out path keeps those 9; the reference keeps all 15.
    using Reduced = Eigen::Matrix<double, 9, 9>;
    Reduced reduced;
    TransitionBlock Lambda;
    if constexpr (kWrittenOut) {
      reduced << Phi_bar.middleCols<3>(3), Phi_bar.middleCols<6>(9);
    } else {
      Lambda = Phi_bar;
    }
    const std::vector<SampleWeights>& steps = imu_weights[n];
    for (size_t kk = steps.size(); kk-- > 0;) {
      const double t = starts[n] + static_cast<double>(kk) * dt;
      const SampleWeights& s = steps[kk];
      // R_k rows θ = partials[k]; R_k rows b_a are identity rows.
      const PartialRows& R_theta = partials[kk];
      Mat3 A_theta_theta, A_v_theta, A_v_ba;
      if constexpr (kWrittenOut) {
        Eigen::Matrix<double, 3, 6> R6;
        R6 << R_theta.middleCols<3>(3), R_theta.middleCols<3>(9);
        A_theta_theta = reduced.block<3, 6>(3, 0) * R6.transpose();
        A_v_theta = reduced.block<3, 6>(6, 0) * R6.transpose();
        A_v_ba = reduced.block<3, 3>(6, 6);
      } else {
        A_theta_theta = Lambda.middleRows<3>(3) * R_theta.transpose();
        A_v_theta = Lambda.middleRows<3>(6) * R_theta.transpose();
        A_v_ba = Lambda.block<3, 3>(6, 12);
      }
      std::array<double, 8> d;
      Mat3 R;
      Vec3 omega, accel;
      if constexpr (kWrittenOut) {
        const FlatAttitude x(AttitudeOutputs(c, s, t));
        R = x.R();
        omega = x.omega();
        accel = Vec3(0.0, 0.0, x.thrust());
        const Vec3 omega_bar(A_theta_theta(1, 2) - A_theta_theta(2, 1),
                             A_theta_theta(2, 0) - A_theta_theta(0, 2),
                             A_theta_theta(0, 1) - A_theta_theta(1, 0));
        const Mat3 X = R.transpose() * A_v_theta;
        d = x.Adjoint(A_v_theta * Skew<double>(accel) - A_v_ba, omega_bar, X(0, 1) - X(1, 0));
      } else {
        const FlatState<FlatJet> x =
            FlatnessMap(SeededAttitudeOutputs(FlatOutputs(c, s, t)), AngularAcceleration::kSkip);
        const FlatJet psi = ImuErrorDynamics<FlatJet>(x.R_WI, x.omega_I, x.a_m)
                                .InnerProductWithVaryingBlocks(A_theta_theta, A_v_theta, A_v_ba);
        for (int p = 0; p < 8; ++p) d[p] = psi.derivative(p);
        R = x.R_WI.unaryExpr([](const FlatJet& e) { return e.a; });
        omega = Vec3(x.omega_I(0).a, x.omega_I(1).a, x.omega_I(2).a);
        accel = Vec3(x.a_m(0).a, x.a_m(1).a, x.a_m(2).a);
      }
      ChainAttitudeToControlPoints(d, s, dt, gradient);
      // Λ_{k−1} = A_kᵀ Λ_k with F_k at the double values.
      const ImuErrorDynamics<double> dynamics(R, omega, accel);
      if constexpr (kWrittenOut) {
        dynamics.EulerStepTranspose(dt, &reduced);
      } else {
        dynamics.EulerStepTranspose(dt, &Lambda);
      }
    }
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
  const sensor::RigidTransform& nominal = rig.T_IC_initial;
  if (!(nominal.p.norm() < 1e6)) {
    throw Error("observability rig: extrinsics.initial.p_IC = (" + ToString(nominal.p.transpose()) +
                "): must be finite and within 1e6 m");
  }
  m.nominal = nominal;
  m.nominal.q.normalize();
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
    const StateBlock& b = FindBlock(Vi::kBlocks, name);
    for (int i = 0; i < b.tangent_size; ++i) m.selection.push_back(b.tangent_offset + i);
  }
  const auto& spline = layout.spline();
  for (const double t : m.starts) m.window_weights.push_back(WeightsAt(spline, t, 4));

  Eigen::MatrixXd Lambda = Eigen::MatrixXd::Identity(Vi::kOutputDim, Vi::kOutputDim);
  if (m.options.weight_by_measurement_noise) {
    const double sp = rig.pose_position_noise;
    const double sq = 0.5 * rig.pose_orientation_noise;
    Lambda.topLeftCorner<3, 3>() /= sp * sp;
    Lambda.bottomRightCorner<4, 4>() /= sq * sq;
  }
  m.W1 = KroneckerWeight(E2logCoefficients(m.options.order, m.options.window), Lambda);

  const bool landmarks = m.options.model == ObservationModel::kLandmarks;
  if (landmarks) {
    try {
      m.landmark_model =
          std::make_unique<LandmarkInformation>(rig, m.options.landmarks, m.options.order);
    } catch (const Error& e) {
      throw Error(std::string("observability rig: ") + e.what());
    }
  }
  // A landmark is tracked for L from its window's start, to the trajectory's end at most.
  const double track = landmarks && m.options.landmarks.track_length > 0.0
                           ? m.options.landmarks.track_length
                           : m.options.window;
  const double end = layout.duration();  // relative to t0
  const auto track_of = [&](size_t n) {
    return std::min(track, end - static_cast<double>(n) * m.options.window);
  };
  if (landmarks && m.options.method == InformationMethod::kDeterministic) {
    for (size_t n = 0; n < m.starts.size(); ++n) {
      m.landmark_coefficients.push_back(E2logCoefficients(m.options.order, track_of(n)));
      m.landmark_scale.push_back(m.options.window / track);  // N per unit time
    }
  }
  if (m.options.method == InformationMethod::kStochastic) {
    m.dt = 1.0 / rig.imu_rate;
    const int steps = static_cast<int>(std::round(m.options.window * rig.imu_rate));
    m.imu_weights.resize(m.starts.size());
    for (size_t n = 0; n < m.starts.size(); ++n) {
      for (int k = 0; k < steps; ++k) {
        m.imu_weights[n].push_back(WeightsAt(spline, m.starts[n] + k * m.dt, 3));
      }
      const int i = static_cast<int>(n);
      const std::vector<double> offsets = MeasurementOffsets(rig.camera_rate, i, m.options.window);
      if (landmarks) {
        // N landmarks per frame: the window's frames over an (uncut) track's.
        const double per_track = static_cast<double>(
            MeasurementOffsets(rig.camera_rate, i, m.options.window, track).size());
        m.landmark_scale.push_back(per_track > 0.0 ? static_cast<double>(offsets.size()) / per_track
                                                   : 0.0);
        m.landmark_coefficients.push_back(IntervalCoefficients(
            m.options.order,
            MeasurementOffsets(rig.camera_rate, i, m.options.window, track_of(n))));
        m.W2.emplace_back(0, 0);  // no pose term: the landmark information instead
      } else {
        m.W2.push_back(KroneckerWeight(IntervalCoefficients(m.options.order, offsets), Lambda));
      }
    }
    m.noise = Eigen::MatrixXd::Zero(21, 21);
    m.noise.diagonal().head<ImuErrorDynamics<double>::kDim>() = ImuNoiseIntensity(rig.imu_noise);
    const Eigen::Matrix<double, 21, 1> sigma = prior.WithExtrinsics(rig);
    m.P0 = sigma.array().square().matrix().asDiagonal();
    m.filter = std::make_unique<ImuIntervalFilter>(
        sigma, m.noise.diagonal().head<ImuErrorDynamics<double>::kDim>(), m.options.window, m.W2);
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
  const int N = static_cast<int>(m.starts.size());
  if (gradient != nullptr) *gradient = Eigen::Matrix4Xd::Zero(4, c.cols());
  if (m.landmark_model && m.options.method == InformationMethod::kDeterministic) {
    return m.EvaluateLandmarkE2log(c, gradient);
  }

  if (m.options.method == InformationMethod::kDeterministic) {
    const std::vector<int> columns = m.Columns();
    const unsigned blocks = BlocksOf(columns);
    const int n_cols = static_cast<int>(columns.size());
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n_cols, n_cols);
    // With the gradient, two passes, so that no window's jets are kept: O in doubles for A_Ξ
    // and Ḡ, then O with its flat-output derivatives, contracted at once.
    std::vector<Eigen::MatrixXd> O_values(gradient != nullptr ? N : 0);
    for (int n = 0; n < N; ++n) {
      Eigen::MatrixXd O =
          ClosedFormO(m.WindowState(c, n), m.nominal, m.options.order, blocks)(Eigen::all, columns);
      A.noalias() += O.transpose() * m.W1 * O;
      if (gradient != nullptr) O_values[n] = std::move(O);
    }
    if (gradient == nullptr) return EvaluateMetric(A, m.SelectionInColumns(), m.options.metric);
    Eigen::MatrixXd G_bar;
    const double J = EvaluateMetric(A, m.SelectionInColumns(), m.options.metric, &G_bar);
    for (int n = 0; n < N; ++n) {
      m.AccumulateClosedFormO(m.WindowOJetClosedForm(c, n, blocks),
                              2.0 * m.W1 * O_values[n] * G_bar, columns, n, gradient);
    }
    return J;
  }

  const std::unique_lock<std::mutex> lock(m.workspace_mutex, std::try_to_lock);
  Impl::Workspace own;
  Impl::Workspace& w = lock.owns_lock() ? m.workspace : own;
  const std::vector<ImuIntervalFilter::Window>& windows = w.windows;
  m.FilterWindows(c, &w.windows, gradient != nullptr ? &w.partials : nullptr);
  const Eigen::MatrixXd B =
      m.filter->Information(windows, nullptr, gradient != nullptr ? &w.tape : nullptr);
  if (gradient == nullptr) return EvaluateMetric(B, m.selection, m.options.metric);
  Eigen::MatrixXd B_bar;
  const double J = EvaluateMetric(B, m.selection, m.options.metric, &B_bar);
  m.filter->Backward(windows, w.tape, B_bar, &w.adjoint);
  const ImuIntervalFilter::Adjoint& adjoint = w.adjoint;
  const std::vector<std::vector<PartialRows>>& partials = w.partials;
  const std::vector<int> columns = AllColumns(Vi::kTangentDim);
  for (int n = 0; n < N; ++n) {
    if (m.landmark_model) {
      m.AccumulateLandmarkWindow(c, n, Eigen::MatrixXd(adjoint.information[n]), gradient);
    } else {
      m.AccumulateClosedFormO(m.WindowOJetClosedForm(c, n), adjoint.O_n[n], columns, n, gradient);
    }
    m.AccumulateTransition(c, n, adjoint.T[n], partials[n], gradient);
  }
  return J;
}

double ObservabilityObjective::EvaluateReference(const Eigen::Matrix4Xd& c,
                                                 Eigen::Matrix4Xd* gradient) const {
  const Impl& m = *impl_;
  m.CheckLayout(c);
  if (m.landmark_model) {
    throw Error("EvaluateReference: the pose model only (model: landmarks has no reference path)");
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
    m.AccumulateTransition<false>(c, n, adjoint.Phi[n].block<9, 15>(0, 0), partials[n], gradient);
  }
  return J;
}

InformationReport ObservabilityObjective::Report(const Eigen::Matrix4Xd& c) const {
  const Impl& m = *impl_;
  m.CheckLayout(c);
  InformationReport report;
  report.window_starts = m.starts;
  report.selection = m.selection;
  if (m.landmark_model && m.options.method == InformationMethod::kDeterministic) {
    report.information = Eigen::MatrixXd::Zero(21, 21);
    for (int n = 0; n < static_cast<int>(m.starts.size()); ++n) {
      report.per_window.push_back(m.LandmarkWindow(c, n));
      report.information += report.per_window.back();
    }
  } else if (m.options.method == InformationMethod::kDeterministic) {
    report.information = Eigen::MatrixXd::Zero(21, 21);
    for (int n = 0; n < static_cast<int>(m.starts.size()); ++n) {
      const Eigen::MatrixXd O = ClosedFormO(m.WindowState(c, n), m.nominal, m.options.order);
      report.per_window.push_back(O.transpose() * m.W1 * O);
      report.information += report.per_window.back();
    }
  } else {
    std::vector<ImuIntervalFilter::Window> windows;
    m.FilterWindows(c, &windows, nullptr);
    report.information = m.filter->Information(windows, &report.per_window);
  }
  report.metric = EvaluateMetric(report.information, m.selection, m.options.metric);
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
