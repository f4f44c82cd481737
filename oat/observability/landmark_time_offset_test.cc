// The camera–IMU time offset t_d in the landmark model (landmark_information.h; docs/math.md
// §13): O's t_d column against the generic Taylor-mode O of a model whose measurement is taken
// at t + t_d, against the generic Lie derivatives L^{i+1}, and against central differences of
// the pixels' Lie derivatives along the exact flow; the adjoint against central differences;
// and which motions leave t_d unseen.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>

#include "oat/common/constants.h"
#include "oat/common/so3.h"
#include "oat/common/test_jacobian.h"
#include "oat/model/stereo_landmark_model.h"
#include "oat/model/visual_inertial_model.h"
#include "oat/observability/landmark_information.h"
#include "oat/observability/lie_derivatives.h"
#include "oat/observability/observability_matrix.h"
#include "oat/observability/test_landmarks.h"
#include "oat/observability/weights.h"

namespace oat {
namespace {

using testing::landmark::GenericInput;
using testing::landmark::GenericModel;
using testing::landmark::GenericState;
using testing::landmark::Motion;
using testing::landmark::Rig;

constexpr int kTd = 21;  // the t_d column of O and of I_n

// StereoLandmarkModel with t_d as a state coordinate (ṫ_d = 0) between q_IC and the landmark,
// whose measurement is taken at t + t_d: the pixels of the state flowed by t_d along the
// constant-input dynamics, h(φ_{t_d}(z)). The flow enters to first order, z + t_d f(z, u),
// which is all of it that O sees: O holds first derivatives at the nominal t_d = 0. The
// measurement needs the input, so the model carries it (and Dynamics is only called with it).
struct TimeShiftedStereoLandmarkModel {
  static constexpr int kStateDim = 27;
  static constexpr int kTangentDim = 25;
  static constexpr int kInputDim = 6;
  static constexpr int kOutputDim = 4;
  static constexpr int kNoiseDim = 12;
  static constexpr int kTimeOffset = 23;  // state offset of t_d; the landmark follows

  static constexpr std::array<StateBlock, 9> kBlocks{
      EuclideanBlock("p_WI", 0, 0, 3),      QuaternionBlock("q_WI", 3, 3),
      EuclideanBlock("v_W", 7, 6, 3),       EuclideanBlock("b_g", 10, 9, 3),
      EuclideanBlock("b_a", 13, 12, 3),     EuclideanBlock("p_IC", 16, 15, 3),
      QuaternionBlock("q_IC", 19, 18),      EuclideanBlock("t_d", kTimeOffset, kTd, 1),
      EuclideanBlock("landmark", 24, 22, 3)};

  StereoLandmarkModel stereo;
  Eigen::Matrix<double, 6, 1> input;

  template <typename T>
  Eigen::Matrix<T, kStateDim, 1> Dynamics(const Eigen::Matrix<T, kStateDim, 1>& z,
                                          const Eigen::Matrix<T, kInputDim, 1>& u) const {
    Eigen::Matrix<T, kStateDim, 1> z_dot = Eigen::Matrix<T, kStateDim, 1>::Constant(T(0.0));
    z_dot.template head<23>() = VisualInertialModel{}.Dynamics<T>(z.template head<23>(), u);
    return z_dot;
  }

  template <typename T>
  Eigen::Matrix<T, kOutputDim, 1> Measurement(const Eigen::Matrix<T, kStateDim, 1>& z) const {
    Eigen::Matrix<T, 26, 1> y;
    y.template head<23>() = z.template head<23>();
    y.template tail<3>() = z.template tail<3>();
    Eigen::Matrix<T, kInputDim, 1> u;
    for (int i = 0; i < kInputDim; ++i) u(i) = T(input(i));
    const Eigen::Matrix<T, 26, 1> f = stereo.Dynamics<T>(y, u);
    const T t_d = z(kTimeOffset);
    for (int i = 0; i < 26; ++i) y(i) += t_d * f(i);
    return stereo.Measurement<T>(y);
  }
};

static_assert(SystemModel<TimeShiftedStereoLandmarkModel>);

TimeShiftedStereoLandmarkModel TimeShiftedModel(const sensor::Calibration& rig,
                                                const LandmarkWindowState<double>& x) {
  TimeShiftedStereoLandmarkModel model;
  model.stereo = GenericModel(rig);
  model.input = GenericInput(x);
  return model;
}

Eigen::Matrix<double, 27, 1> TimeShiftedState(const Eigen::Matrix<double, 26, 1>& z) {
  Eigen::Matrix<double, 27, 1> out;
  out << z.head<23>(), 0.0, z.tail<3>();
  return out;
}

// The exact flow of StereoLandmarkModel under constant input, by RK4 (its error, O(τ⁵) per
// step, is far below the central differences' at the steps used here).
Eigen::Matrix<double, 26, 1> Flow(const StereoLandmarkModel& model,
                                  const Eigen::Matrix<double, 26, 1>& z0,
                                  const Eigen::Matrix<double, 6, 1>& u, double tau) {
  constexpr int kSteps = 8;
  const double h = tau / kSteps;
  Eigen::Matrix<double, 26, 1> z = z0;
  for (int s = 0; s < kSteps; ++s) {
    const auto f = [&](const Eigen::Matrix<double, 26, 1>& y) {
      return Eigen::Matrix<double, 26, 1>(model.Dynamics<double>(y, u));
    };
    const Eigen::Matrix<double, 26, 1> k1 = f(z);
    const Eigen::Matrix<double, 26, 1> k2 = f(z + 0.5 * h * k1);
    const Eigen::Matrix<double, 26, 1> k3 = f(z + 0.5 * h * k2);
    const Eigen::Matrix<double, 26, 1> k4 = f(z + h * k3);
    z += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    z.segment<4>(3).normalize();
  }
  return z;
}

// L⁰ … L^order of the pixels at z, stacked as O's rows (i·4 + output).
Eigen::VectorXd StackedLieDerivatives(const StereoLandmarkModel& model,
                                      const Eigen::Matrix<double, 26, 1>& z,
                                      const Eigen::Matrix<double, 6, 1>& u, int order) {
  LieMatrix<StereoLandmarkModel, double> L;
  GenericLieDerivatives(model, z, u, order, &L);
  Eigen::VectorXd stacked(4 * (order + 1));
  for (int i = 0; i <= order; ++i) stacked.segment<4>(4 * i) = L.col(i);
  return stacked;
}

const std::array<Eigen::Vector3d, 3> kLandmarks{
    Eigen::Vector3d(0.8, -0.5, 6.0), Eigen::Vector3d(-2.5, 1.2, 5.2), Eigen::Vector3d(0, 0, 7)};

// (a) The whole O with t_d against the generic Taylor-mode O of the time-shifted model.
TEST(LandmarkTimeOffset, ObservabilityMatchesGenericTaylorModeOfTheTimeShiftedModel) {
  const sensor::Calibration rig = Rig();
  const LandmarkWindowState<double> x = Motion();
  const TimeShiftedStereoLandmarkModel model = TimeShiftedModel(rig, x);
  for (const Eigen::Vector3d& p_C : kLandmarks) {
    const Eigen::Matrix<double, 27, 1> z = TimeShiftedState(GenericState(x, rig.T_IC_initial, p_C));
    for (int order = 0; order <= kMaxLieOrder; ++order) {
      const Eigen::MatrixXd generic = ObservabilityMatrix(model, z, GenericInput(x), order);
      const Eigen::MatrixXd written = LandmarkObservabilityMatrixWithTimeOffset<double>(
          x, p_C, rig.T_IC_initial, rig.camera, rig.baseline, order);
      ASSERT_EQ(written.rows(), 4 * (order + 1));
      ASSERT_EQ(written.cols(), 25);
      EXPECT_LE((written - generic).norm(), 1e-10 * generic.norm())
          << "order " << order << ", landmark " << p_C.transpose();
      EXPECT_LE((written.col(kTd) - generic.col(kTd)).norm(), 1e-10 * generic.col(kTd).norm())
          << "order " << order << ", landmark " << p_C.transpose();
      EXPECT_GT(generic.col(kTd).norm(), 1e-3 * generic.norm());
    }
  }
}

// The t_d column's order-i rows are the pixels' L^{i+1}, from the generic Taylor-mode Lie
// derivatives one order higher (so up to r = 3 here; order 4 is covered by (a) and (b)).
TEST(LandmarkTimeOffset, ColumnIsTheNextLieDerivativeOfThePixels) {
  const sensor::Calibration rig = Rig();
  const LandmarkWindowState<double> x = Motion();
  const StereoLandmarkModel model = GenericModel(rig);
  for (const Eigen::Vector3d& p_C : kLandmarks) {
    const Eigen::Matrix<double, 26, 1> z = GenericState(x, rig.T_IC_initial, p_C);
    for (int order = 0; order < kMaxLieOrder; ++order) {
      const Eigen::VectorXd L = StackedLieDerivatives(model, z, GenericInput(x), order + 1);
      const Eigen::VectorXd column = LandmarkObservabilityMatrixWithTimeOffset<double>(
                                         x, p_C, rig.T_IC_initial, rig.camera, rig.baseline, order)
                                         .col(kTd);
      EXPECT_LE((column - L.tail(column.size())).norm(), 1e-10 * L.tail(column.size()).norm())
          << "order " << order << ", landmark " << p_C.transpose();
    }
  }
}

// (b) The t_d column against central differences of L⁰ … L^r along the exact flow: the pixels
// of a frame taken t_d later are those of the state flowed by t_d.
TEST(LandmarkTimeOffset, ColumnMatchesCentralDifferencesAlongTheFlow) {
  const sensor::Calibration rig = Rig();
  const LandmarkWindowState<double> x = Motion();
  const StereoLandmarkModel model = GenericModel(rig);
  const Eigen::Matrix<double, 6, 1> u = GenericInput(x);
  for (const Eigen::Vector3d& p_C : kLandmarks) {
    const Eigen::Matrix<double, 26, 1> z = GenericState(x, rig.T_IC_initial, p_C);
    for (int order = 0; order <= kMaxLieOrder; ++order) {
      const Eigen::VectorXd column = LandmarkObservabilityMatrixWithTimeOffset<double>(
                                         x, p_C, rig.T_IC_initial, rig.camera, rig.baseline, order)
                                         .col(kTd);
      const auto shifted = [&](double t_d) {
        return StackedLieDerivatives(model, Flow(model, z, u, t_d), u, order);
      };
      EXPECT_TRUE(testing::JacobiansAgree(column, testing::NumericDerivative(shifted, 0.0),
                                          {.absolute = 1e-7 * column.norm(), .relative = 1e-6}))
          << "order " << order << ", landmark " << p_C.transpose();
    }
  }
}

// The other columns are O without t_d, bit for bit; without `time_offset` the information is
// the default's, bit for bit; with it, its δz block is the same Schur complement.
TEST(LandmarkTimeOffset, LeavesTheModelWithoutItUnchanged) {
  const sensor::Calibration rig = Rig();
  const LandmarkWindowState<double> x = Motion();
  for (int order = 0; order <= kMaxLieOrder; ++order) {
    const Eigen::MatrixXd O = LandmarkObservabilityMatrix<double>(
        x, kLandmarks[0], rig.T_IC_initial, rig.camera, rig.baseline, order);
    const Eigen::MatrixXd O_td = LandmarkObservabilityMatrixWithTimeOffset<double>(
        x, kLandmarks[0], rig.T_IC_initial, rig.camera, rig.baseline, order);
    EXPECT_EQ(O_td.leftCols(21), O.leftCols(21));
    EXPECT_EQ(O_td.rightCols(3), O.rightCols(3));
  }
  const LandmarkModelOptions options;
  const LandmarkInformation by_default(rig, options, 2);
  const LandmarkInformation without(rig, options, 2, false);
  const LandmarkInformation with(rig, options, 2, true);
  EXPECT_EQ(by_default.state_dim(), 21);
  EXPECT_EQ(with.state_dim(), 22);
  const Eigen::MatrixXd C = IntervalCoefficients(2, {0.0, 0.1});
  const Eigen::MatrixXd I = by_default.Window(x, C);
  ASSERT_EQ(I.rows(), 21);
  EXPECT_EQ(without.Window(x, C), I);
  const Eigen::MatrixXd I_td = with.Window(x, C);
  ASSERT_EQ(I_td.rows(), 22);
  ASSERT_EQ(I_td.cols(), 22);
  EXPECT_LE((I_td.topLeftCorner<21, 21>() - I).norm(), 1e-12 * I.norm());
  EXPECT_LE((I_td - I_td.transpose()).norm(), 1e-14 * I_td.norm());
  EXPECT_GT(I_td(kTd, kTd), 0.0);

  LandmarkWindowState<LandmarkJet> x_jet;
  x_jet.R_WI = x.R_WI.cast<LandmarkJet>();
  x_jet.omega = x.omega.cast<LandmarkJet>();
  x_jet.accel = x.accel.cast<LandmarkJet>();
  for (int i = 0; i < 3; ++i) x_jet.v_W(i) = LandmarkJet::Variable(x.v_W(i), i, 3);
  Eigen::MatrixXd I_bar = Eigen::MatrixXd::Random(21, 21);
  I_bar = (I_bar + I_bar.transpose()).eval();
  EXPECT_EQ(without.Adjoint(x_jet, C, I_bar), by_default.Adjoint(x_jet, C, I_bar));
  // Ī without t_d's row and column: the same gradient.
  Eigen::MatrixXd I_bar_td = Eigen::MatrixXd::Zero(22, 22);
  I_bar_td.topLeftCorner<21, 21>() = I_bar;
  const std::array<double, kLandmarkJetSize> g = by_default.Adjoint(x_jet, C, I_bar);
  const std::array<double, kLandmarkJetSize> g_td = with.Adjoint(x_jet, C, I_bar_td);
  for (int p = 0; p < 3; ++p) EXPECT_NEAR(g_td[p], g[p], 1e-10 * std::abs(g[p]));
  EXPECT_THROW(with.Adjoint(x_jet, C, I_bar), Error);
  EXPECT_THROW(by_default.Adjoint(x_jet, C, I_bar_td), Error);
}

// (c) The adjoint with t_d against central differences of ⟨Ī, I_n⟩ over R_WI, v, ω̂, â: for
// a generic Ī, and for one that sees only t_d's row and column (the new entries alone).
TEST(LandmarkTimeOffset, AdjointMatchesCentralDifferences) {
  const sensor::Calibration rig = Rig();
  const LandmarkInformation model(rig, LandmarkModelOptions{}, 2, true);
  const LandmarkWindowState<double> x0 = Motion();
  const Eigen::MatrixXd C = IntervalCoefficients(2, {0.0, 0.1});
  Eigen::MatrixXd generic = Eigen::MatrixXd::Random(22, 22);
  generic = (generic + generic.transpose()).eval();
  Eigen::MatrixXd td_only = Eigen::MatrixXd::Zero(22, 22);
  td_only.row(kTd) = generic.row(kTd);
  td_only.col(kTd) = generic.col(kTd);
  // 12 parameters: a rotation φ of R_WI, and v, ω, â.
  const auto state = [&](const auto& params) {
    using T = std::decay_t<decltype(params(0))>;
    LandmarkWindowState<T> x;
    const Eigen::Matrix<T, 3, 1> phi = params.template segment<3>(0);
    x.R_WI = x0.R_WI.cast<T>() * QuaternionExp<T>(phi).toRotationMatrix();
    x.v_W = x0.v_W.cast<T>() + params.template segment<3>(3);
    x.omega = x0.omega.cast<T>() + params.template segment<3>(6);
    x.accel = x0.accel.cast<T>() + params.template segment<3>(9);
    return x;
  };
  for (const Eigen::MatrixXd& I_bar : {generic, td_only}) {
    // Two passes of 6 parameters each (a jet carries up to 11).
    Eigen::Matrix<double, 1, 12> analytic;
    for (int pass = 0; pass < 2; ++pass) {
      Eigen::Matrix<LandmarkJet, 12, 1> seeded;
      for (int p = 0; p < 12; ++p) {
        seeded(p) = p / 6 == pass ? LandmarkJet::Variable(0.0, p % 6, 6) : LandmarkJet(0.0);
      }
      const std::array<double, kLandmarkJetSize> g = model.Adjoint(state(seeded), C, I_bar);
      for (int p = 0; p < 6; ++p) analytic(6 * pass + p) = g[p];
      for (int p = 6; p < kLandmarkJetSize; ++p) EXPECT_EQ(g[p], 0.0);
    }
    const auto f = [&](const Eigen::Matrix<double, 12, 1>& params) {
      return (I_bar.cwiseProduct(model.Window(state(params), C))).sum();
    };
    EXPECT_GT(analytic.norm(), 0.0);
    EXPECT_TRUE(testing::CheckJacobian(f, Eigen::Matrix<double, 12, 1>::Zero().eval(), analytic,
                                       {.absolute = 1e-6 * analytic.norm(), .relative = 1e-5}));
  }
}

// Within one window a time shift of the images is a shift of the state along its flow:
// [δz, t_d] = [−f, 1] is null in O (the generic model's: independent of the written-out
// column) and in I_n, in any motion.
TEST(LandmarkTimeOffset, EachWindowCannotTellTheOffsetFromTheFlow) {
  const sensor::Calibration rig = Rig();
  const LandmarkWindowState<double> x = Motion();
  const TimeShiftedStereoLandmarkModel generic = TimeShiftedModel(rig, x);
  const Eigen::Matrix<double, 9, 1> f = LandmarkFlowTangent(x);
  Eigen::Matrix<double, 25, 1> n = Eigen::Matrix<double, 25, 1>::Zero();
  n.head<9>() = -f;
  n(kTd) = 1.0;
  const Eigen::MatrixXd O = ObservabilityMatrix(
      generic, TimeShiftedState(GenericState(x, rig.T_IC_initial, kLandmarks[0])), GenericInput(x),
      3);
  EXPECT_LE((O * n).norm(), 1e-10 * O.norm() * n.norm());
  EXPECT_GT(O.col(kTd).norm(), 1e-3 * O.norm());
  const LandmarkInformation model(rig, LandmarkModelOptions{}, 2, true);
  const Eigen::MatrixXd I = model.Window(x, E2logCoefficients(2, 0.2));
  EXPECT_LE((I * n.head<22>()).norm(), 1e-9 * I.norm() * n.norm());
}

// (d) The information on t_d that the landmarks give (I_n's t_d entry, the landmarks
// marginalised) vanishes where a time shift is a position shift, which the unknown landmarks
// absorb (δp = δℓ = t is null): in a hover (the pixels do not move: f = 0) and at constant
// velocity without rotation (f = (v, 0, 0), a shift along v); also spinning about gravity in a
// hover (f = (0, ω, 0), a yaw: null with the landmarks). Turning about a tilted axis, or
// accelerating, moves the pixels in ways no landmark position reproduces. Without a landmark
// prior the absorption is exact; with σ_ℓ each absorbing landmark shift δℓ costs σ_ℓ⁻² |δℓ|²,
// at constant velocity δℓ = v for every landmark: I_td,td = N σ_ℓ⁻² |v|².
TEST(LandmarkTimeOffset, HoverAndConstantVelocityCarryNoTimeOffsetInformation) {
  const sensor::Calibration rig = Rig();
  LandmarkModelOptions no_prior;
  no_prior.prior_std = 1e6;
  const LandmarkInformation model(rig, no_prior, 2, true);
  const LandmarkWindowState<double> turning = Motion();
  LandmarkWindowState<double> hover;
  hover.R_WI = turning.R_WI;
  hover.v_W.setZero();
  hover.omega.setZero();
  hover.accel = -(hover.R_WI.transpose() * GravityW());
  LandmarkWindowState<double> cruise = hover;
  cruise.v_W = Eigen::Vector3d(0.8, -0.4, 0.3);
  LandmarkWindowState<double> yaw_spin = hover;
  yaw_spin.omega = 0.9 * (hover.R_WI.transpose() * Eigen::Vector3d::UnitZ());
  LandmarkWindowState<double> tilted_spin = hover;
  tilted_spin.omega = turning.omega;
  LandmarkWindowState<double> accelerating = cruise;
  accelerating.accel += Eigen::Vector3d(0.5, -0.3, 0.2);
  const LandmarkModelOptions defaults;
  const LandmarkInformation with_prior(rig, defaults, 2, true);
  for (const Eigen::MatrixXd& C :
       {E2logCoefficients(2, 0.4), IntervalCoefficients(2, {0.0, 0.05, 0.1, 0.15})}) {
    const double reference = model.Window(turning, C)(kTd, kTd);
    EXPECT_GT(reference, 0.0);
    for (const auto* x : {&hover, &cruise, &yaw_spin}) {
      EXPECT_LE(std::abs(model.Window(*x, C)(kTd, kTd)), 1e-9 * reference);
    }
    for (const auto* x : {&tilted_spin, &accelerating}) {
      EXPECT_GT(model.Window(*x, C)(kTd, kTd), 1e-3 * reference);
    }
    const double floor =
        defaults.per_frame * cruise.v_W.squaredNorm() / (defaults.prior_std * defaults.prior_std);
    EXPECT_NEAR(with_prior.Window(cruise, C)(kTd, kTd), floor, 1e-3 * floor);
    EXPECT_LE(std::abs(with_prior.Window(hover, C)(kTd, kTd)), 1e-9 * reference);
  }
}

}  // namespace
}  // namespace oat
