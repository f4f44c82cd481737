#include "oat/observability/trajectory_objective.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "oat/model/visual_inertial_model.h"
#include "oat/observability/information.h"
#include "oat/observability/weights.h"
#include "oat/trajectory/random_trajectory.h"

namespace oat {
namespace {

using Vi = VisualInertialModel;

FlatTrajectory<double> TestTrajectory(std::uint64_t seed = 4, int num_points = 15) {
  RandomTrajectoryOptions options;
  options.seed = seed;
  options.num_control_points = num_points;
  return GenerateRandomTrajectory(options).trajectory;
}

Extrinsics TestExtrinsics() {
  Extrinsics e;
  e.p_IC = Eigen::Vector3d(0.08, -0.03, 0.05);
  e.q_IC = Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()));
  return e;
}

// The VI state and input at t, straight from the trajectory (independent of the objective's
// cached weights).
void StateAt(const FlatTrajectory<double>& traj, double t, const Extrinsics& e,
             Eigen::Matrix<double, 23, 1>* z, Eigen::Matrix<double, 6, 1>* u) {
  const FlatState<double> x = traj.StateAt(t);
  z->setZero();
  z->segment<3>(Vi::kP) = x.p_WI;
  z->segment<4>(Vi::kQ) = x.q_WI.coeffs();
  z->segment<3>(Vi::kV) = x.v_W;
  z->segment<3>(Vi::kPic) = e.p_IC;
  z->segment<4>(Vi::kQic) = e.q_IC.coeffs();
  *u << x.omega_I, x.a_m;
}

TEST(TrajectoryObjectiveTest, DeterministicEqualsGenericE2logOfSampledStates) {
  const FlatTrajectory<double> traj = TestTrajectory();
  ObservabilityOptions options;
  const ObservabilityObjective objective(options, TestExtrinsics(), traj);
  std::vector<Eigen::Matrix<double, 23, 1>> z;
  std::vector<Eigen::Matrix<double, 6, 1>> u;
  for (const double t : WindowStarts(traj.t0(), traj.duration(), options.window)) {
    z.emplace_back();
    u.emplace_back();
    StateAt(traj, t, TestExtrinsics(), &z.back(), &u.back());
  }
  const Eigen::MatrixXd W1 =
      KroneckerWeight(E2logCoefficients(2, 0.2), Eigen::MatrixXd::Identity(7, 7));
  const Eigen::MatrixXd A = E2logInformation(Vi{}, z, u, 2, W1, nullptr, LieMethod::kGeneric);
  const InformationReport report = objective.Report(traj.control_points());
  EXPECT_EQ(objective.num_windows(), 27);
  EXPECT_LT((report.information - A).norm(), 1e-10 * A.norm());
  EXPECT_NEAR(report.metric, (A.block<3, 3>(15, 15).trace()), 1e-9 * report.metric);
  EXPECT_NEAR(objective.Evaluate(traj.control_points()), report.metric, 1e-9 * report.metric);
  // Symmetric positive semidefinite, per window and in total.
  EXPECT_LT((A - A.transpose()).norm(), 1e-12 * A.norm());
  for (const Eigen::MatrixXd& A_n : report.per_window) {
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A_n).eigenvalues().minCoeff(),
              -1e-9 * A_n.norm());
  }
}

TEST(TrajectoryObjectiveTest, StochasticEqualsGenericRecursionOfSampledStates) {
  const FlatTrajectory<double> traj = TestTrajectory();
  ObservabilityOptions options;
  options.method = InformationMethod::kStochastic;
  const ObservabilityObjective objective(options, TestExtrinsics(), traj);
  const Vi model;
  const double dt = 1.0 / options.imu_rate;
  std::vector<StochasticWindow> windows;
  Eigen::Matrix<double, 12, 12> Qc = Eigen::Matrix<double, 12, 12>::Zero();
  const ImuNoiseDensities& q = options.imu_noise;
  Qc.diagonal() << Eigen::Vector3d::Constant(q.gyro * q.gyro),
      Eigen::Vector3d::Constant(q.accel * q.accel),
      Eigen::Vector3d::Constant(q.gyro_bias * q.gyro_bias),
      Eigen::Vector3d::Constant(q.accel_bias * q.accel_bias);
  for (const double t : WindowStarts(traj.t0(), traj.duration(), options.window)) {
    std::vector<Eigen::Matrix<double, 23, 1>> zs(80);
    std::vector<Eigen::Matrix<double, 6, 1>> us(80);
    for (int k = 0; k < 80; ++k) StateAt(traj, t + k * dt, TestExtrinsics(), &zs[k], &us[k]);
    StochasticWindow w;
    w.Phi = WindowTransition(model, zs, us, dt);  // dense, generic
    Eigen::Matrix<double, 21, 21> F;
    Eigen::Matrix<double, 21, 12> G;
    model.ErrorStateJacobians(zs[0], us[0], &F, &G);
    w.noise = G * Qc * G.transpose();
    w.O = ObservabilityMatrix(model, zs[0], us[0], 2, LieMethod::kGeneric);
    w.W2 = KroneckerWeight(IntervalCoefficients(2, MeasurementOffsets(traj.t0(), 10.0, t, 0.2)),
                           Eigen::MatrixXd::Identity(7, 7));
    windows.push_back(w);
  }
  const PriorStdDevs& p = options.prior;
  Eigen::VectorXd sigma(21);
  sigma << Eigen::Vector3d::Constant(p.position), Eigen::Vector3d::Constant(p.orientation),
      Eigen::Vector3d::Constant(p.velocity), Eigen::Vector3d::Constant(p.gyro_bias),
      Eigen::Vector3d::Constant(p.accel_bias), Eigen::Vector3d::Constant(p.p_IC),
      Eigen::Vector3d::Constant(p.q_IC);
  const Eigen::MatrixXd P0 = sigma.array().square().matrix().asDiagonal();
  const Eigen::MatrixXd B = StochasticInformation(windows, P0, 0.2);
  const InformationReport report = objective.Report(traj.control_points());
  EXPECT_LT((report.information - B).norm(), 1e-8 * B.norm());
  EXPECT_NEAR(objective.Evaluate(traj.control_points()), (B.block<3, 3>(15, 15).trace()),
              1e-8 * report.metric);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(B).eigenvalues().minCoeff(), 0.0);
}

// Every objective's gradient against central differences over all 60 control-point
// coordinates.
struct GradientCase {
  InformationMethod method;
  MetricKind kind;
  bool marginal;
  std::vector<std::string> selection;
};

void PrintTo(const GradientCase& c, std::ostream* os) {
  *os << InformationMethodName(c.method) << " " << MetricKindName(c.kind)
      << (c.marginal ? " marginal" : "") << " of " << c.selection.size() << " block(s)";
}

class ObjectiveGradientTest : public ::testing::TestWithParam<GradientCase> {};

TEST_P(ObjectiveGradientTest, MatchesCentralDifferences) {
  const GradientCase& gc = GetParam();
  const FlatTrajectory<double> traj = TestTrajectory(6);
  ObservabilityOptions options;
  options.method = gc.method;
  options.metric.kind = gc.kind;
  options.metric.marginal = gc.marginal;
  options.selection = gc.selection;
  const ObservabilityObjective objective(options, TestExtrinsics(), traj);
  Eigen::Matrix4Xd gradient;
  const double J = objective.Evaluate(traj.control_points(), &gradient);
  EXPECT_NEAR(J, objective.Evaluate(traj.control_points()), 1e-10 * std::abs(J));
  // The stochastic information is dominated by the prior (≈ 1/σ² ≫ its variation), so a
  // larger step keeps round-off below the truncation error there.
  const double h = gc.method == InformationMethod::kStochastic ? 2e-4 : 1e-5;
  double max_error = 0.0, max_gradient = 0.0;
  for (int i = 0; i < gradient.size(); ++i) {
    Eigen::Matrix4Xd plus = traj.control_points(), minus = traj.control_points();
    plus.data()[i] += h;
    minus.data()[i] -= h;
    const double fd = (objective.Evaluate(plus) - objective.Evaluate(minus)) / (2 * h);
    max_error = std::max(max_error, std::abs(fd - gradient.data()[i]));
    max_gradient = std::max(max_gradient, std::abs(fd));
  }
  EXPECT_GT(max_gradient, 0.0);
  EXPECT_LT(max_error, 1e-5 * max_gradient) << "J = " << J << ", max |∇J| = " << max_gradient;
}

INSTANTIATE_TEST_SUITE_P(
    Objectives, ObjectiveGradientTest,
    ::testing::Values(
        GradientCase{InformationMethod::kDeterministic, MetricKind::kTrace, false, {"p_IC"}},
        GradientCase{
            InformationMethod::kDeterministic, MetricKind::kLogDet, false, {"p_IC", "q_IC"}},
        GradientCase{InformationMethod::kDeterministic, MetricKind::kMinEig, true, {"p_IC"}},
        GradientCase{InformationMethod::kDeterministic, MetricKind::kInverseCond, false, {"p_IC"}},
        GradientCase{InformationMethod::kStochastic, MetricKind::kTrace, false, {"p_IC"}},
        GradientCase{InformationMethod::kStochastic, MetricKind::kLogDet, true, {"p_IC"}},
        GradientCase{InformationMethod::kStochastic, MetricKind::kMinEig, false, {"p_IC", "b_a"}}));

TEST(TrajectoryObjectiveTest, NoiseWeightingScalesTheOutputs) {
  const FlatTrajectory<double> traj = TestTrajectory();
  ObservabilityOptions options;
  const double plain =
      ObservabilityObjective(options, TestExtrinsics(), traj).Evaluate(traj.control_points());
  options.weight_by_measurement_noise = true;
  options.measurement_position_sigma = 0.1;
  options.measurement_orientation_sigma = 1e6;  // orientation outputs effectively ignored
  const double weighted =
      ObservabilityObjective(options, TestExtrinsics(), traj).Evaluate(traj.control_points());
  // tr over p_IC comes only from the position outputs, so it scales by 1 / σ_p².
  EXPECT_NEAR(weighted, plain / 0.01, 1e-6 * weighted);
}

TEST(TrajectoryObjectiveTest, BadOptionsNameTheField) {
  const FlatTrajectory<double> traj = TestTrajectory();
  const auto error = [&](const ObservabilityOptions& o) {
    try {
      ObservabilityObjective(o, TestExtrinsics(), traj);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ObservabilityOptions o;
  o.order = 5;
  EXPECT_THAT(error(o), ::testing::HasSubstr("order = 5"));
  o = {};
  o.selection = {"p_CI"};
  EXPECT_THAT(error(o), ::testing::HasSubstr("unknown block 'p_CI'"));
  o = {};
  o.method = InformationMethod::kStochastic;
  o.imu_rate = 333.0;
  EXPECT_THAT(error(o), ::testing::HasSubstr("imu_rate = 333"));
  o = {};
  o.window = 10.0;
  EXPECT_THAT(error(o), ::testing::HasSubstr("shorter than one window"));
  o = {};
  o.method = InformationMethod::kStochastic;
  o.prior.p_IC = 0.0;
  EXPECT_THAT(error(o), ::testing::HasSubstr("prior.p_IC = 0"));
  const ObservabilityObjective objective(ObservabilityOptions{}, TestExtrinsics(), traj);
  Eigen::Matrix4Xd bad = traj.control_points();
  bad(1, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(objective.Evaluate(bad), Error);
  EXPECT_THROW(objective.Evaluate(Eigen::Matrix4Xd::Zero(4, 10)), Error);
}

}  // namespace
}  // namespace oat
