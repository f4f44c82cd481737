#include "oat/observability/information.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <random>

#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/common/test_jacobian.h"
#include "oat/model/linear_model.h"
#include "oat/model/stereo_landmark_model.h"
#include "oat/model/test_models.h"
#include "oat/model/visual_inertial_model.h"
#include "oat/observability/landmark_information.h"
#include "oat/observability/observability_matrix.h"
#include "oat/observability/test_landmarks.h"
#include "oat/observability/weights.h"

namespace oat {
namespace {

double Factorial(int n) { return n <= 1 ? 1.0 : n * Factorial(n - 1); }

// Gauss–Legendre on [0, H] by Golub–Welsch.
void GaussLegendre(int n, double H, Eigen::VectorXd* nodes, Eigen::VectorXd* weights) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) J(i, i - 1) = J(i - 1, i) = i / std::sqrt(4.0 * i * i - 1.0);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J);
  *nodes = H * (eig.eigenvalues().array() + 1.0) / 2.0;
  *weights = H * eig.eigenvectors().row(0).transpose().array().square();
}

Eigen::MatrixXd RandomMatrix(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd M(rows, cols);
  for (int i = 0; i < M.size(); ++i) M.data()[i] = u(rng);
  return M;
}

// ∇h(τ) = Σ_i O_i τ^i / i! from the stacked O (m rows per order).
Eigen::MatrixXd TruncatedSeries(const Eigen::MatrixXd& O, int m, double tau) {
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(m, O.cols());
  for (int i = 0; i * m < O.rows(); ++i)
    g += O.middleRows(i * m, m) * std::pow(tau, i) / Factorial(i);
  return g;
}

TEST(WeightsTest, E2logWeightIsTheIntegralOfTheTruncatedSeries) {
  const int m = 3;
  const Eigen::MatrixXd Lambda = Eigen::Vector3d(1.0, 2.0, 0.5).asDiagonal();
  for (const int order : {0, 1, 2, 3, 4}) {
    const Eigen::MatrixXd O = RandomMatrix(m * (order + 1), 5, order);
    const double H = 0.37;
    Eigen::VectorXd nodes, weights;
    GaussLegendre(8, H, &nodes, &weights);  // exact for degree 15 ≥ 2r
    Eigen::MatrixXd quadrature = Eigen::MatrixXd::Zero(5, 5);
    for (int q = 0; q < nodes.size(); ++q) {
      const Eigen::MatrixXd g = TruncatedSeries(O, m, nodes(q));
      quadrature += weights(q) * g.transpose() * Lambda * g;
    }
    const Eigen::MatrixXd W1 = KroneckerWeight(E2logCoefficients(order, H), Lambda);
    EXPECT_LT((O.transpose() * W1 * O - quadrature).norm(), 1e-13 * quadrature.norm())
        << "order " << order;
  }
}

TEST(WeightsTest, IntervalWeightIsTheSumOverMeasurementTimes) {
  const int m = 2, order = 3;
  const Eigen::MatrixXd O = RandomMatrix(m * (order + 1), 4, 9);
  const std::vector<double> taus = {0.0, 0.05, 0.13};
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(4, 4);
  for (const double tau : taus) {
    const Eigen::MatrixXd g = TruncatedSeries(O, m, tau);
    sum += g.transpose() * g;
  }
  const Eigen::MatrixXd W2 =
      KroneckerWeight(IntervalCoefficients(order, taus), Eigen::MatrixXd::Identity(m, m));
  EXPECT_LT((O.transpose() * W2 * O - sum).norm(), 1e-13 * sum.norm());
}

TEST(WeightsTest, WindowsAndMeasurementOffsets) {
  const std::vector<double> starts = WindowStarts(1.0, 5.5, 0.2);
  ASSERT_EQ(starts.size(), 27u);  // ⌊5.5 / 0.2⌋
  EXPECT_DOUBLE_EQ(starts[26], 1.0 + 26 * 0.2);
  EXPECT_EQ(WindowStarts(0.0, 1.0, 0.2).size(), 5u);  // T = NH exactly keeps its last window
  const std::vector<double> taus = MeasurementOffsets(10.0, 2, 0.2);  // window [0.4, 0.6)
  ASSERT_EQ(taus.size(), 2u);
  EXPECT_NEAR(taus[0], 0.0, 1e-12);
  EXPECT_NEAR(taus[1], 0.1, 1e-12);
  const std::vector<double> one = MeasurementOffsets(10.0, 3, 0.15);  // [0.45, 0.6): 0.5
  ASSERT_EQ(one.size(), 1u);
  EXPECT_NEAR(one[0], 0.05, 1e-12);
  EXPECT_THROW(WindowStarts(0.0, 1.0, 0.0), Error);
  EXPECT_THROW(MeasurementOffsets(-1.0, 0, 0.2), Error);
  EXPECT_THROW(MeasurementOffsets(1e9, 0, 0.2), Error);
  // Every window of the default layout sees exactly two frames at 10 Hz.
  for (int n = 0; n < 27; ++n) EXPECT_EQ(MeasurementOffsets(10.0, n, 0.2).size(), 2u) << n;
}

// E²LOG of an LTI system: O is the same in every window, so A_Ξ is N times the
// quadrature Gramian of the truncated series C Σ_i A^i τ^i / i!.
TEST(E2logTest, LinearSystemEqualsTheTruncatedSeriesGramian) {
  LinearModel<3, 1, 1> lti;
  lti.A << 0, 1, 0, 0, 0, 1, -1, -2, -3;
  lti.C << 1, 0, 0;
  const int order = 3, N = 4;
  const double H = 0.2;
  std::vector<Eigen::Vector3d> z(N, Eigen::Vector3d(0.1, 0.2, 0.3));
  std::vector<Eigen::Matrix<double, 1, 1>> u(N, Eigen::Matrix<double, 1, 1>(0.5));
  const Eigen::MatrixXd W1 =
      KroneckerWeight(E2logCoefficients(order, H), Eigen::MatrixXd::Ones(1, 1));
  std::vector<Eigen::MatrixXd> per_window;
  const Eigen::MatrixXd A = E2logInformation(lti, z, u, order, W1, &per_window);
  Eigen::VectorXd nodes, weights;
  GaussLegendre(8, H, &nodes, &weights);
  Eigen::Matrix3d gramian = Eigen::Matrix3d::Zero();
  for (int q = 0; q < nodes.size(); ++q) {
    Eigen::Matrix<double, 1, 3> g = Eigen::Matrix<double, 1, 3>::Zero();
    Eigen::Matrix3d A_power = Eigen::Matrix3d::Identity();
    for (int i = 0; i <= order; ++i, A_power = A_power * lti.A) {
      g += lti.C * A_power * std::pow(nodes(q), i) / Factorial(i);
    }
    gramian += weights(q) * g.transpose() * g;
  }
  EXPECT_LT((A - N * gramian).norm(), 1e-12 * gramian.norm());
  EXPECT_EQ(per_window.size(), static_cast<size_t>(N));
}

// A small random stochastic problem with known G and Q^{1/2}.
struct Problem {
  std::vector<StochasticWindow> windows;
  std::vector<Eigen::MatrixXd> G_Qhalf;  // G Q_c^{1/2} per window
  Eigen::MatrixXd P0;
  double H = 0.2;
};

Problem RandomProblem(int n, int q, int m, int order, int num_windows, unsigned seed) {
  Problem p;
  p.P0 = RandomMatrix(n, n, seed);
  p.P0 = p.P0 * p.P0.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
  for (int w = 0; w < num_windows; ++w) {
    StochasticWindow win;
    win.Phi = Eigen::MatrixXd::Identity(n, n) + 0.2 * RandomMatrix(n, n, seed + 10 * w + 1);
    const Eigen::MatrixXd GQ = RandomMatrix(n, q, seed + 10 * w + 2);
    p.G_Qhalf.push_back(GQ);
    win.noise = GQ * GQ.transpose();
    win.O = RandomMatrix(m * (order + 1), n, seed + 10 * w + 3);
    win.W2 =
        KroneckerWeight(IntervalCoefficients(order, {0.0, 0.1}), Eigen::MatrixXd::Identity(m, m));
    p.windows.push_back(win);
  }
  return p;
}

// The paper's form: information over [e; w] is blkdiag(B_n, I) + E_nᵀ Oᵀ W2 O E_n with
// E_n = [I, √H Φ G Q^{1/2}]; e_{n+1} = Φ E_n [e; w], so B_{n+1} = (Φ E Λ⁻¹ Eᵀ Φᵀ)⁻¹.
TEST(StochasticTest, RecursionEqualsBruteForceJointForm) {
  const int n = 5, q = 3;
  const Problem p = RandomProblem(n, q, 2, 2, 4, 21);
  std::vector<Eigen::MatrixXd> history;
  const Eigen::MatrixXd B = StochasticInformation(p.windows, p.P0, p.H, &history);
  Eigen::MatrixXd B_n = p.P0.inverse();
  for (size_t w = 0; w < p.windows.size(); ++w) {
    const StochasticWindow& win = p.windows[w];
    Eigen::MatrixXd E(n, n + q);
    E << Eigen::MatrixXd::Identity(n, n), std::sqrt(p.H) * win.Phi * p.G_Qhalf[w];
    Eigen::MatrixXd joint = Eigen::MatrixXd::Zero(n + q, n + q);
    joint.topLeftCorner(n, n) = B_n;
    joint.bottomRightCorner(q, q).setIdentity();
    joint += E.transpose() * win.O.transpose() * win.W2 * win.O * E;
    const Eigen::MatrixXd cov_next =
        win.Phi * E * joint.inverse() * E.transpose() * win.Phi.transpose();
    B_n = cov_next.inverse();
    EXPECT_LT((history[w] - B_n).norm(), 1e-9 * B_n.norm()) << "window " << w;
  }
  EXPECT_LT((B - B_n).norm(), 1e-9 * B_n.norm());
  // Symmetric positive definite.
  EXPECT_LT((B - B.transpose()).norm(), 1e-12 * B.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(B).eigenvalues().minCoeff(), 0.0);
}

// An LTI system with the measurement Jacobian at τ_k taken as the truncated series: a
// Kalman filter in covariance form with sequential Joseph-form updates gives the same
// information as the interval recursion.
TEST(StochasticTest, LinearSystemMatchesAnIndependentKalmanFilter) {
  LinearModel<3, 1, 1, 1> lti;
  lti.A << 0, 1, 0, 0, 0, 1, -1, -2, -3;
  lti.C << 1, 0, 0;
  lti.G << 0, 0, 1;
  const int order = 2, num_windows = 6, steps = 40;
  const double H = 0.2, dt = H / steps, q_c = 0.3;
  const Eigen::Vector3d z(0.1, 0.2, 0.3);
  const Eigen::Matrix<double, 1, 1> u(0.5);
  const std::vector<double> taus = {0.0, 0.1};
  const Eigen::MatrixXd O = ObservabilityMatrix(lti, z, u, order);
  Eigen::Matrix3d Phi = Eigen::Matrix3d::Identity();
  for (int k = 0; k < steps; ++k) Phi = (Eigen::Matrix3d::Identity() + dt * lti.A) * Phi;
  const Eigen::Matrix3d S = lti.G * q_c * lti.G.transpose();
  std::vector<StochasticWindow> windows(num_windows);
  for (auto& w : windows) {
    w.Phi = Phi;
    w.noise = S;
    w.O = O;
    w.W2 = KroneckerWeight(IntervalCoefficients(order, taus), Eigen::MatrixXd::Ones(1, 1));
  }
  const Eigen::Matrix3d P0 = Eigen::Vector3d(0.5, 0.2, 0.1).asDiagonal();
  // Same Φ from the generic helper.
  std::vector<Eigen::Vector3d> zs(steps, z);
  std::vector<Eigen::Matrix<double, 1, 1>> us(steps, u);
  EXPECT_LT((WindowTransition(lti, zs, us, dt) - Phi).norm(), 1e-14);

  const Eigen::MatrixXd B = StochasticInformation(windows, P0, H);
  Eigen::Matrix3d P = P0;
  for (int n = 0; n < num_windows; ++n) {
    P += H * Phi * S * Phi.transpose();
    for (const double tau : taus) {
      const Eigen::Matrix<double, 1, 3> Hk = TruncatedSeries(O, 1, tau);
      const double s = (Hk * P * Hk.transpose())(0) + 1.0;
      const Eigen::Vector3d K = P * Hk.transpose() / s;
      const Eigen::Matrix3d I_KH = Eigen::Matrix3d::Identity() - K * Hk;
      P = I_KH * P * I_KH.transpose() + K * K.transpose();
    }
    P = Phi * P * Phi.transpose();
  }
  const Eigen::Matrix3d B_kalman = P.inverse();
  EXPECT_LT((B - B_kalman).norm(), 1e-9 * B_kalman.norm());
}

// The adjoint against central differences of a scalar of B_Ξ (here ⟨B̄, B_Ξ⟩ for a fixed
// random symmetric B̄).
TEST(StochasticTest, AdjointMatchesCentralDifferences) {
  const Problem p = RandomProblem(4, 2, 2, 1, 3, 33);
  Eigen::MatrixXd B_bar = RandomMatrix(4, 4, 99);
  B_bar = 0.5 * (B_bar + B_bar.transpose());
  const auto J = [&](const std::vector<StochasticWindow>& windows) {
    return (B_bar.array() * StochasticInformation(windows, p.P0, p.H).array()).sum();
  };
  const StochasticAdjoint adjoint = StochasticInformationAdjoint(p.windows, p.P0, p.H, B_bar);
  for (size_t w = 0; w < p.windows.size(); ++w) {
    for (const int which : {0, 1, 2}) {
      const auto matrix = [which](auto& window) -> auto& {
        return which == 0 ? window.Phi : which == 1 ? window.noise : window.O;
      };
      const Eigen::MatrixXd& analytic = which == 0   ? adjoint.Phi[w]
                                        : which == 1 ? adjoint.noise[w]
                                                     : adjoint.O[w];
      // J as a function of this one matrix; its gradient, entry by entry, as a row.
      const auto J_of = [&](const Eigen::MatrixXd& X) {
        std::vector<StochasticWindow> windows = p.windows;
        matrix(windows[w]) = X;
        return J(windows);
      };
      const Eigen::MatrixXd numeric = oat::testing::NumericJacobian(J_of, matrix(p.windows[w]));
      EXPECT_TRUE(oat::testing::JacobiansAgree(analytic.reshaped().transpose(), numeric,
                                               {.absolute = 1e-6, .relative = 1e-6}))
          << "window " << w << " matrix " << which << " (columns: its entries, column-major)";
    }
  }
}

TEST(StochasticTest, BadInputsAreErrors) {
  Problem p = RandomProblem(3, 2, 1, 1, 2, 5);
  Eigen::MatrixXd bad_P0 = -Eigen::MatrixXd::Identity(3, 3);
  EXPECT_THROW(StochasticInformation(p.windows, bad_P0, p.H), Error);
  p.windows[1].Phi(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(StochasticInformation(p.windows, p.P0, p.H), Error);
  p = RandomProblem(3, 2, 1, 1, 2, 5);
  p.windows[0].O = Eigen::MatrixXd::Zero(2, 4);
  EXPECT_THROW(StochasticInformation(p.windows, p.P0, p.H), Error);
}

// The landmark model (oat/model/stereo_landmark_model.h, landmark_information.h; docs/math.md
// §13).
namespace landmark {

using Model = StereoLandmarkModel;

using testing::landmark::GenericInput;
using testing::landmark::GenericModel;
using testing::landmark::GenericState;
using testing::landmark::Motion;
using testing::landmark::Rig;

TEST(StereoLandmarkModel, MeasurementJacobianMatchesCentralDifferences) {
  const sensor::Calibration rig = Rig();
  const Model model = GenericModel(rig);
  const LandmarkWindowState<double> x = Motion();
  const Eigen::Matrix<double, 26, 1> z = GenericState(x, rig.T_IC_initial, {0.8, -0.5, 6.0});
  // The order-0 rows of O are ∂h(z ⊞ δ)/∂δ.
  const Eigen::MatrixXd O = LandmarkObservabilityMatrix<double>(
      x, {0.8, -0.5, 6.0}, rig.T_IC_initial, rig.camera, rig.baseline, 0);
  const auto h = [&](const Eigen::Matrix<double, 24, 1>& delta) {
    return Eigen::Vector4d(
        model.Measurement<double>(Plus<double, 26, 24>(Model::kBlocks, z, delta)));
  };
  EXPECT_TRUE(testing::CheckJacobian(h, Eigen::Matrix<double, 24, 1>::Zero().eval(), O,
                                     {.absolute = 1e-5, .relative = 1e-6}));
  // The pixels themselves: the landmark projects where it was placed.
  const Eigen::Vector4d y = model.Measurement<double>(z);
  EXPECT_NEAR(y(0), rig.camera.Project({0.8, -0.5, 6.0}).x(), 1e-9);
  EXPECT_NEAR(y(1), rig.camera.Project({0.8, -0.5, 6.0}).y(), 1e-9);
  EXPECT_NEAR(y(2), rig.camera.Project({0.8 - rig.baseline, -0.5, 6.0}).x(), 1e-9);
  EXPECT_EQ(y(3), y(1));
}

TEST(StereoLandmarkModel, WrittenOutObservabilityMatchesGenericTaylorMode) {
  const sensor::Calibration rig = Rig();
  const Model model = GenericModel(rig);
  const LandmarkWindowState<double> x = Motion();
  for (const Eigen::Vector3d& p_C : {Eigen::Vector3d(0.8, -0.5, 6.0),
                                     Eigen::Vector3d(-2.5, 1.2, 5.2), Eigen::Vector3d(0, 0, 7)}) {
    const Eigen::Matrix<double, 26, 1> z = GenericState(x, rig.T_IC_initial, p_C);
    for (int order = 0; order <= 4; ++order) {
      const Eigen::MatrixXd generic = ObservabilityMatrix(model, z, GenericInput(x), order);
      const Eigen::MatrixXd written = LandmarkObservabilityMatrix<double>(
          x, p_C, rig.T_IC_initial, rig.camera, rig.baseline, order);
      ASSERT_EQ(written.rows(), 4 * (order + 1));
      EXPECT_LE((written - generic).norm(), 1e-10 * generic.norm())
          << "order " << order << ", landmark " << p_C.transpose();
    }
  }
}

// Global translation and the rotation about gravity leave every Lie derivative unchanged.
TEST(StereoLandmarkModel, GlobalPositionAndYawAreTheNullSpace) {
  const sensor::Calibration rig = Rig();
  const LandmarkWindowState<double> x = Motion();
  const Eigen::Vector3d p_C(0.8, -0.5, 6.0);
  const Eigen::Matrix<double, 26, 1> z = GenericState(x, rig.T_IC_initial, p_C);
  const Eigen::MatrixXd O = ObservabilityMatrix(GenericModel(rig), z, GenericInput(x), 3);
  const Eigen::Vector3d e_z = Eigen::Vector3d::UnitZ();
  Eigen::Matrix<double, 24, 4> nulls = Eigen::Matrix<double, 24, 4>::Zero();
  for (int i = 0; i < 3; ++i) {
    nulls(i, i) = 1.0;       // δp
    nulls(21 + i, i) = 1.0;  // δℓ
  }
  nulls.block<3, 1>(0, 3) = e_z.cross(z.segment<3>(0));
  nulls.block<3, 1>(3, 3) = x.R_WI.transpose() * e_z;
  nulls.block<3, 1>(6, 3) = e_z.cross(x.v_W);
  nulls.block<3, 1>(21, 3) = e_z.cross(z.segment<3>(23));
  EXPECT_LE((O * nulls).norm(), 1e-10 * O.norm() * nulls.norm());
  // And nothing else: the 16 rows of orders 0 … 3 span 24 − 4 − (what one landmark cannot
  // resolve) directions; each null vector is a true null vector, and a generic direction is
  // not.
  const Eigen::Matrix<double, 24, 1> generic = Eigen::Matrix<double, 24, 1>::Ones();
  EXPECT_GT((O * generic).norm(), 1e-3 * O.norm());
}

TEST(LandmarkInformation, MarginalHasTheTranslationAndYawNullSpace) {
  const sensor::Calibration rig = Rig();
  LandmarkModelOptions options;
  options.prior_std = 1e6;  // no prior: the marginal keeps the joint null space exactly
  const LandmarkInformation model(rig, options, 2);
  const LandmarkWindowState<double> x = Motion();
  const Eigen::MatrixXd I = model.Window(x, E2logCoefficients(2, 0.2));
  // δp = t (the landmark moves with it, and is marginalised), and yaw about gravity at the
  // origin with p = 0: δθ = R_WIᵀ e_z, δv = e_z × v.
  Eigen::Matrix<double, 21, 4> nulls = Eigen::Matrix<double, 21, 4>::Zero();
  nulls.topLeftCorner<3, 3>().setIdentity();
  nulls.block<3, 1>(3, 3) = x.R_WI.transpose() * Eigen::Vector3d::UnitZ();
  nulls.block<3, 1>(6, 3) = Eigen::Vector3d::UnitZ().cross(x.v_W);
  EXPECT_LE((nulls.transpose() * I * nulls).norm(), 1e-9 * I.norm());
  // Within one window of constant ω̂, p_IC along the rotation axis is not seen (a camera
  // offset along ω̂ moves with the landmark); the two directions across it are.
  const Eigen::Matrix3d I_pic = I.block<3, 3>(15, 15);
  const Eigen::Vector3d axis = x.omega.normalized();
  EXPECT_LE(axis.dot(I_pic * axis), 1e-9 * I.norm());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pic(I_pic);
  EXPECT_GT(pic.eigenvalues()(1), 1e-3 * I.norm());
  // The information scales with N.
  options.per_frame = 40;
  const LandmarkInformation fewer(rig, options, 2);
  EXPECT_LE((fewer.Window(x, E2logCoefficients(2, 0.2)) - 0.1 * I).norm(), 1e-12 * I.norm());
}

// The representative landmarks against the exact sum over N landmarks drawn as the simulator
// draws them (pixel uniform, depth uniform): their expectation agrees to the Monte Carlo
// error, and the grid converges.
TEST(LandmarkInformation, RepresentativeLandmarksMatchTheExactSumOverTheDistribution) {
  const sensor::Calibration rig = Rig();
  LandmarkModelOptions options;
  options.per_frame = 20000;
  const LandmarkWindowState<double> x = Motion();
  const Eigen::MatrixXd C = IntervalCoefficients(2, {0.0, 0.1});
  // Predicted σ of p_IC and θ_IC with a unit prior on everything else.
  const auto sigma = [](const Eigen::MatrixXd& I) {
    Eigen::MatrixXd B = I;
    B.diagonal().array() += 1.0;
    const Eigen::MatrixXd P = B.inverse();
    return Eigen::VectorXd(P.diagonal().segment<6>(15).cwiseSqrt());
  };
  Random rng(7);
  LandmarkSet drawn;
  for (int j = 0; j < options.per_frame; ++j) {
    const Eigen::Vector2d pixel(rng.Uniform(0.0, rig.camera.width),
                                rng.Uniform(0.0, rig.camera.height));
    drawn.p_C.push_back(rng.Uniform(options.min_depth, options.max_depth) *
                        rig.camera.Unproject(pixel));
  }
  LandmarkInformation exact(rig, options, 2);
  exact.SetLandmarks(drawn);
  const Eigen::VectorXd s_exact = sigma(exact.Window(x, C));
  Eigen::VectorXd previous;
  for (int grid = 1; grid <= 4; ++grid) {
    options.grid = grid;
    const LandmarkInformation representative(rig, options, 2);
    ASSERT_EQ(representative.landmarks().p_C.size(), static_cast<size_t>(grid * grid * grid));
    const Eigen::VectorXd s = sigma(representative.Window(x, C));
    const double error = ((s - s_exact).array() / s_exact.array()).abs().maxCoeff();
    std::cout << "grid " << grid << ": largest relative σ difference to the exact sum " << error
              << "\n";
    if (grid >= 2) {
      EXPECT_LT(error, 0.05) << "grid " << grid;
    }
    if (grid >= 3) {
      EXPECT_LT(((s - previous).array() / s.array()).abs().maxCoeff(), 0.02) << "grid " << grid;
    }
    previous = s;
  }
}

TEST(LandmarkInformation, AdjointMatchesCentralDifferences) {
  const sensor::Calibration rig = Rig();
  LandmarkModelOptions options;
  options.grid = 2;
  const LandmarkInformation model(rig, options, 2);
  const LandmarkWindowState<double> x0 = Motion();
  const Eigen::MatrixXd C = IntervalCoefficients(2, {0.0, 0.1});
  Eigen::MatrixXd I_bar = Eigen::MatrixXd::Random(21, 21);
  I_bar = (I_bar + I_bar.transpose()).eval();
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
  EXPECT_TRUE(testing::CheckJacobian(f, Eigen::Matrix<double, 12, 1>::Zero().eval(), analytic,
                                     {.absolute = 1e-6 * analytic.norm(), .relative = 1e-5}));
}

TEST(LandmarkInformation, RejectsInvalidInput) {
  sensor::Calibration rig = Rig();
  LandmarkModelOptions options;
  rig.pixel_noise = 0.0;
  EXPECT_THROW(LandmarkInformation(rig, options, 2), Error);
  rig = Rig();
  options.max_depth = 4.0;
  EXPECT_THROW(LandmarkInformation(rig, options, 2), Error);
  options = LandmarkModelOptions{};
  options.grid = 6;
  EXPECT_THROW(LandmarkInformation(rig, options, 2), Error);
  EXPECT_THROW(LandmarkInformation(rig, LandmarkModelOptions{}, 5), Error);
  EXPECT_THROW(LandmarkObservabilityMatrix<double>(Motion(), {0, 0, -1}, rig.T_IC_initial,
                                                   rig.camera, rig.baseline, 2),
               Error);
}

}  // namespace landmark

}  // namespace
}  // namespace oat
