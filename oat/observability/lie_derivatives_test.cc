#include "oat/observability/lie_derivatives.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>

#include "oat/common/so3.h"
#include "oat/common/test_jacobian.h"
#include "oat/model/linear_model.h"
#include "oat/model/test_models.h"
#include "oat/model/unicycle_model.h"
#include "oat/observability/observability_matrix.h"
#include "oat/observability/visual_inertial_observability.h"

namespace oat {
namespace {

using Vi = VisualInertialModel;
using ViState = Eigen::Matrix<double, 23, 1>;
using ViInput = Eigen::Matrix<double, 6, 1>;

int NumericalRank(const Eigen::MatrixXd& O, double relative_tolerance = 1e-9) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(O);
  const Eigen::VectorXd s = svd.singularValues();
  int rank = 0;
  for (int i = 0; i < s.size(); ++i) rank += s(i) > relative_tolerance * s(0);
  return rank;
}

// The flow of the VI dynamics with the input held, by RK4 (an oracle independent of the
// Lie derivative code).
ViState ViFlow(const ViState& z0, const ViInput& u, double t) {
  const Vi model;
  const int steps = 200;
  const double dt = t / steps;
  ViState z = z0;
  for (int i = 0; i < steps; ++i) {
    const ViState k1 = model.Dynamics<double>(z, u);
    const ViState k2 = model.Dynamics<double>(ViState(z + 0.5 * dt * k1), u);
    const ViState k3 = model.Dynamics<double>(ViState(z + 0.5 * dt * k2), u);
    const ViState k4 = model.Dynamics<double>(ViState(z + dt * k3), u);
    z += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return z;
}

TEST(LieDerivativesTest, ClosedFormAgreesWithGenericTaylorMode) {
  const Vi model;
  for (unsigned seed = 0; seed < 5; ++seed) {
    const ViState z = testing::RandomViState(seed);
    const ViInput u = testing::RandomViInput(seed);
    LieMatrix<Vi, double> closed, generic;
    LieDerivatives(model, z, u, 4, LieMethod::kClosedForm, &closed);
    LieDerivatives(model, z, u, 4, LieMethod::kGeneric, &generic);
    EXPECT_LT((closed - generic).cwiseAbs().maxCoeff(), 1e-12) << closed << "\n\n" << generic;
    for (int r = 0; r <= 4; ++r) {
      const Eigen::MatrixXd O_closed = ObservabilityMatrix(model, z, u, r, LieMethod::kClosedForm);
      const Eigen::MatrixXd O_generic = ObservabilityMatrix(model, z, u, r, LieMethod::kGeneric);
      EXPECT_LT((O_closed - O_generic).cwiseAbs().maxCoeff(), 1e-11) << "order " << r;
    }
  }
}

// The written-out Jacobian against the jets through the generic Taylor-mode Lie
// derivatives (an implementation that shares no formula with it), every order, with
// non-zero biases.
ViState Normalized(ViState z) {
  z.segment<4>(Vi::kQ).normalize();
  z.segment<4>(Vi::kQic).normalize();
  return z;
}

VisualInertialO<double> ClosedFormO(const ViState& z, const ViInput& u, int order) {
  const Eigen::Quaterniond q(z.segment<4>(Vi::kQ));
  const Eigen::Quaterniond q_IC(z.segment<4>(Vi::kQic));
  return VisualInertialObservabilityMatrix<double>(
      q.toRotationMatrix(), q, u.head<3>() - z.segment<3>(Vi::kBg),
      u.tail<3>() - z.segment<3>(Vi::kBa), z.segment<3>(Vi::kPic), q_IC, order);
}

TEST(ObservabilityMatrixTest, WrittenOutJacobianEqualsTheJetsThroughTheLieDerivatives) {
  const Vi model;
  for (unsigned seed = 0; seed < 5; ++seed) {
    const ViState z = Normalized(testing::RandomViState(seed));
    const ViInput u = testing::RandomViInput(seed);
    for (int r = 0; r <= 4; ++r) {
      const Eigen::MatrixXd O_generic = ObservabilityMatrix(model, z, u, r, LieMethod::kGeneric);
      const Eigen::MatrixXd O = ClosedFormO(z, u, r);
      ASSERT_EQ(O.rows(), O_generic.rows());
      EXPECT_LT((O - O_generic).cwiseAbs().maxCoeff(), 1e-11 * (1 + O_generic.norm()))
          << "seed " << seed << " order " << r << "\n"
          << O - O_generic;
    }
  }
}

TEST(ObservabilityMatrixTest, WrittenOutJacobianMatchesCentralDifferences) {
  const Vi model;
  const ViState z = Normalized(testing::RandomViState(7));
  const ViInput u = testing::RandomViInput(7);
  const auto plus = [](const ViState& x, const Eigen::Matrix<double, 21, 1>& delta) {
    return Plus<double, 23, 21>(Vi::kBlocks, x, delta);
  };
  const int order = 3;
  const auto lie = [&](const ViState& x) {
    LieMatrix<Vi, double> L;
    LieDerivatives(model, x, u, order, LieMethod::kClosedForm, &L);
    Eigen::VectorXd stacked(7 * (order + 1));  // rows i·7 + output, as in O
    for (int i = 0; i <= order; ++i) stacked.segment<7>(7 * i) = L.col(i);
    return stacked;
  };
  const Eigen::MatrixXd fd = oat::testing::NumericJacobianOnManifold(lie, z, plus, 21);
  const Eigen::MatrixXd O = ClosedFormO(z, u, order);
  EXPECT_LT((fd - O).cwiseAbs().maxCoeff(), 1e-7 * (1 + O.norm()));
  EXPECT_THROW(ClosedFormO(z, u, 5), Error);
}

// L^{i+1}(z) = d/dt L^i(φ_t z) at t = 0: central differences along the RK4 flow.
TEST(LieDerivativesTest, EachOrderIsTheTimeDerivativeOfThePreviousAlongTheFlow) {
  const Vi model;
  const ViState z = testing::RandomViState(7);
  const ViInput u = testing::RandomViInput(7);
  LieMatrix<Vi, double> L;
  LieDerivatives(model, z, u, 4, LieMethod::kGeneric, &L);
  const auto along_flow = [&](double t) {
    LieMatrix<Vi, double> L_t;
    LieDerivatives(model, ViFlow(z, u, t), u, 4, LieMethod::kGeneric, &L_t);
    return L_t.leftCols<4>().eval();
  };
  // Column i: d/dt L^i(φ_t z) at t = 0.
  const Eigen::MatrixXd fd =
      oat::testing::NumericDerivative(along_flow, 0.0, {.step = 1e-3}).reshaped(7, 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT((fd.col(i) - L.col(i + 1)).norm(), 1e-5 * (1 + L.col(i + 1).norm()))
        << "order " << i + 1;
  }
  EXPECT_LT((L.col(0) - model.Measurement<double>(z)).norm(), 1e-15);
}

TEST(ObservabilityMatrixTest, OrderOneMatchesHandDerivedBlocks) {
  const Vi model;
  const ViState z = testing::RandomViState(3);
  const ViInput u = testing::RandomViInput(3);
  const Eigen::MatrixXd O = ObservabilityMatrix(model, z, u, 1);
  ASSERT_EQ(O.rows(), 14);
  ASSERT_EQ(O.cols(), 21);
  const Eigen::Matrix3d R = Eigen::Quaterniond(z.segment<4>(Vi::kQ)).toRotationMatrix();
  const Eigen::Vector3d p_IC = z.segment<3>(Vi::kPic);
  const Eigen::Vector3d omega = u.head<3>() - z.segment<3>(Vi::kBg);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  // L⁰ = p + R p_IC.
  EXPECT_LT((O.block<3, 3>(0, Vi::kDp) - I).norm(), 1e-14);
  EXPECT_LT((O.block<3, 3>(0, Vi::kDq) + R * Skew(p_IC)).norm(), 1e-14);
  EXPECT_LT((O.block<3, 3>(0, Vi::kDpic) - R).norm(), 1e-14);
  // L¹ = v + R [ω̂]× p_IC: ∂/∂p_IC = R [ω̂]×, ∂/∂v = I, ∂/∂δθ = −R [ω̂ × p_IC]×,
  // ∂/∂b_g = R [p_IC]×.
  EXPECT_LT((O.block<3, 3>(7, Vi::kDpic) - R * Skew(omega)).norm(), 1e-14);
  EXPECT_LT((O.block<3, 3>(7, Vi::kDv) - I).norm(), 1e-14);
  EXPECT_LT((O.block<3, 3>(7, Vi::kDq) + R * Skew(Eigen::Vector3d(omega.cross(p_IC)))).norm(),
            1e-14);
  EXPECT_LT((O.block<3, 3>(7, Vi::kDbg) - R * Skew(p_IC)).norm(), 1e-14);
  EXPECT_LT((O.block<3, 3>(7, Vi::kDp).norm()), 1e-14);
}

TEST(ObservabilityMatrixTest, HigherOrdersMatchCentralDifferencesOnTheManifold) {
  const Vi model;
  const ViState z = testing::RandomViState(5);
  const ViInput u = testing::RandomViInput(5);
  const auto plus = [](const ViState& x, const Eigen::Matrix<double, 21, 1>& delta) {
    return Plus<double, 23, 21>(Vi::kBlocks, x, delta);
  };
  for (const int order : {2, 3}) {
    const Eigen::MatrixXd O = ObservabilityMatrix(model, z, u, order);
    const auto lie = [&](const ViState& x) {
      LieMatrix<Vi, double> L;
      LieDerivatives(model, x, u, order, LieMethod::kGeneric, &L);
      return L.leftCols(order + 1).eval();
    };
    // Rows 7i … 7i + 6 are ∂L^i/∂δ, as in O.
    const Eigen::MatrixXd fd = oat::testing::NumericJacobianOnManifold(lie, z, plus, 21);
    for (int j = 0; j < 21; ++j) {
      for (int i = 0; i <= order; ++i) {
        const Eigen::VectorXd fd_ij = fd.block(7 * i, j, 7, 1);
        EXPECT_LT((fd_ij - O.block(7 * i, j, 7, 1)).norm(), 1e-8 * (1 + fd_ij.norm()))
            << "order " << i << " column " << j;
      }
    }
  }
}

TEST(ObservabilityMatrixTest, SelectedColumnsAreTheSameColumnsOfTheFullMatrix) {
  const Vi model;
  const ViState z = testing::RandomViState(6);
  const ViInput u = testing::RandomViInput(6);
  const Eigen::MatrixXd full = ObservabilityMatrix(model, z, u, 2);
  const std::vector<int> columns = {15, 16, 17, 3};
  const Eigen::MatrixXd some = ObservabilityMatrix<Vi, double>(model, z, u, 2, columns);
  for (size_t c = 0; c < columns.size(); ++c) {
    EXPECT_LT((some.col(c) - full.col(columns[c])).norm(), 1e-15);
  }
}

// Without rotation, moving the IMU by −R δ and the camera by δ in the IMU frame leaves the
// camera pose — and all its derivatives — unchanged: that direction is in O's null space,
// so the p_IC block is not observable. Any rotation removes it.
TEST(ObservabilityMatrixTest, WithoutRotationTheCameraOffsetIsUnobservable) {
  const Vi model;
  ViState z = testing::RandomViState(8);
  ViInput u = testing::RandomViInput(8);
  u.head<3>() = z.segment<3>(Vi::kBg);  // ω̂ = ω_m − b_g = 0
  const Eigen::Matrix3d R = Eigen::Quaterniond(z.segment<4>(Vi::kQ)).toRotationMatrix();
  for (const int order : {1, 2, 3, 4}) {
    const Eigen::MatrixXd O = ObservabilityMatrix(model, z, u, order);
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::VectorXd null = Eigen::VectorXd::Zero(21);
      null.segment<3>(Vi::kDp) = -R.col(axis);
      null(Vi::kDpic + axis) = 1.0;
      EXPECT_LT((O * null).norm(), 1e-12) << "order " << order;
    }
    EXPECT_LE(NumericalRank(O), 21 - 3);
  }
  u = testing::RandomViInput(8);  // rotating
  const Eigen::MatrixXd O = ObservabilityMatrix(model, z, u, 2);
  Eigen::VectorXd direction = Eigen::VectorXd::Zero(21);
  direction.segment<3>(Vi::kDp) = -R.col(0);
  direction(Vi::kDpic) = 1.0;
  EXPECT_GT((O * direction).norm(), 1e-3);
}

// The VI model with the camera–IMU time offset t_d as a 24th coordinate (22nd tangent
// dimension), the input held at `u`: the measurement is h(φ_{t_d}(z)), written to first
// order in t_d, h(z) + t_d L¹(z, u). Its O at t_d = 0 is exactly that of the exact flow (the
// t_d² terms have no first derivative there), and the generic Taylor-mode route
// differentiates it along the flow without any of the written-out column's formulas.
struct ViWithTimeOffset {
  static constexpr int kStateDim = 24, kTangentDim = 22, kInputDim = 6, kOutputDim = 7,
                       kNoiseDim = 12;
  static constexpr std::array<StateBlock, 8> kBlocks = Vi::kBlocksWithTimeOffset;
  ViInput u;

  template <typename T>
  Eigen::Matrix<T, 24, 1> Dynamics(const Eigen::Matrix<T, 24, 1>& z,
                                   const Eigen::Matrix<T, 6, 1>& input) const {
    Eigen::Matrix<T, 24, 1> z_dot;
    z_dot.template head<23>() = Vi().Dynamics<T>(z.template head<23>(), input);
    z_dot(23) = T(0.0);
    return z_dot;
  }
  template <typename T>
  Eigen::Matrix<T, 7, 1> Measurement(const Eigen::Matrix<T, 24, 1>& z) const {
    const Eigen::Matrix<T, 23, 1> x = z.template head<23>();
    const Eigen::Quaternion<T> q(x.template segment<4>(Vi::kQ));
    const Eigen::Quaternion<T> q_IC(x.template segment<4>(Vi::kQic));
    const Eigen::Matrix<T, 3, 1> omega = u.head<3>().cast<T>() - x.template segment<3>(Vi::kBg);
    const Eigen::Quaternion<T> w(T(0), T(0.5) * omega(0), T(0.5) * omega(1), T(0.5) * omega(2));
    Eigen::Matrix<T, 7, 1> L1;
    L1.template head<3>() = x.template segment<3>(Vi::kV) +
                            q.toRotationMatrix() * omega.cross(x.template segment<3>(Vi::kPic));
    L1.template tail<4>() = (q * w * q_IC).coeffs();
    return Vi().Measurement<T>(x) + z(23) * L1;
  }
};
static_assert(SystemModel<ViWithTimeOffset>);

VisualInertialO<double> ClosedFormOWithTimeOffset(const ViState& z, const ViInput& u, int order) {
  const Eigen::Quaterniond q(z.segment<4>(Vi::kQ));
  const Eigen::Quaterniond q_IC(z.segment<4>(Vi::kQic));
  const Eigen::Vector3d v = z.segment<3>(Vi::kV);
  return VisualInertialObservabilityMatrix<double>(
      q.toRotationMatrix(), q, u.head<3>() - z.segment<3>(Vi::kBg),
      u.tail<3>() - z.segment<3>(Vi::kBa), z.segment<3>(Vi::kPic), q_IC, order,
      0x7Fu | kTimeOffsetBit, &v);
}

TEST(TimeOffsetColumnTest, EqualsTheJetsThroughTheGenericLieDerivativesOfTheShiftedMeasurement) {
  double worst = 0.0;
  for (unsigned seed = 0; seed < 5; ++seed) {
    const ViState z = Normalized(testing::RandomViState(seed));
    const ViInput u = testing::RandomViInput(seed);
    const ViWithTimeOffset model{u};
    Eigen::Matrix<double, 24, 1> z_td;
    z_td << z, 0.0;  // the nominal t_d = 0
    for (int r = 0; r <= kMaxLieOrder; ++r) {
      const Eigen::MatrixXd generic = ObservabilityMatrix(model, z_td, u, r, LieMethod::kGeneric);
      const Eigen::MatrixXd O = ClosedFormOWithTimeOffset(z, u, r);
      ASSERT_EQ(O.cols(), 22);
      ASSERT_EQ(O.rows(), generic.rows());
      EXPECT_LT((O - generic).cwiseAbs().maxCoeff(), 1e-11 * (1 + generic.norm()))
          << "seed " << seed << " order " << r << "\n"
          << O - generic;
      worst = std::max(worst, (O - generic).cwiseAbs().maxCoeff() / (1 + generic.norm()));
      // The other 21 columns are unchanged by the bit, to the last bit.
      const VisualInertialO<double> without = ClosedFormO(z, u, r);
      EXPECT_TRUE(O.leftCols(21) == without) << "order " << r;
      EXPECT_GT(O.col(Vi::kDtd).norm(), 0.1);
    }
  }
  RecordProperty("max_relative_difference", ToString(worst));
}

// ∂L^i(φ_{t_d} z)/∂t_d at 0, by central differences along the RK4 flow of the dynamics (an
// oracle that needs no Lie derivative of order above r).
TEST(TimeOffsetColumnTest, MatchesCentralDifferencesOfTheLieDerivativesAlongTheFlow) {
  const Vi model;
  const ViState z = Normalized(testing::RandomViState(11));
  const ViInput u = testing::RandomViInput(11);
  for (int r = 0; r <= kMaxLieOrder; ++r) {
    const auto shifted = [&](double t_d) {
      LieMatrix<Vi, double> L;
      LieDerivatives(model, ViFlow(z, u, t_d), u, r, LieMethod::kClosedForm, &L);
      Eigen::VectorXd stacked(7 * (r + 1));
      for (int i = 0; i <= r; ++i) stacked.segment<7>(7 * i) = L.col(i);
      return stacked;
    };
    const Eigen::VectorXd fd = oat::testing::NumericDerivative(shifted, 0.0, {.step = 1e-3});
    const Eigen::VectorXd column = ClosedFormOWithTimeOffset(z, u, r).col(Vi::kDtd);
    EXPECT_LT((fd - column).norm(), 1e-5 * (1 + column.norm())) << "order " << r;
    RecordProperty("relative_difference_order_" + std::to_string(r),
                   ToString((fd - column).norm() / (1 + column.norm())));
  }
}

TEST(TimeOffsetColumnTest, NeedsTheVelocity) {
  const ViState z = Normalized(testing::RandomViState(1));
  const Eigen::Quaterniond q(z.segment<4>(Vi::kQ));
  EXPECT_THROW(VisualInertialObservabilityMatrix<double>(
                   q.toRotationMatrix(), q, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                   Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), 2, kTimeOffsetBit),
               Error);
}

// In a hover (v = 0, ω̂ = 0, R â + g = 0) every L^{i≥1} vanishes, so the t_d column is zero:
// a camera at rest sees the same image at every time. At constant velocity without rotation
// (ω̂ = 0, R â + g = 0) it is (v, 0, …, 0): shifting the time is shifting the position,
// (δp, δt_d) = (−v, 1) is in the null space. Rotation or acceleration removes both.
TEST(TimeOffsetColumnTest, IsUnobservableInAHoverAndAtConstantVelocity) {
  ViState z = Normalized(testing::RandomViState(4));
  ViInput u = testing::RandomViInput(4);
  const Eigen::Matrix3d R = Eigen::Quaterniond(z.segment<4>(Vi::kQ)).toRotationMatrix();
  u.head<3>() = z.segment<3>(Vi::kBg);                               // ω̂ = 0
  u.tail<3>() = z.segment<3>(Vi::kBa) - R.transpose() * GravityW();  // R â + g = 0
  z.segment<3>(Vi::kV).setZero();                                    // hover
  for (int r = 0; r <= kMaxLieOrder; ++r) {
    EXPECT_LT(ClosedFormOWithTimeOffset(z, u, r).col(Vi::kDtd).norm(), 1e-14) << "order " << r;
  }
  z.segment<3>(Vi::kV) = Eigen::Vector3d(1.0, -2.0, 0.5);  // constant velocity
  Eigen::VectorXd null = Eigen::VectorXd::Zero(22);
  null.segment<3>(Vi::kDp) = -z.segment<3>(Vi::kV);
  null(Vi::kDtd) = 1.0;
  for (int r = 0; r <= kMaxLieOrder; ++r) {
    const Eigen::MatrixXd O = ClosedFormOWithTimeOffset(z, u, r);
    EXPECT_GT(O.col(Vi::kDtd).norm(), 1.0);
    EXPECT_LT((O * null).norm(), 1e-13) << "order " << r;
  }
  ViInput rotating = u;
  rotating.head<3>() += Eigen::Vector3d(0.3, -0.2, 0.5);
  ViInput accelerating = u;
  accelerating.tail<3>() += Eigen::Vector3d(0.5, 0.0, 0.0);
  for (const ViInput& moving : {rotating, accelerating}) {
    const Eigen::MatrixXd O = ClosedFormOWithTimeOffset(z, moving, 2);
    EXPECT_GT((O * null).norm(), 0.1);
  }
}

TEST(ObservabilityMatrixTest, LinearSystemGivesKalmanMatrixAndRank) {
  LinearModel<4, 1, 1> lti;
  // Two decoupled chains; the output sees only the first, so the Kalman rank is 2.
  lti.A << 0, 1, 0, 0, -2, -0.5, 0, 0, 0, 0, 0, 1, 0, 0, -3, -0.1;
  lti.B << 0, 1, 0, 1;
  lti.C << 1, 0, 0, 0;
  const Eigen::Vector4d z(0.3, -0.2, 1.0, 0.5);
  const Eigen::Matrix<double, 1, 1> u(0.7);
  for (const int order : {0, 1, 2, 3, 4}) {
    const Eigen::MatrixXd O = ObservabilityMatrix(lti, z, u, order);
    Eigen::MatrixXd kalman(order + 1, 4);
    Eigen::Matrix4d A_power = Eigen::Matrix4d::Identity();
    for (int i = 0; i <= order; ++i, A_power = A_power * lti.A) kalman.row(i) = lti.C * A_power;
    EXPECT_LT((O - kalman).norm(), 1e-12) << "order " << order;
    EXPECT_EQ(NumericalRank(O), std::min(order + 1, 2));
    // And the Lie derivatives are C A^i z + C A^{i−1} B u.
    LieMatrix<LinearModel<4, 1, 1>, double> L;
    LieDerivatives(lti, z, u, order, LieMethod::kAuto, &L);
    A_power = Eigen::Matrix4d::Identity();
    for (int i = 0; i <= order; ++i, A_power = A_power * lti.A) {
      double expected = (lti.C * A_power * z)(0);
      if (i > 0) {
        Eigen::Matrix4d A_prev = Eigen::Matrix4d::Identity();
        for (int k = 0; k < i - 1; ++k) A_prev = A_prev * lti.A;
        expected += (lti.C * A_prev * lti.B * u)(0);
      }
      EXPECT_NEAR(L(0, i), expected, 1e-12);
    }
  }
}

TEST(ObservabilityMatrixTest, UnicycleHeadingUnobservableWhenStopped) {
  const UnicycleModel<UnicycleSensor::kPosition> model;
  const Eigen::Vector3d z(1.0, 2.0, 0.4);
  const Eigen::MatrixXd moving = ObservabilityMatrix(model, z, Eigen::Vector2d(1.2, 0.3), 2);
  EXPECT_EQ(NumericalRank(moving), 3);
  const Eigen::MatrixXd stopped = ObservabilityMatrix(model, z, Eigen::Vector2d(0.0, 0.3), 3);
  EXPECT_EQ(NumericalRank(stopped), 2);
  EXPECT_LT((stopped * Eigen::Vector3d::UnitZ()).norm(), 1e-14);
}

TEST(ObservabilityMatrixTest, UnicycleRangeNeverObservesRotationAboutTheOrigin) {
  const UnicycleModel<UnicycleSensor::kRange> model;
  const Eigen::Vector3d z(1.0, 2.0, 0.4);
  for (const int order : {1, 2, 3, 4}) {
    const Eigen::MatrixXd O = ObservabilityMatrix(model, z, Eigen::Vector2d(1.2, 0.3), order);
    const Eigen::Vector3d rotation(-z(1), z(0), 1.0);
    EXPECT_LT((O * rotation).norm(), 1e-12 * O.norm()) << "order " << order;
    EXPECT_EQ(NumericalRank(O), 2) << "order " << order;
  }
}

}  // namespace
}  // namespace oat
