#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <filesystem>

#include "oat/common/file_io.h"
#include "oat/planning/planner.h"
#include "oat/planning/test_plans.h"
#include "oat/trajectory/acceleration_cost.h"

namespace oat {
namespace {

using ::testing::HasSubstr;

using testing::Initial;
using testing::Rig;

// Minimises xᵀHx subject to the boundary variables fixed at x_b and the rows `active` of
// A x held at their bounds b: the KKT system [2H_ff A_fᵀ; A_f 0][x_f; λ] = [−2H_fb x_b;
// b − A_b x_b], solved with Eigen (independent of Ipopt).
struct KktSolution {
  Eigen::VectorXd x, lambda;
};
KktSolution SolveKkt(const Eigen::MatrixXd& H, const Eigen::VectorXd& x_fixed,
                     const std::vector<bool>& is_fixed, const Eigen::MatrixXd& A,
                     const Eigen::VectorXd& b) {
  const int n = static_cast<int>(H.rows());
  std::vector<int> f, fx;
  for (int i = 0; i < n; ++i) (is_fixed[i] ? fx : f).push_back(i);
  const int nf = static_cast<int>(f.size()), na = static_cast<int>(A.rows());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nf + na, nf + na);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nf + na);
  for (int i = 0; i < nf; ++i) {
    for (int j = 0; j < nf; ++j) K(i, j) = 2 * H(f[i], f[j]);
    for (const int j : fx) rhs(i) -= 2 * H(f[i], j) * x_fixed(j);
    for (int r = 0; r < na; ++r) K(i, nf + r) = K(nf + r, i) = A(r, f[i]);
  }
  for (int r = 0; r < na; ++r) {
    rhs(nf + r) = b(r);
    for (const int j : fx) rhs(nf + r) -= A(r, j) * x_fixed(j);
  }
  const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
  KktSolution s;
  s.x = x_fixed;
  for (int i = 0; i < nf; ++i) s.x(f[i]) = sol(i);
  s.lambda = sol.tail(na);
  return s;
}

struct MmaSetup {
  FlatTrajectory<double> initial = Initial(5);
  MotionLimits limits;
  Eigen::Vector4d start, end;
  MmaSetup() {
    limits.epsilon.setZero();  // boundary points fixed exactly
    start = initial.control_points().col(0);
    end = initial.control_points().col(initial.num_control_points() - 1);
  }
  PlanningProblem Problem() const {
    PlanningCost cost;
    cost.observability_weight = 0.0;
    cost.acceleration_weight = 1.0;
    return PlanningProblem(initial, start, end, limits, false, cost, nullptr);
  }
};

TEST(PlanningTest, MmaOptimumMatchesKktSolutionWithInactiveBounds) {
  MmaSetup setup;
  setup.limits.v_max.setConstant(100.0);
  setup.limits.a_max.setConstant(100.0);
  const PlanningProblem problem = setup.Problem();
  SolverSummary summary;
  const Eigen::VectorXd x0 = PlanningProblem::ToVariables(setup.initial.control_points());
  const Eigen::VectorXd x = SolveWithIpopt(problem, x0, SolverOptions{}, &summary);
  ASSERT_TRUE(summary.Succeeded()) << summary.BriefReport();
  std::vector<bool> fixed(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i)
    fixed[i] = problem.lower_bounds()(i) == problem.upper_bounds()(i);
  const Eigen::MatrixXd H = problem.QuadraticHessian() / 2.0;
  const KktSolution kkt = SolveKkt(H, x0, fixed, Eigen::MatrixXd(0, x.size()), Eigen::VectorXd(0));
  EXPECT_LT((x - kkt.x).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(problem.AccelerationCost(x), problem.AccelerationCost(x0));
}

TEST(PlanningTest, MmaOptimumMatchesKktSolutionWithActiveBounds) {
  MmaSetup setup;
  setup.limits.v_max.setConstant(100.0);
  setup.limits.a_max.setConstant(100.0);
  // The unconstrained optimum's largest acceleration control point, then a tighter limit.
  const PlanningProblem free_problem = setup.Problem();
  const Eigen::VectorXd x0 = PlanningProblem::ToVariables(setup.initial.control_points());
  SolverSummary summary;
  const Eigen::VectorXd x_free = SolveWithIpopt(free_problem, x0, SolverOptions{}, &summary);
  const Eigen::VectorXd g_free = free_problem.constraint_matrix() * x_free;
  const int num_v = 4 * (setup.initial.num_control_points() - 1);
  setup.limits.a_max = Eigen::Vector4d::Constant(100.0);
  for (int a = 0; a < 4; ++a) {
    double peak = 0.0;
    for (int r = num_v + a; r < g_free.size(); r += 4) peak = std::max(peak, std::abs(g_free(r)));
    setup.limits.a_max(a) = 0.85 * peak + 1e-3;
  }
  const PlanningProblem problem = setup.Problem();
  SolverOptions options;
  options.tolerance = 1e-9;
  const Eigen::VectorXd x = SolveWithIpopt(problem, x0, options, &summary);
  ASSERT_TRUE(summary.Succeeded()) << summary.BriefReport();
  // Active set from the solution; then the KKT system with those rows as equalities.
  const Eigen::VectorXd g = problem.constraint_matrix() * x;
  const Eigen::MatrixXd A = Eigen::MatrixXd(problem.constraint_matrix());
  std::vector<int> active;
  for (Eigen::Index r = 0; r < g.size(); ++r) {
    const double span = problem.constraint_upper()(r) - problem.constraint_lower()(r);
    if (problem.constraint_upper()(r) - g(r) < 1e-6 * span ||
        g(r) - problem.constraint_lower()(r) < 1e-6 * span) {
      active.push_back(static_cast<int>(r));
    }
  }
  ASSERT_FALSE(active.empty()) << "the tighter a_max must bind";
  Eigen::MatrixXd A_act(active.size(), x.size());
  Eigen::VectorXd b_act(active.size());
  for (size_t i = 0; i < active.size(); ++i) {
    A_act.row(i) = A.row(active[i]);
    const bool upper = problem.constraint_upper()(active[i]) - g(active[i]) <
                       g(active[i]) - problem.constraint_lower()(active[i]);
    b_act(i) =
        upper ? problem.constraint_upper()(active[i]) : problem.constraint_lower()(active[i]);
  }
  std::vector<bool> fixed(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i)
    fixed[i] = problem.lower_bounds()(i) == problem.upper_bounds()(i);
  const KktSolution kkt = SolveKkt(problem.QuadraticHessian() / 2.0, x0, fixed, A_act, b_act);
  EXPECT_LT((x - kkt.x).cwiseAbs().maxCoeff(), 1e-5)
      << active.size() << " active; cost ipopt " << problem.AccelerationCost(x) << " kkt "
      << problem.AccelerationCost(kkt.x) << " kkt violation " << problem.MaxViolation(kkt.x) << " "
      << summary.BriefReport();
  // Multipliers of 2Hx + Aᵀλ = 0 push against the bound they hold: λ ≥ 0 at an upper
  // bound, ≤ 0 at a lower one.
  for (size_t i = 0; i < active.size(); ++i) {
    const bool upper = b_act(i) == problem.constraint_upper()(active[i]);
    EXPECT_GE(upper ? kkt.lambda(i) : -kkt.lambda(i), -1e-6) << "row " << active[i];
  }
  EXPECT_LE(problem.MaxViolation(x), 1e-7);
}

void ExpectDenseSamplesWithinLimits(const FlatTrajectory<double>& traj,
                                    const MotionLimits& limits) {
  const auto& spline = traj.spline();
  for (int i = 0; i <= 3000; ++i) {
    const double t = spline.t0() + i / 3000.0 * spline.duration();
    const Eigen::Vector4d v = spline.Evaluate(t, 1), a = spline.Evaluate(t, 2);
    for (int axis = 0; axis < 4; ++axis) {
      EXPECT_LE(std::abs(v(axis)), limits.v_max(axis) + 1e-6) << "t = " << t;
      EXPECT_LE(std::abs(a(axis)), limits.a_max(axis) + 1e-6) << "t = " << t;
    }
  }
}

class ObservabilityPlannerTest : public ::testing::TestWithParam<PlannerMethod> {};

TEST_P(ObservabilityPlannerTest, ImprovesItsCostAndSatisfiesEveryConstraint) {
  PlannerOptions options;
  options.method = GetParam();
  options.solver.max_iterations = GetParam() == PlannerMethod::kStochastic ? 25 : 100;
  const FlatTrajectory<double> initial = Initial(3);
  const PlanResult plan = PlanTrajectory(options, initial, Rig());
  if (GetParam() == PlannerMethod::kMinimumAcceleration) {
    EXPECT_LT(plan.acceleration_final, 0.5 * plan.acceleration_initial)
        << plan.solver.BriefReport();
  } else {
    EXPECT_GT(plan.metric_final, plan.metric_initial) << plan.solver.BriefReport();
  }
  EXPECT_LE(plan.constraints.max_violation(), 1e-6) << plan.constraints.worst;
  EXPECT_LE(plan.solver.max_violation, 1e-6);
  ExpectDenseSamplesWithinLimits(plan.trajectory, options.limits);
  // Start and end stay within ε.
  EXPECT_LE((plan.trajectory.control_points().col(0) - initial.control_points().col(0))
                .cwiseAbs()
                .maxCoeff(),
            options.limits.epsilon.maxCoeff() + 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Methods, ObservabilityPlannerTest,
                         ::testing::Values(PlannerMethod::kDeterministic,
                                           PlannerMethod::kStochastic,
                                           PlannerMethod::kMinimumAcceleration));

// A selection with the camera–IMU time offset (issue 32) plans: the prior-scaled a_optimal of
// the marginal of [p_IC, t_d] improves on the initial guess.
TEST(PlanningTest, PlansForTheTimeOffset) {
  PlannerOptions options;
  options.method = PlannerMethod::kDeterministic;
  options.solver.max_iterations = 30;
  options.observability.time_offset = true;
  options.observability.selection = {"p_IC", "t_d"};
  options.observability.metric.kind = MetricKind::kAOptimal;
  options.observability.metric.marginal = true;
  const FlatTrajectory<double> initial = Initial(3);
  const PlanResult plan = PlanTrajectory(options, initial, Rig());
  EXPECT_GT(plan.metric_final, plan.metric_initial) << plan.solver.BriefReport();
  EXPECT_LE(plan.constraints.max_violation(), 1e-6) << plan.constraints.worst;
  RecordProperty("metric_initial", ToString(plan.metric_initial));
  RecordProperty("metric_final", ToString(plan.metric_final));
}

TEST(PlanningTest, IpoptDerivativeCheckerAgreesWithOurGradients) {
  for (const PlannerMethod method : {PlannerMethod::kDeterministic, PlannerMethod::kStochastic}) {
    PlannerOptions options;
    options.method = method;
    // With the budget row: its Jacobian is checked too.
    options.accel_budget = 2.0 * KnotAccelerationCost(Initial(4));
    options.solver.derivative_test = true;
    options.solver.max_iterations = 0;
    // The stochastic metric is ~10³ (dominated by the prior) while its gradient is ~10⁻²:
    // Ipopt's forward differences need a larger step to rise above round-off there.
    options.solver.derivative_test_perturbation =
        method == PlannerMethod::kStochastic ? 1e-6 : 1e-8;
    options.solver.output_file =
        (std::filesystem::temp_directory_path() /
         ("oat_derivative_check_" + std::string(PlannerMethodName(method)) + ".txt"))
            .string();
    PlanTrajectory(options, Initial(4), Rig());
    const std::string log = ReadFile(options.solver.output_file);
    EXPECT_THAT(log, HasSubstr("No errors detected by derivative checker"))
        << PlannerMethodName(method) << ":\n"
        << log.substr(0, 4000);
    std::filesystem::remove(options.solver.output_file);
  }
}

TEST(PlanningTest, IterationLimitKeepsTheBestFeasibleIterate) {
  PlannerOptions options;
  options.solver.max_iterations = 2;
  const FlatTrajectory<double> initial = Initial(3);
  const PlanResult plan = PlanTrajectory(options, initial, Rig());
  EXPECT_EQ(plan.solver.status, SolverStatus::kIterationLimit);
  EXPECT_LE(plan.solver.max_violation, options.solver.constraint_tolerance);
  EXPECT_GE(plan.metric_final, plan.metric_initial - 1e-9);
}

TEST(PlanningTest, BadAndInfeasibleInputsAreClearErrors) {
  const auto error = [](const PlannerOptions& o, const FlatTrajectory<double>& init) {
    try {
      PlanTrajectory(o, init, Rig());
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  PlannerOptions o;
  o.limits.v_max = Eigen::Vector4d::Constant(0.05);
  EXPECT_THAT(error(o, Initial(3)), HasSubstr("infeasible"));
  EXPECT_THAT(error(o, Initial(3)), HasSubstr("v_max"));
  o = {};
  o.solver.tolerance = -1.0;
  EXPECT_THAT(error(o, Initial(3)), HasSubstr("solver.tolerance = -1"));
  o = {};
  o.observability.selection = {"nope"};
  EXPECT_THAT(error(o, Initial(3)), HasSubstr("unknown block 'nope'"));
  o = {};
  o.fix_yaw = true;
  EXPECT_THAT(error(o, Initial(3)), HasSubstr("fix_yaw"));
  o = {};
  o.acceleration_weight = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(error(o, Initial(3)), HasSubstr("acceleration_weight"));
}

// The budget row J_knot / B of the planning problem: its gradient against central
// differences (the row is quadratic, so they agree to round-off).
TEST(PlanningTest, BudgetRowGradientMatchesCentralDifferences) {
  const FlatTrajectory<double> initial = Initial(3);
  const double budget = 10.0;
  PlanningCost cost;
  cost.observability_weight = 0.0;
  cost.acceleration_weight = 1.0;
  const PlanningProblem problem(initial, initial.control_points().col(0),
                                initial.control_points().col(initial.num_control_points() - 1),
                                MotionLimits{}, false, cost, nullptr, budget);
  ASSERT_TRUE(problem.has_budget());
  EXPECT_EQ(problem.num_constraints(), problem.num_linear_constraints() + 1);
  const Eigen::VectorXd x = PlanningProblem::ToVariables(initial.control_points());
  Eigen::VectorXd g;
  EXPECT_NEAR(problem.BudgetConstraint(x, &g), KnotAccelerationCost(initial) / budget, 1e-12);
  const double h = 1e-4;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    Eigen::VectorXd xp = x, xm = x;
    xp(i) += h;
    xm(i) -= h;
    const double fd = (problem.BudgetConstraint(xp) - problem.BudgetConstraint(xm)) / (2.0 * h);
    EXPECT_NEAR(g(i), fd, 1e-9 * std::max(1.0, std::abs(fd))) << "variable " << i;
  }
  // The budget enters the violation, relative to B.
  const int n = initial.num_control_points();
  const MotionPolytope polytope = BuildMotionPolytope(
      initial.order(), n, initial.knot_spacing(), MotionLimits{}, initial.control_points().col(0),
      initial.control_points().col(n - 1), false);
  EXPECT_DOUBLE_EQ(problem.MaxViolation(2.0 * x),
                   std::max(polytope.MaxViolation(2.0 * x),
                            problem.KnotAccelerationCost(2.0 * x) / budget - 1.0));
  EXPECT_NEAR(problem.KnotAccelerationCost(2.0 * x), 4.0 * KnotAccelerationCost(initial), 1e-9);
}

// A budget a little above the start's knot cost (the unconstrained planner flies 2-3 times
// it, docs/benchmarks.md) holds exactly, and the planner spends it; the metric still
// improves on the start.
TEST(PlanningTest, BudgetedPlanHoldsItsBudgetAndSpendsIt) {
  const FlatTrajectory<double> initial = Initial(3);
  PlannerOptions options;
  options.solver.max_iterations = 150;
  const double J0 = KnotAccelerationCost(initial);
  options.accel_budget = 1.2 * J0;
  const PlanResult budgeted = PlanTrajectory(options, initial, Rig());
  EXPECT_NEAR(budgeted.knot_cost_initial, J0, 1e-12 * J0);
  EXPECT_NEAR(budgeted.knot_cost_final, KnotAccelerationCost(budgeted.trajectory), 1e-12 * J0);
  EXPECT_LE(budgeted.knot_cost_final, options.accel_budget * (1.0 + 1e-6));
  EXPECT_GE(budgeted.knot_cost_final, 0.9 * options.accel_budget);
  EXPECT_GT(budgeted.metric_final, budgeted.metric_initial);
  EXPECT_LE(budgeted.constraints.max_violation(), 1e-6) << budgeted.constraints.worst;
  EXPECT_NEAR(budgeted.constraints.budget, budgeted.knot_cost_final / options.accel_budget - 1.0,
              1e-12);
  ExpectDenseSamplesWithinLimits(budgeted.trajectory, options.limits);
}

TEST(PlanningTest, ImpossibleOrMeaninglessBudgetsAreClearErrors) {
  const auto error = [](const PlannerOptions& o) {
    try {
      PlanTrajectory(o, Initial(3), Rig());
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  PlannerOptions o;
  o.method = PlannerMethod::kMinimumAcceleration;
  o.accel_budget = 5.0;
  EXPECT_THAT(error(o), HasSubstr("accel_budget = 5"));
  o = {};
  o.accel_budget = -1.0;
  EXPECT_THAT(error(o), HasSubstr("accel_budget = -1"));
  o = {};
  o.accel_budget = 1e-3;  // far below the least knot cost from this start to this end
  o.solver.max_iterations = 60;
  EXPECT_THAT(error(o), HasSubstr("below the least knot acceleration cost"));
}

}  // namespace
}  // namespace oat
