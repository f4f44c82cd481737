#include "oat/objective/trajectory_objective.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "oat/common/test_jacobian.h"
#include "oat/common/yaml_archive.h"
#include "oat/model/imu_error_dynamics.h"
#include "oat/model/visual_inertial_model.h"
#include "oat/objective/test_objective.h"
#include "oat/objective/test_reference.h"
#include "oat/observability/information.h"
#include "oat/observability/visual_inertial_observability.h"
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

using testing::TestRig;

// The VI state and input at t, straight from the trajectory (independent of the objective's
// cached weights).
void StateAt(const FlatTrajectory<double>& traj, double t, const sensor::RigidTransform& T_IC,
             Eigen::Matrix<double, 23, 1>* z, Eigen::Matrix<double, 6, 1>* u) {
  const FlatState<double> x = traj.StateAt(t);
  z->setZero();
  z->segment<3>(Vi::kP) = x.p_WI;
  z->segment<4>(Vi::kQ) = x.q_WI.coeffs();
  z->segment<3>(Vi::kV) = x.v_W;
  z->segment<3>(Vi::kPic) = T_IC.p;
  z->segment<4>(Vi::kQic) = T_IC.q.coeffs();
  *u << x.omega_I, x.a_m;
}

TEST(TrajectoryObjectiveTest, DeterministicEqualsGenericE2logOfSampledStates) {
  const FlatTrajectory<double> traj = TestTrajectory();
  ObservabilityOptions options;
  const ObservabilityObjective objective(options, TestRig(), {}, traj);
  std::vector<Eigen::Matrix<double, 23, 1>> z;
  std::vector<Eigen::Matrix<double, 6, 1>> u;
  for (const double t : WindowStarts(traj.t0(), traj.duration(), options.window)) {
    z.emplace_back();
    u.emplace_back();
    StateAt(traj, t, TestRig().T_IC_initial, &z.back(), &u.back());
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
  const ObservabilityObjective objective(options, TestRig(), {}, traj);
  const Vi model;
  const sensor::Calibration rig = TestRig();
  const double dt = 1.0 / rig.imu_rate;
  std::vector<StochasticWindow> windows;
  Eigen::Matrix<double, 12, 12> Qc = Eigen::Matrix<double, 12, 12>::Zero();
  const sensor::ImuNoise& q = rig.imu_noise;
  Qc.diagonal() << Eigen::Vector3d::Constant(q.gyro_noise_density * q.gyro_noise_density),
      Eigen::Vector3d::Constant(q.accel_noise_density * q.accel_noise_density),
      Eigen::Vector3d::Constant(q.gyro_random_walk * q.gyro_random_walk),
      Eigen::Vector3d::Constant(q.accel_random_walk * q.accel_random_walk);
  for (const double t : WindowStarts(traj.t0(), traj.duration(), options.window)) {
    std::vector<Eigen::Matrix<double, 23, 1>> zs(80);
    std::vector<Eigen::Matrix<double, 6, 1>> us(80);
    for (int k = 0; k < 80; ++k) StateAt(traj, t + k * dt, TestRig().T_IC_initial, &zs[k], &us[k]);
    StochasticWindow w;
    w.Phi = WindowTransition(model, zs, us, dt);  // dense, generic
    Eigen::Matrix<double, 21, 21> F;
    Eigen::Matrix<double, 21, 12> G;
    model.ErrorStateJacobians(zs[0], us[0], &F, &G);
    w.noise = G * Qc * G.transpose();
    w.O = ObservabilityMatrix(model, zs[0], us[0], 2, LieMethod::kGeneric);
    const int n = static_cast<int>(windows.size());
    w.W2 = KroneckerWeight(IntervalCoefficients(2, MeasurementOffsets(10.0, n, 0.2)),
                           Eigen::MatrixXd::Identity(7, 7));
    windows.push_back(w);
  }
  const sensor::PriorStdDevs p;
  Eigen::VectorXd sigma(21);
  sigma << Eigen::Vector3d::Constant(p.position), Eigen::Vector3d::Constant(p.orientation),
      Eigen::Vector3d::Constant(p.velocity), Eigen::Vector3d::Constant(p.gyro_bias),
      Eigen::Vector3d::Constant(p.accel_bias), Eigen::Vector3d::Constant(rig.prior_std_p_IC),
      Eigen::Vector3d::Constant(rig.prior_std_q_IC);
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
  int order = 2;
  bool noise_weighted = false;
  ObservationModel model = ObservationModel::kPose;
  std::optional<bool> time_offset = std::nullopt;
  std::optional<MetricScale> scale = std::nullopt;
};

void PrintTo(const GradientCase& c, std::ostream* os) {
  *os << InformationMethodName(c.method) << " " << MetricKindName(c.kind)
      << (c.marginal ? " marginal" : "") << " of " << c.selection.size()
      << " block(s), r = " << c.order << (c.noise_weighted ? ", R⁻¹-weighted" : "")
      << (c.model == ObservationModel::kLandmarks ? ", landmark model" : "")
      << (c.time_offset.value_or(false) ? ", with t_d" : "")
      << (c.scale ? std::string(", scale ") + std::string(EnumName(*c.scale)) : "");
}

class ObjectiveGradientTest : public ::testing::TestWithParam<GradientCase> {};

TEST_P(ObjectiveGradientTest, MatchesCentralDifferences) {
  const GradientCase& gc = GetParam();
  // The landmark model on a shorter trajectory: its evaluations cost 5–10× the pose model's.
  const bool landmarks = gc.model == ObservationModel::kLandmarks;
  const FlatTrajectory<double> traj = landmarks ? TestTrajectory(3, 10) : TestTrajectory(6);
  ObservabilityOptions options;
  options.model = gc.model;
  options.method = gc.method;
  options.metric.kind = gc.kind;
  options.metric.marginal = gc.marginal;
  options.selection = gc.selection;
  options.order = gc.order;
  options.weight_by_measurement_noise = gc.noise_weighted;
  options.time_offset = gc.time_offset;
  options.metric.scale = gc.scale;
  const ObservabilityObjective objective(options, TestRig(), {}, traj);
  Eigen::Matrix4Xd gradient;
  const double J = objective.Evaluate(traj.control_points(), &gradient);
  EXPECT_NEAR(J, objective.Evaluate(traj.control_points()), 1e-10 * std::abs(J));
  // The stochastic information is dominated by the prior (≈ 1/σ² ≫ its variation), so a
  // larger step keeps round-off below the truncation error there.
  const double h = gc.method == InformationMethod::kStochastic ? 2e-4 : 1e-5;
  const Eigen::MatrixXd fd = oat::testing::NumericJacobian(
      [&](const Eigen::Matrix4Xd& c) { return objective.Evaluate(c); }, traj.control_points(),
      {.step = h});
  const double max_error = (fd.transpose() - gradient.reshaped()).cwiseAbs().maxCoeff();
  const double max_gradient = fd.cwiseAbs().maxCoeff();
  EXPECT_GT(max_gradient, 0.0);
  EXPECT_LT(max_error, 1e-5 * max_gradient) << "J = " << J << ", max |∇J| = " << max_gradient;
  RecordProperty("relative_error", ToString(max_error / max_gradient));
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
        GradientCase{InformationMethod::kStochastic, MetricKind::kMinEig, false, {"p_IC", "b_a"}},
        GradientCase{InformationMethod::kStochastic, MetricKind::kInverseCond, false, {"p_IC"}},
        GradientCase{InformationMethod::kDeterministic, MetricKind::kLogDet, true, {"p_IC"}},
        // r = 1: tr(p_IC) = Σ 3H + ⅔H³|ω|² has a real gradient (from r = 2 on, the |ω|² terms
        // cancel, see TraceOfTheCameraOffsetIsMotionInvariant).
        GradientCase{InformationMethod::kDeterministic, MetricKind::kTrace, false, {"p_IC"}, 1},
        GradientCase{InformationMethod::kDeterministic, MetricKind::kLogDet, true, {"p_IC"}, 4},
        GradientCase{InformationMethod::kStochastic, MetricKind::kTrace, false, {"p_IC"}, 2, true},
        GradientCase{
            InformationMethod::kStochastic, MetricKind::kAOptimal, true, {"p_IC"}, 2, true},
        // The landmark model (its own oracles are below and in information_test.cc).
        GradientCase{InformationMethod::kDeterministic,
                     MetricKind::kLogDet,
                     true,
                     {"p_IC"},
                     2,
                     false,
                     ObservationModel::kLandmarks},
        GradientCase{InformationMethod::kStochastic,
                     MetricKind::kTrace,
                     false,
                     {"p_IC", "q_IC"},
                     2,
                     false,
                     ObservationModel::kLandmarks},
        GradientCase{InformationMethod::kStochastic,
                     MetricKind::kAOptimal,
                     true,
                     {"p_IC"},
                     3,
                     false,
                     ObservationModel::kLandmarks},
        // The time offset t_d (issue 32): its column's jets and its velocity term, as a
        // selected block (prior-scaled) and as a nuisance; the scales without t_d.
        GradientCase{InformationMethod::kDeterministic,
                     MetricKind::kTrace,
                     false,
                     {"t_d"},
                     2,
                     false,
                     ObservationModel::kPose,
                     true},
        GradientCase{InformationMethod::kDeterministic,
                     MetricKind::kAOptimal,
                     true,
                     {"p_IC", "t_d"},
                     2,
                     false,
                     ObservationModel::kPose,
                     true},
        GradientCase{InformationMethod::kDeterministic,
                     MetricKind::kLogDet,
                     true,
                     {"p_IC"},
                     3,
                     false,
                     ObservationModel::kPose,
                     true},
        GradientCase{InformationMethod::kStochastic,
                     MetricKind::kAOptimal,
                     true,
                     {"p_IC", "q_IC", "t_d"},
                     2,
                     true,
                     ObservationModel::kPose,
                     true},
        GradientCase{InformationMethod::kStochastic,
                     MetricKind::kMinEig,
                     false,
                     {"t_d"},
                     2,
                     false,
                     ObservationModel::kPose,
                     true,
                     MetricScale::kUnit},
        GradientCase{InformationMethod::kDeterministic,
                     MetricKind::kAOptimal,
                     true,
                     {"p_IC", "q_IC"},
                     2,
                     false,
                     ObservationModel::kPose,
                     std::nullopt,
                     MetricScale::kPrior},
        // The landmark model with t_d (docs/math.md §13.6): 22 × 22 terms through the
        // adjoint's t_d step, as a selected block and as a nuisance, in both methods.
        GradientCase{InformationMethod::kDeterministic,
                     MetricKind::kTrace,
                     false,
                     {"t_d"},
                     2,
                     false,
                     ObservationModel::kLandmarks,
                     true,
                     MetricScale::kUnit},
        GradientCase{InformationMethod::kDeterministic,
                     MetricKind::kAOptimal,
                     true,
                     {"p_IC", "t_d"},
                     2,
                     false,
                     ObservationModel::kLandmarks,
                     true},
        GradientCase{InformationMethod::kStochastic,
                     MetricKind::kAOptimal,
                     true,
                     {"p_IC", "q_IC", "t_d"},
                     2,
                     false,
                     ObservationModel::kLandmarks,
                     true},
        GradientCase{InformationMethod::kStochastic,
                     MetricKind::kLogDet,
                     true,
                     {"p_IC"},
                     3,
                     false,
                     ObservationModel::kLandmarks,
                     true}));

// The closed-form path (written-out O, structured information-form recursion) against the
// implementation it replaced (jets through the Lie derivatives, covariance-form
// recursion), kept as testing::ReferenceObjective: the same J and gradient to 1e-10 relative on
// random trajectories, for every method, metric kind and marginal setting.
TEST(TrajectoryObjectiveTest, EqualsTheReferenceImplementation) {
  struct Case {
    int order;
    bool noise_weighted;
    std::vector<std::string> selection;
  };
  const std::vector<Case> cases = {
      {2, false, {"p_IC"}}, {1, false, {"p_IC", "q_IC"}}, {3, true, {"p_IC", "b_a"}}};
  for (const std::uint64_t seed : {1u, 7u}) {
    const FlatTrajectory<double> traj = TestTrajectory(seed, 12);
    for (const InformationMethod method :
         {InformationMethod::kDeterministic, InformationMethod::kStochastic}) {
      for (const MetricKind kind : {MetricKind::kTrace, MetricKind::kLogDet, MetricKind::kMinEig,
                                    MetricKind::kInverseCond}) {
        for (const bool marginal : {false, true}) {
          for (const Case& c : cases) {
            ObservabilityOptions options;
            options.method = method;
            options.metric.kind = kind;
            options.metric.marginal = marginal;
            options.order = c.order;
            options.selection = c.selection;
            options.weight_by_measurement_noise = c.noise_weighted;
            const ObservabilityObjective objective(options, TestRig(), {}, traj);
            const testing::ReferenceObjective reference(options, TestRig(), {}, traj);
            Eigen::Matrix4Xd g, g_ref;
            const double J = objective.Evaluate(traj.control_points(), &g);
            const double J_ref = reference.Evaluate(traj.control_points(), &g_ref);
            const std::string what =
                std::string(InformationMethodName(method)) + " " +
                std::string(MetricKindName(kind)) + (marginal ? " marginal" : "") +
                " r = " + std::to_string(c.order) + " seed " + std::to_string(seed);
            EXPECT_NEAR(J, J_ref, 1e-10 * std::abs(J_ref)) << what;
            EXPECT_NEAR(objective.Evaluate(traj.control_points()), J, 1e-12 * std::abs(J)) << what;
            // Relative to the larger of ‖∇J‖∞ and |J|: where a metric barely depends on the
            // motion (tr of p_IC, docs/observability.md) the gradient is ~1e-6 |J| and both
            // implementations round at ~1e-13 |J| (measured: at most 5e-13 |J|).
            const double scale = g_ref.cwiseAbs().maxCoeff();
            EXPECT_LE((g - g_ref).cwiseAbs().maxCoeff(), 1e-10 * std::max(scale, std::abs(J_ref)))
                << what;
          }
        }
      }
    }
  }
}

TEST(TrajectoryObjectiveTest, NoiseWeightingScalesTheOutputs) {
  const FlatTrajectory<double> traj = TestTrajectory();
  ObservabilityOptions options;
  const double plain =
      ObservabilityObjective(options, TestRig(), {}, traj).Evaluate(traj.control_points());
  options.weight_by_measurement_noise = true;
  sensor::Calibration rig = TestRig();
  rig.pose_position_noise = 0.1;
  // Any orientation σ (it must be an angle, at most π/2): tr over p_IC does not see it.
  rig.pose_orientation_noise = 1.5;
  const double weighted =
      ObservabilityObjective(options, rig, {}, traj).Evaluate(traj.control_points());
  // tr over p_IC comes only from the position outputs, so it scales by 1 / σ_p².
  EXPECT_NEAR(weighted, plain / 0.01, 1e-6 * weighted);
  // tr over q_IC comes only from the quaternion outputs: it scales by 1 / (σ_θ / 2)².
  options = {};
  options.selection = {"q_IC"};
  const double plain_q =
      ObservabilityObjective(options, TestRig(), {}, traj).Evaluate(traj.control_points());
  options.weight_by_measurement_noise = true;
  rig.pose_position_noise = 1e6;
  rig.pose_orientation_noise = 0.02;
  const double weighted_q =
      ObservabilityObjective(options, rig, {}, traj).Evaluate(traj.control_points());
  EXPECT_NEAR(weighted_q, plain_q / (0.01 * 0.01), 1e-6 * weighted_q);
}

// A property of the paper's deterministic objective worth pinning down: ∂(position output)/∂p_IC
// along the flow is R(t), orthonormal, so ∫₀ᴴ tr(∇hᵀ∇h) over the p_IC columns is exactly 3H
// whatever the motion. The truncated series keeps that up to O(H⁵ |ω|⁴) from r = 2 on (the
// ⅔H³|ω|² of the (1,1) block cancels against the (0,2) blocks): tr(A_Ξ[p_IC]) ≈ 3NH.
TEST(TrajectoryObjectiveTest, TraceOfTheCameraOffsetIsMotionInvariant) {
  ObservabilityOptions options;
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    const FlatTrajectory<double> traj = TestTrajectory(seed);
    const ObservabilityObjective objective(options, TestRig(), {}, traj);
    const double J = objective.Evaluate(traj.control_points());
    EXPECT_NEAR(J, 3.0 * objective.num_windows() * options.window, 1e-3) << "seed " << seed;
  }
}

// The window and camera times are relative to t0: shifting the whole trajectory in time
// (to a Unix-timestamp-sized t0) changes no metric.
TEST(TrajectoryObjectiveTest, MetricsDoNotDependOnTheStartTime) {
  const FlatTrajectory<double> traj = TestTrajectory();
  const FlatTrajectory<double> shifted(traj.order(), 1.7e9, traj.knot_spacing(),
                                       traj.control_points());
  for (const InformationMethod method :
       {InformationMethod::kDeterministic, InformationMethod::kStochastic}) {
    ObservabilityOptions options;
    options.method = method;
    const double a =
        ObservabilityObjective(options, TestRig(), {}, traj).Evaluate(traj.control_points());
    const double b =
        ObservabilityObjective(options, TestRig(), {}, shifted).Evaluate(shifted.control_points());
    EXPECT_NEAR(a, b, 1e-6 * a) << InformationMethodName(method);
  }
}

TEST(TrajectoryObjectiveTest, BadOptionsNameTheField) {
  const FlatTrajectory<double> traj = TestTrajectory();
  const auto error = [&](const ObservabilityOptions& o, const sensor::Calibration& rig = TestRig(),
                         const sensor::PriorStdDevs& prior = {}) {
    try {
      ObservabilityObjective(o, rig, prior, traj);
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
  o.window = 10.0;
  EXPECT_THAT(error(o),
              ::testing::HasSubstr("observability.window = 10: longer than the trajectory"));
  o = {};
  o.selection = {"p_IC", "p_IC"};
  EXPECT_THAT(error(o), ::testing::HasSubstr("named twice"));
  // The rig's fields, named as in calibration.yaml.
  o = {};
  o.method = InformationMethod::kStochastic;
  sensor::Calibration rig = TestRig();
  rig.imu_rate = 333.0;
  EXPECT_THAT(error(o, rig), ::testing::HasSubstr("imu.rate = 333"));
  rig.imu_rate = 1.5e10;  // refused by the rig itself (sensor::kMaxImuRate)
  EXPECT_THAT(error(o, rig), ::testing::HasSubstr("imu.rate = 1.5e+10: must be in [0.01, 1e+05]"));
  rig.imu_rate = 1e5;  // the highest rate a rig takes, over a 2 s window
  o.window = 2.0;
  EXPECT_THAT(error(o, rig), ::testing::HasSubstr("more than 1e5 IMU steps"));
  o.window = ObservabilityOptions{}.window;
  rig = TestRig();
  rig.camera_rate = 1e8;
  EXPECT_THAT(error(o, rig), ::testing::HasSubstr("camera.rate = 1e+08"));
  rig = TestRig();
  rig.imu_noise.gyro_noise_density = -1.0;
  EXPECT_THAT(error(o, rig), ::testing::HasSubstr("imu.gyro_noise_density = -1"));
  rig = TestRig();
  rig.T_IC_initial.p.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(error(ObservabilityOptions{}, rig), ::testing::HasSubstr("extrinsics.initial.p"));
  rig = TestRig();
  rig.prior_std_p_IC = 0.0;
  EXPECT_THAT(error(o, rig), ::testing::HasSubstr("extrinsics.prior_std_p_IC = 0"));
  EXPECT_EQ(error(ObservabilityOptions{}, rig), "no error");  // E²LOG has no prior
  sensor::PriorStdDevs prior;
  prior.velocity = 0.0;
  EXPECT_THAT(error(o, TestRig(), prior), ::testing::HasSubstr("prior.velocity = 0"));
  o = {};
  o.weight_by_measurement_noise = true;
  rig = TestRig();
  rig.pose_position_noise = 0.0;
  EXPECT_THAT(error(o, rig), ::testing::HasSubstr("pose_sensor.position_noise"));
  const ObservabilityObjective objective(ObservabilityOptions{}, TestRig(), {}, traj);
  Eigen::Matrix4Xd bad = traj.control_points();
  bad(1, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(objective.Evaluate(bad), Error);
  EXPECT_THROW(objective.Evaluate(Eigen::Matrix4Xd::Zero(4, 10)), Error);
}

// The stochastic objective plans for the rig it is given: its IMU noise and camera rate
// enter Q_c and W2, so a noisier IMU or a slower camera changes the metric.
TEST(TrajectoryObjectiveTest, StochasticObjectiveFollowsTheRig) {
  const FlatTrajectory<double> traj = TestTrajectory();
  ObservabilityOptions options;
  options.method = InformationMethod::kStochastic;
  options.selection = {"p_IC", "q_IC"};
  const sensor::Calibration rig = TestRig();
  const double base =
      ObservabilityObjective(options, rig, {}, traj).Evaluate(traj.control_points());
  sensor::Calibration noisy = rig;
  noisy.imu_noise.accel_noise_density *= 10.0;
  noisy.imu_noise.gyro_noise_density *= 10.0;
  const double noisier =
      ObservabilityObjective(options, noisy, {}, traj).Evaluate(traj.control_points());
  EXPECT_LT(noisier, base * (1.0 - 1e-6));  // more process noise, less information
  sensor::Calibration slow = rig;
  slow.camera_rate = 5.0;
  const double slower =
      ObservabilityObjective(options, slow, {}, traj).Evaluate(traj.control_points());
  EXPECT_LT(slower, base * (1.0 - 1e-6));  // half the measurements
}

// The landmark model (model: landmarks; docs/math.md §13): the predicted σ of a hovering
// vehicle against a Kalman filter that carries the landmarks as states, and the track
// length's frame count (its gradients are among ObjectiveGradientTest's cases).

FlatTrajectory<double> ShortTrajectory() {
  RandomTrajectoryOptions options;
  options.seed = 3;
  options.num_control_points = 10;
  return GenerateRandomTrajectory(options).trajectory;
}

// A hovering vehicle: the interval filter on the landmark model against a discrete Kalman
// filter on the same model that carries the representative landmarks as states (prior σ_ℓ),
// updates them with their pixels at every camera frame, propagates the IMU error state at
// every IMU step, and drops (marginalises) them at the end of each window.
TEST(LandmarkPrediction, HoverMatchesAKalmanFilterWithLandmarkStates) {
  const sensor::Calibration rig = TestRig();
  const sensor::PriorStdDevs prior;
  Eigen::Matrix4Xd c(4, 11);  // 1.5 s, 7 windows
  for (int i = 0; i < c.cols(); ++i) c.col(i) << 0.3, -0.2, 2.0, 0.4;
  const FlatTrajectory<double> hover(5, 0.25, 0.5, c);
  ObservabilityOptions options = PredictionOptions({});
  options.model = ObservationModel::kLandmarks;
  options.landmarks.per_frame = 40;
  // A prior of metres, not the default 100 m, keeps the covariance-form filter well
  // conditioned (σ_ℓ² against the IMU state's 1e-6).
  options.landmarks.prior_std = 5.0;
  options.landmarks.track_length = 0.0;  // each landmark lives one window, as in the filter below
  options.selection = {"p_IC", "q_IC", "v_W"};
  const ObservabilityObjective objective(options, rig, prior, hover);
  const Eigen::VectorXd predicted = PredictedStdDevs(objective.Report(c));

  const LandmarkInformation landmarks(rig, options.landmarks, 0);
  const LandmarkSet& set = landmarks.landmarks();
  const int M = static_cast<int>(set.p_C.size());
  const int n = 21 + 3 * M;
  const FlatState<double> x = hover.StateAt(1.0);
  const LandmarkWindowState<double> state{x.R_WI, x.v_W, x.omega_I, x.a_m};
  std::vector<Eigen::MatrixXd> H(M);
  for (int j = 0; j < M; ++j) {
    const Eigen::MatrixXd O = LandmarkObservabilityMatrix<double>(
        state, set.p_C[j], rig.T_IC_initial, rig.camera, rig.baseline, 0);
    H[j] = Eigen::MatrixXd::Zero(4, n);
    H[j].leftCols(21) = O.leftCols(21);
    H[j].middleCols(21 + 3 * j, 3) = O.rightCols(3);
  }
  Eigen::Matrix<double, 23, 1> z = Eigen::Matrix<double, 23, 1>::Zero();
  z.segment<4>(VisualInertialModel::kQ) = x.q_WI.coeffs();
  z.segment<4>(VisualInertialModel::kQic) = rig.T_IC_initial.q.coeffs();
  Eigen::Matrix<double, 6, 1> u;
  u << x.omega_I, x.a_m;
  Eigen::Matrix<double, 21, 21> F;
  Eigen::Matrix<double, 21, 12> G;
  VisualInertialModel{}.ErrorStateJacobians(z, u, &F, &G);
  const double dt = 1.0 / rig.imu_rate;
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(n, n);
  Phi.topLeftCorner(21, 21) += dt * F;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
  Q.diagonal().head<15>() = dt * ImuNoiseIntensity(rig.imu_noise);

  const int steps_per_window = static_cast<int>(std::round(options.window * rig.imu_rate));
  const int steps_per_frame = static_cast<int>(std::round(rig.imu_rate / rig.camera_rate));
  const double sigma_l = options.landmarks.prior_std;
  Eigen::MatrixXd Phi_window = Eigen::MatrixXd::Identity(n, n);
  for (int k = 0; k < steps_per_window; ++k) Phi_window = (Phi * Phi_window).eval();
  // `interval`: the interval filter's timing (the window's noise H Φ S Φᵀ injected at its
  // start, each frame's Jacobian carried back to the start by Φ(τ)); otherwise the plain
  // filter (noise at every IMU step, each frame updated when it is taken).
  const auto kalman = [&](bool interval) {
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, n);
    P.topLeftCorner(21, 21) = prior.WithExtrinsics(rig).array().square().matrix().asDiagonal();
    for (int w = 0; w < objective.num_windows(); ++w) {
      P.rightCols(3 * M).setZero();
      P.bottomRows(3 * M).setZero();
      // Landmark j stands for w_j landmarks: w_j Ĩ(W, σ_ℓ⁻²) = Ĩ(w_j W, w_j σ_ℓ⁻²), so its
      // pixels have variance σ²/w_j and its prior σ_ℓ²/w_j.
      for (int j = 0; j < M; ++j) {
        P.block(21 + 3 * j, 21 + 3 * j, 3, 3)
            .diagonal()
            .setConstant(sigma_l * sigma_l / set.weight[j]);
      }
      if (interval) {
        P += options.window / dt * Phi_window * Q * Phi_window.transpose();
      }
      Eigen::MatrixXd Phi_tau = Eigen::MatrixXd::Identity(n, n);  // Φ(τ) since the start
      for (int k = 0; k < steps_per_window; ++k) {
        if (k % steps_per_frame == 0) {
          for (int j = 0; j < M; ++j) {
            const Eigen::MatrixXd Hj = interval ? Eigen::MatrixXd(H[j] * Phi_tau) : H[j];
            const double r = rig.pixel_noise * rig.pixel_noise / set.weight[j];
            const Eigen::MatrixXd S = Hj * P * Hj.transpose() + r * Eigen::MatrixXd::Identity(4, 4);
            const Eigen::MatrixXd K = P * Hj.transpose() * S.inverse();
            const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n) - K * Hj;
            P = (A * P * A.transpose() + r * K * K.transpose()).eval();  // Joseph form
          }
        }
        Phi_tau = (Phi * Phi_tau).eval();
        if (!interval) P = (Phi * P * Phi.transpose() + Q).eval();
      }
      if (interval) P = (Phi_window * P * Phi_window.transpose()).eval();
    }
    Eigen::VectorXd sigma(9);
    sigma << P.diagonal().segment<3>(15).cwiseSqrt(), P.diagonal().segment<3>(18).cwiseSqrt(),
        P.diagonal().segment<3>(6).cwiseSqrt();
    return sigma;
  };
  // The same recursion in covariance form, with the landmarks as states instead of Schur
  // complements and exact transitions instead of Lie series: equal to rounding.
  const Eigen::VectorXd same_timing = kalman(true);
  // The plain filter: the interval filter's one approximation here is the noise timing (at
  // the start of each window, not spread over it). The extrinsics agree to 2e-5; the
  // velocity, which the noise drives directly, is 1–5 % optimistic (measured).
  const Eigen::VectorXd plain = kalman(false);
  std::cout << "predicted / Kalman σ (p_IC, θ_IC, v): same timing "
            << (predicted.array() / same_timing.array()).transpose() << "; plain "
            << (predicted.array() / plain.array()).transpose() << "\n";
  for (int i = 0; i < 9; ++i) {
    // Measured: within 1e-6 (extrinsics) and 7e-4 (velocity: the Lie series against the
    // exact Φ(τ) over a window).
    EXPECT_NEAR(predicted(i) / same_timing(i), 1.0, i < 6 ? 1e-5 : 1e-3)
        << "coordinate " << i << ": predicted " << predicted(i) << ", Kalman " << same_timing(i);
    EXPECT_NEAR(predicted(i) / plain(i), 1.0, i < 6 ? 1e-4 : 0.05)
        << "coordinate " << i << ": predicted " << predicted(i) << ", Kalman " << plain(i);
    EXPECT_LE(predicted(i), plain(i) * 1.001) << "coordinate " << i;
  }
  // And the landmarks matter: ten times as many shrink σ(θ_IC) (p_IC is barely seen while
  // hovering, without rotation).
  options.landmarks.per_frame = 400;
  const Eigen::VectorXd more =
      PredictedStdDevs(ObservabilityObjective(options, rig, prior, hover).Report(c));
  EXPECT_LT(more(3), 0.8 * predicted(3));
}

// The interval filter counts frames: tracks of 0.25 s and 0.3 s both see the camera at
// τ = 0, 0.1, 0.2 s, so the window starts the same share of landmarks (2 frames of 3) and the
// predictions are equal; a 0.4 s track (4 frames) predicts less σ than a 0.2 s one (2 frames).
TEST(LandmarkPrediction, TracksCountCameraFrames) {
  const FlatTrajectory<double> traj = ShortTrajectory();
  ObservabilityOptions options = PredictionOptions({});
  options.model = ObservationModel::kLandmarks;
  options.landmarks.per_frame = 40;
  const auto sigma = [&](double track) {
    options.landmarks.track_length = track;
    return Eigen::VectorXd(PredictedStdDevs(
        ObservabilityObjective(options, TestRig(), {}, traj).Report(traj.control_points())));
  };
  const Eigen::VectorXd a = sigma(0.25), b = sigma(0.3);
  EXPECT_LE((a - b).norm(), 1e-12 * a.norm()) << a.transpose() << " / " << b.transpose();
  EXPECT_LT(sigma(0.4).norm(), sigma(0.2).norm());
  EXPECT_EQ(sigma(0.0), sigma(0.2));  // 0: one window
}

TEST(LandmarkPrediction, BadOptionsNameTheField) {
  const FlatTrajectory<double> traj = ShortTrajectory();
  ObservabilityOptions options;
  options.model = ObservationModel::kLandmarks;
  sensor::Calibration rig = TestRig();
  rig.pixel_noise = 0.0;
  try {
    ObservabilityObjective(options, rig, {}, traj);
    FAIL() << "accepted a zero pixel noise";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera.pixel_noise"), std::string::npos) << e.what();
  }
  options.landmarks.min_depth = 8.0;
  try {
    ObservabilityObjective(options, TestRig(), {}, traj);
    FAIL() << "accepted max_depth < min_depth";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("landmarks.max_depth"), std::string::npos) << e.what();
  }
  options.landmarks = {};
  EXPECT_THROW(testing::ReferenceObjective(options, TestRig(), {}, traj), Error);
}

// --- The camera–IMU time offset t_d (issue 32) ---

// O with t_d from parts independent of the written-out O: the generic O (jets through the
// Taylor-mode Lie derivatives) of the 21 states, and as column 21 the model's closed-form
// L^{i+1} (∂L^i/∂t_d at t_d = 0; Taylor mode checks that closed form in the observability
// tests).
Eigen::MatrixXd GenericOWithTimeOffset(const Eigen::Matrix<double, 23, 1>& z,
                                       const Eigen::Matrix<double, 6, 1>& u, int order) {
  const Vi model;
  Eigen::MatrixXd O(7 * (order + 1), 22);
  O.leftCols(21) = ObservabilityMatrix(model, z, u, order, LieMethod::kGeneric);
  LieMatrix<Vi, double> L;
  LieDerivatives(model, z, u, order + 1, LieMethod::kClosedForm, &L);
  for (int i = 0; i <= order; ++i) O.block<7, 1>(7 * i, 21) = L.col(i + 1);
  return O;
}

// Both methods with t_d against E²LOG summed by hand and the covariance-form recursion of
// information.h, with Φ and G Q_c Gᵀ padded by t_d's identity and zero rows and σ_td in P_0.
TEST(TimeOffsetObjectiveTest, EqualsTheGenericModelOfSampledStates) {
  const FlatTrajectory<double> traj = TestTrajectory();
  sensor::Calibration rig = TestRig();
  rig.timeshift_prior_std = 0.004;
  const Vi model;
  const double dt = 1.0 / rig.imu_rate;
  const std::vector<double> starts = WindowStarts(traj.t0(), traj.duration(), 0.2);
  Eigen::Matrix<double, 12, 12> Qc = Eigen::Matrix<double, 12, 12>::Zero();
  const sensor::ImuNoise& q = rig.imu_noise;
  Qc.diagonal() << Eigen::Vector3d::Constant(q.gyro_noise_density * q.gyro_noise_density),
      Eigen::Vector3d::Constant(q.accel_noise_density * q.accel_noise_density),
      Eigen::Vector3d::Constant(q.gyro_random_walk * q.gyro_random_walk),
      Eigen::Vector3d::Constant(q.accel_random_walk * q.accel_random_walk);
  const Eigen::MatrixXd W1 =
      KroneckerWeight(E2logCoefficients(2, 0.2), Eigen::MatrixXd::Identity(7, 7));
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(22, 22);
  std::vector<StochasticWindow> windows;
  for (size_t n = 0; n < starts.size(); ++n) {
    std::vector<Eigen::Matrix<double, 23, 1>> zs(80);
    std::vector<Eigen::Matrix<double, 6, 1>> us(80);
    for (int k = 0; k < 80; ++k)
      StateAt(traj, starts[n] + k * dt, rig.T_IC_initial, &zs[k], &us[k]);
    const Eigen::MatrixXd O = GenericOWithTimeOffset(zs[0], us[0], 2);
    A += O.transpose() * W1 * O;
    StochasticWindow w;
    w.Phi = Eigen::MatrixXd::Identity(22, 22);
    w.Phi.topLeftCorner(21, 21) = WindowTransition(model, zs, us, dt);
    Eigen::Matrix<double, 21, 21> F;
    Eigen::Matrix<double, 21, 12> G;
    model.ErrorStateJacobians(zs[0], us[0], &F, &G);
    w.noise = Eigen::MatrixXd::Zero(22, 22);
    w.noise.topLeftCorner(21, 21) = G * Qc * G.transpose();
    w.O = O;
    w.W2 =
        KroneckerWeight(IntervalCoefficients(2, MeasurementOffsets(10.0, static_cast<int>(n), 0.2)),
                        Eigen::MatrixXd::Identity(7, 7));
    windows.push_back(w);
  }
  Eigen::VectorXd sigma(22);
  sigma << sensor::PriorStdDevs{}.WithExtrinsics(rig), 0.004;
  const Eigen::MatrixXd B = StochasticInformation(
      windows, Eigen::MatrixXd(sigma.array().square().matrix().asDiagonal()), 0.2);

  ObservabilityOptions options;
  options.time_offset = true;
  options.selection = {"p_IC", "t_d"};
  const InformationReport e2log =
      ObservabilityObjective(options, rig, {}, traj).Report(traj.control_points());
  ASSERT_EQ(e2log.information.rows(), 22);
  EXPECT_LT((e2log.information - A).norm(), 1e-10 * A.norm());
  RecordProperty("e2log_relative", ToString((e2log.information - A).norm() / A.norm()));
  EXPECT_GT(A(21, 21), 0.0);
  options.method = InformationMethod::kStochastic;
  const InformationReport filter =
      ObservabilityObjective(options, rig, {}, traj).Report(traj.control_points());
  ASSERT_EQ(filter.information.rows(), 22);
  EXPECT_LT((filter.information - B).norm(), 1e-8 * B.norm());
  RecordProperty("filter_relative", ToString((filter.information - B).norm() / B.norm()));
  EXPECT_GT(B(21, 21), 1.0 / (0.004 * 0.004));  // the prior and the information of the motion
  EXPECT_EQ(filter.selection, (std::vector<int>{15, 16, 17, 21}));
}

// With time_offset absent or false the objective is the 21-state one, to the last bit, for
// both models.
TEST(TimeOffsetObjectiveTest, AbsentIsBitIdenticalToFalse) {
  for (const auto& [model, method] :
       {std::pair{ObservationModel::kPose, InformationMethod::kDeterministic},
        std::pair{ObservationModel::kPose, InformationMethod::kStochastic},
        std::pair{ObservationModel::kLandmarks, InformationMethod::kDeterministic},
        std::pair{ObservationModel::kLandmarks, InformationMethod::kStochastic}}) {
    const FlatTrajectory<double> traj =
        model == ObservationModel::kLandmarks ? TestTrajectory(3, 10) : TestTrajectory(6);
    ObservabilityOptions absent;
    absent.model = model;
    absent.method = method;
    absent.metric.kind = MetricKind::kAOptimal;
    absent.metric.marginal = true;
    absent.selection = {"p_IC", "q_IC"};
    ObservabilityOptions off = absent;
    off.time_offset = false;
    const ObservabilityObjective a(absent, TestRig(), {}, traj), b(off, TestRig(), {}, traj);
    Eigen::Matrix4Xd g_a, g_b;
    const double J_a = a.Evaluate(traj.control_points(), &g_a);
    EXPECT_EQ(J_a, b.Evaluate(traj.control_points(), &g_b));
    EXPECT_TRUE(g_a == g_b);
    const InformationReport r = b.Report(traj.control_points());
    EXPECT_EQ(r.information.rows(), 21);
    EXPECT_EQ(r.scale.size(), 0);
    EXPECT_EQ(r.metric, J_a);
  }
  // Absent fields stay absent from a written configuration.
  const YAML::Node written = WriteYaml(ObservabilityOptions{});
  EXPECT_FALSE(written["time_offset"].IsDefined());
  EXPECT_FALSE(written["metric"]["scale"].IsDefined());
  ObservabilityOptions on;
  on.time_offset = true;
  on.metric.scale = MetricScale::kPrior;
  const YAML::Node written_on = WriteYaml(on);
  EXPECT_EQ(written_on["time_offset"].as<std::string>(), "true");
  EXPECT_EQ(written_on["metric"]["scale"].as<std::string>(), "prior");
}

TEST(TimeOffsetObjectiveTest, SelectionNeedsTheOption) {
  const FlatTrajectory<double> traj = TestTrajectory();
  const auto error = [&](const ObservabilityOptions& o) {
    try {
      ObservabilityObjective(o, TestRig(), {}, traj);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ObservabilityOptions o;
  o.selection = {"p_IC", "t_d"};
  EXPECT_THAT(error(o),
              ::testing::HasSubstr("selection: block 't_d' needs time_offset: true (time_offset "
                                   "is absent)"));
  o.time_offset = false;
  EXPECT_THAT(error(o), ::testing::HasSubstr("(time_offset is false)"));
  o.time_offset = true;
  EXPECT_EQ(error(o), "no error");
  o.selection = {"t_x"};
  EXPECT_THAT(error(o), ::testing::HasSubstr("unknown block 't_x' (p_WI, q_WI, v_W, b_g, b_a, "
                                             "p_IC, q_IC, t_d)"));
  // The landmark model has t_d too (its 22 × 22 terms are tested below).
  o.selection = {"p_IC", "t_d"};
  o.model = ObservationModel::kLandmarks;
  EXPECT_EQ(error(o), "no error");
  o.time_offset = std::nullopt;
  EXPECT_THAT(error(o), ::testing::HasSubstr("(time_offset is absent)"));
  // A prior scale needs a prior: the deterministic method otherwise allows σ = 0.
  o = {};
  o.selection = {"p_IC"};
  o.metric.scale = MetricScale::kPrior;
  sensor::Calibration rig = TestRig();
  rig.prior_std_p_IC = 0.0;
  try {
    ObservabilityObjective(o, rig, {}, traj);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("extrinsics.prior_std_p_IC = 0: must be > 0 for "
                                               "metric.scale: prior"));
  }
}

// The landmark model's E²LOG terms with t_d, window by window, against the 21-state
// objective's and the flow's tangent f = (v_W, ω_I, a_W) taken from the spline: a time shift
// of the images is a shift of the state along its flow, so each 22 × 22 term T_n has the
// null vector [−f_n, 1] and is [S_n, S_n f_n; f_nᵀ S_n, f_nᵀ S_n f_n] with S_n the 21-state
// term (its δz block, the same Schur complement). And the sum has t_d information the single
// windows do not pin: its marginal is positive on a turning trajectory.
TEST(TimeOffsetObjectiveTest, LandmarkTermsAreTheFlowShiftedTwentyOneStateTerms) {
  const FlatTrajectory<double> traj = TestTrajectory(3, 10);
  ObservabilityOptions options;
  options.model = ObservationModel::kLandmarks;
  options.selection = {"p_IC"};
  const InformationReport without =
      ObservabilityObjective(options, TestRig(), {}, traj).Report(traj.control_points());
  options.time_offset = true;
  const InformationReport with =
      ObservabilityObjective(options, TestRig(), {}, traj).Report(traj.control_points());
  ASSERT_EQ(with.information.rows(), 22);
  ASSERT_EQ(with.per_window.size(), without.per_window.size());
  double worst_block = 0.0, worst_column = 0.0, worst_corner = 0.0;
  for (size_t n = 0; n < with.per_window.size(); ++n) {
    const Eigen::MatrixXd& T = with.per_window[n];
    const Eigen::MatrixXd& S = without.per_window[n];
    ASSERT_EQ(T.rows(), 22);
    const FlatState<double> x = traj.StateAt(with.window_starts[n]);
    Eigen::VectorXd f = Eigen::VectorXd::Zero(21);
    f << x.v_W, x.omega_I, x.a_W, Eigen::VectorXd::Zero(12);
    const double size = S.norm();
    worst_block = std::max(worst_block, (T.topLeftCorner(21, 21) - S).norm() / size);
    worst_column = std::max(worst_column, (T.col(21).head(21) - S * f).norm() / size);
    worst_corner = std::max(worst_corner, std::abs(T(21, 21) - f.dot(S * f)) / size);
  }
  EXPECT_LT(worst_block, 1e-12);
  EXPECT_LT(worst_column, 1e-8);
  EXPECT_LT(worst_corner, 1e-8);
  RecordProperty("delta_z_block_relative", ToString(worst_block));
  RecordProperty("t_d_column_relative", ToString(worst_column));
  RecordProperty("t_d_corner_relative", ToString(worst_corner));
  MetricOptions marginal;
  marginal.kind = MetricKind::kTrace;
  marginal.marginal = true;
  const double td_marginal = EvaluateMetric(with.information, {Vi::kDtd}, marginal);
  EXPECT_GT(td_marginal, 1e-6 * with.information(21, 21));
  RecordProperty("t_d_marginal_over_sub", ToString(td_marginal / with.information(21, 21)));
}

// A trajectory through control points on a line: constant velocity v, level, no rotation.
FlatTrajectory<double> StraightLine(const Eigen::Vector3d& step) {
  const FlatTrajectory<double> shape = TestTrajectory();
  Eigen::Matrix4Xd c(4, shape.num_control_points());
  for (int j = 0; j < c.cols(); ++j) {
    c.col(j) << Eigen::Vector3d(0.0, 0.0, 1.0) + j * step, 0.3;
  }
  return FlatTrajectory<double>(shape.order(), shape.t0(), shape.knot_spacing(), c);
}

// t_d's marginal information: none in a hover (every L^{i≥1} vanishes) and none at constant
// velocity (a shift in time is a shift in position), some on a random trajectory.
TEST(TimeOffsetObjectiveTest, MarginalInformationVanishesInAHoverAndAtConstantVelocity) {
  ObservabilityOptions options;
  options.time_offset = true;
  options.selection = {"t_d"};
  options.order = 3;
  MetricOptions sub, marginal;
  sub.kind = marginal.kind = MetricKind::kTrace;
  marginal.marginal = true;
  const std::vector<int> td = {Vi::kDtd};
  const auto information = [&](const FlatTrajectory<double>& traj) {
    return ObservabilityObjective(options, TestRig(), {}, traj)
        .Report(traj.control_points())
        .information;
  };
  const Eigen::MatrixXd hover = information(StraightLine(Eigen::Vector3d::Zero()));
  EXPECT_LT(EvaluateMetric(hover, td, sub), 1e-20);
  const Eigen::MatrixXd line = information(StraightLine(Eigen::Vector3d(0.2, -0.1, 0.05)));
  const double line_sub = EvaluateMetric(line, td, sub);
  const double line_marginal = EvaluateMetric(line, td, marginal);
  EXPECT_GT(line_sub, 1.0);  // t_d alone would be: |v|² per window
  EXPECT_LT(line_marginal, 1e-6 * line_sub) << line_marginal << " of " << line_sub;
  const Eigen::MatrixXd random = information(TestTrajectory());
  const double random_sub = EvaluateMetric(random, td, sub);
  const double random_marginal = EvaluateMetric(random, td, marginal);
  EXPECT_GT(random_marginal, 1e-3 * random_sub) << random_marginal << " of " << random_sub;
  RecordProperty("line_marginal_over_sub", ToString(line_marginal / line_sub));
  RecordProperty("random_marginal_over_sub", ToString(random_marginal / random_sub));
}

// The prior scale: −Σ σ_p² / s_p² from B_Ξ⁻¹ itself, in [−k, 0) for the stochastic method
// (no posterior variance exceeds its prior); the default with t_d selected.
TEST(TimeOffsetObjectiveTest, PriorScaledAOptimalIsTheShareOfEachPriorVarianceLeft) {
  const FlatTrajectory<double> traj = TestTrajectory();
  const sensor::Calibration rig = TestRig();
  ObservabilityOptions options;
  options.time_offset = true;
  options.method = InformationMethod::kStochastic;
  options.selection = {"p_IC", "q_IC", "t_d"};
  options.weight_by_measurement_noise = true;
  options.metric.kind = MetricKind::kAOptimal;
  options.metric.marginal = true;
  options.metric.log_det_epsilon = 0.0;  // B_Ξ ≥ B_0 is positive definite without them
  options.metric.marginal_regularization = 0.0;
  const InformationReport report =
      ObservabilityObjective(options, rig, {}, traj).Report(traj.control_points());
  ASSERT_EQ(report.scale.size(), 7);
  const Eigen::MatrixXd P = report.information.inverse();
  double expected = 0.0;
  for (int p = 0; p < 7; ++p) {
    const double s = p < 3 ? rig.prior_std_p_IC : p < 6 ? rig.prior_std_q_IC : 0.01;
    EXPECT_EQ(report.scale(p), s);
    expected -= P(report.selection[p], report.selection[p]) / (s * s);
  }
  EXPECT_NEAR(report.metric, expected, 1e-9 * std::abs(expected));
  RecordProperty("prior_scaled_a_optimal", ToString(report.metric));
  EXPECT_GT(report.metric, -7.0);
  EXPECT_LT(report.metric, 0.0);
  options.metric.scale = MetricScale::kPrior;
  EXPECT_EQ(ObservabilityObjective(options, rig, {}, traj).Evaluate(traj.control_points()),
            report.metric);
  options.metric.scale = MetricScale::kUnit;
  const double unit =
      ObservabilityObjective(options, rig, {}, traj).Evaluate(traj.control_points());
  double unscaled = 0.0;
  for (const int i : report.selection) unscaled -= P(i, i);
  EXPECT_NEAR(unit, unscaled, 1e-9 * std::abs(unscaled));
}

}  // namespace
}  // namespace oat
