#include "oat/trajectory/random_trajectory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "oat/common/error.h"
#include "oat/trajectory/acceleration_cost.h"

namespace oat {
namespace {

using ::testing::HasSubstr;

TEST(RandomTrajectoryTest, SatisfiesEveryConstraintItClaims) {
  RandomTrajectoryOptions options;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    options.seed = seed;
    const RandomTrajectory r = GenerateRandomTrajectory(options);
    const ConstraintReport report =
        CheckMotionConstraints(r.trajectory, options.limits, options.start, r.end);
    EXPECT_TRUE(report.Satisfied()) << "seed " << seed << ": " << report.worst;
    EXPECT_EQ(r.trajectory.num_control_points(), 15);
    EXPECT_EQ(r.trajectory.order(), 5);
    EXPECT_DOUBLE_EQ(r.trajectory.knot_spacing(), 0.5);
    EXPECT_EQ(r.start, options.start);
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(r.end(i), options.end_min(i));
      EXPECT_LE(r.end(i), options.end_max(i));
    }
  }
}

// The convex-hull property turns the control-point bounds into bounds on the continuous
// trajectory: check it by dense sampling of the spline's derivatives.
TEST(RandomTrajectoryTest, DenseSamplingRespectsVelocityAndAccelerationBounds) {
  RandomTrajectoryOptions options;
  for (std::uint64_t seed = 100; seed < 110; ++seed) {
    options.seed = seed;
    const RandomTrajectory r = GenerateRandomTrajectory(options);
    const auto& spline = r.trajectory.spline();
    for (int i = 0; i <= 2000; ++i) {
      const double t = spline.t0() + i / 2000.0 * spline.duration();
      const Eigen::Vector4d v = spline.Evaluate(t, 1), a = spline.Evaluate(t, 2);
      for (int axis = 0; axis < 4; ++axis) {
        EXPECT_LE(std::abs(v(axis)), options.limits.v_max(axis) + 1e-9);
        EXPECT_LE(std::abs(a(axis)), options.limits.a_max(axis) + 1e-9);
      }
      EXPECT_GT(r.trajectory.StateAt(t).thrust, 0.0);
    }
    // Starts and ends at rest at the start and end points.
    EXPECT_LT((spline.Evaluate(spline.t0()) - r.start).norm(), 1e-12);
    EXPECT_LT((spline.Evaluate(spline.t_end()) - r.end).norm(), 1e-12);
    EXPECT_LT(spline.Evaluate(spline.t0(), 1).norm(), 1e-12);
  }
}

TEST(RandomTrajectoryTest, SameSeedSameTrajectoryDifferentSeedDifferent) {
  RandomTrajectoryOptions options;
  options.seed = 7;
  const auto a = GenerateRandomTrajectory(options);
  const auto b = GenerateRandomTrajectory(options);
  EXPECT_EQ(a.trajectory.control_points(), b.trajectory.control_points());  // bit for bit
  options.seed = 8;
  const auto c = GenerateRandomTrajectory(options);
  EXPECT_NE(a.trajectory.control_points(), c.trajectory.control_points());
}

TEST(RandomTrajectoryTest, TrajectoriesAreNotJustTheStraightPath) {
  RandomTrajectoryOptions options;
  double largest_scale = 0.0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    options.seed = seed;
    largest_scale = std::max(largest_scale, GenerateRandomTrajectory(options).excursion_scale);
  }
  EXPECT_GT(largest_scale, 0.3);
}

TEST(RandomTrajectoryTest, UnreachableEndIsAClearError) {
  RandomTrajectoryOptions options;
  options.limits.v_max = Eigen::Vector4d::Constant(0.01);
  try {
    GenerateRandomTrajectory(options);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("v_max"));
    EXPECT_THAT(e.what(), HasSubstr("reachable"));
  }
}

TEST(RandomTrajectoryTest, InvalidOptionsNameTheField) {
  const auto message = [](const RandomTrajectoryOptions& o) {
    try {
      o.Validate();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "expected an error";
    return std::string();
  };
  RandomTrajectoryOptions o;
  o.num_control_points = 7;
  EXPECT_THAT(message(o), HasSubstr("num_control_points = 7"));
  o = {};
  o.knot_spacing = -1;
  EXPECT_THAT(message(o), HasSubstr("knot_spacing = -1"));
  o = {};
  o.end_min(2) = 5.0;
  EXPECT_THAT(message(o), HasSubstr("end_min[z] = 5"));
  o = {};
  o.limits.a_max(3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(message(o), HasSubstr("limits.a_max[yaw] = nan"));
  o = {};
  o.limits.a_max(2) = 10.0;
  EXPECT_THAT(message(o), HasSubstr("limits.a_max[z] = 10"));
  o = {};
  o.max_attempts = 2000000000;
  EXPECT_THAT(message(o), HasSubstr("max_attempts = 2000000000"));
  o = {};
  o.order = 1;
  EXPECT_THROW(GenerateRandomTrajectory(o), Error);
}

}  // namespace
}  // namespace oat

namespace oat {
namespace {

// The knot acceleration cost as a quadratic form ‖D x‖² equals its direct evaluation from
// the spline, and never exceeds the envelope the limits imply.
TEST(KnotAccelerationCostTest, MatrixFormEqualsTheSplineEvaluationAndStaysInTheEnvelope) {
  RandomTrajectoryOptions options;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    options.seed = seed;
    const FlatTrajectory<double> t = GenerateRandomTrajectory(options).trajectory;
    const double direct = KnotAccelerationCost(t);
    const Eigen::VectorXd x = t.control_points().reshaped();
    EXPECT_NEAR((KnotAccelerationMatrix(t) * x).squaredNorm(), direct, 1e-12 * direct);
    EXPECT_GT(direct, 0.0);
    EXPECT_LT(direct, KnotAccelerationEnvelope(t, options.limits));
  }
  // 10 interior knots of 15 points of order 5, ‖(4, 4, 3)‖² = 41 each.
  EXPECT_DOUBLE_EQ(
      KnotAccelerationEnvelope(GenerateRandomTrajectory(options).trajectory, options.limits),
      410.0);
}

// Hit-and-run is uniform: in the annulus 0.5 ≤ r ≤ 0.9 inside the square [−1, 1]², r² is
// uniform on [0.25, 0.81] and each quadrant holds a quarter of the samples.
TEST(CostMatchedSamplerTest, HitAndRunIsUniformOverAnAnnulus) {
  MotionPolytope square;
  square.x_lower = Eigen::Vector2d(-1.0, -1.0);
  square.x_upper = Eigen::Vector2d(1.0, 1.0);
  square.A.resize(0, 2);
  internal::ShellHitAndRun chain(square, Eigen::Matrix2d::Identity(), Eigen::Matrix2d::Identity(),
                                 Eigen::Vector2d(0.7, 0.0), 7);
  const int samples = 4000, thin = 10;
  int inner = 0, first_quadrant = 0;
  for (int i = 0; i < samples; ++i) {
    for (int s = 0; s < thin; ++s) chain.Step(0.25, 0.81);
    const double r2 = chain.cost();
    ASSERT_GE(r2, 0.25 - 1e-12);
    ASSERT_LE(r2, 0.81 + 1e-12);
    inner += r2 < 0.53 ? 1 : 0;  // half of the annulus's area
    first_quadrant += chain.x().x() > 0.0 && chain.x().y() > 0.0 ? 1 : 0;
  }
  // Binomial σ: √(0.25 / 4000) = 0.0079 and √(0.1875 / 4000) = 0.0068; 4σ bands.
  EXPECT_NEAR(inner / double(samples), 0.5, 0.032);
  EXPECT_NEAR(first_quadrant / double(samples), 0.25, 0.028);
}

TEST(CostMatchedSamplerTest, DrawsFeasibleTrajectoriesAtTheTargetCost) {
  RandomTrajectoryOptions random;
  random.seed = 3;
  const RandomTrajectory r = GenerateRandomTrajectory(random);
  const double J0 = KnotAccelerationCost(r.trajectory);
  for (const double factor : {0.5, 2.0, 4.0}) {
    CostMatchedOptions options;
    options.target_cost = factor * J0;
    options.seed = 11;
    options.burn_in = 2000;  // the properties, not the mixing (docs/experiment.md measures it)
    const CostMatchedTrajectory m = SampleCostMatchedTrajectory(r.trajectory, r.trajectory, r.start,
                                                                r.end, random.limits, options);
    SCOPED_TRACE(factor);
    EXPECT_NEAR(m.cost / options.target_cost, 1.0, options.tolerance + 1e-12);
    EXPECT_DOUBLE_EQ(m.cost, KnotAccelerationCost(m.trajectory));
    const ConstraintReport report =
        CheckMotionConstraints(m.trajectory, random.limits, random.start, r.end);
    EXPECT_TRUE(report.Satisfied()) << report.worst;
    // Not the start: the chain moved every free control point.
    EXPECT_GT((m.trajectory.control_points() - r.trajectory.control_points()).cwiseAbs().minCoeff(),
              0.0);
    // Reproducible from the seed; another seed draws another trajectory.
    EXPECT_EQ(SampleCostMatchedTrajectory(r.trajectory, r.trajectory, r.start, r.end, random.limits,
                                          options)
                  .trajectory.control_points(),
              m.trajectory.control_points());
    options.seed = 12;
    EXPECT_NE(SampleCostMatchedTrajectory(r.trajectory, r.trajectory, r.start, r.end, random.limits,
                                          options)
                  .trajectory.control_points(),
              m.trajectory.control_points());
  }
}

// ε = 0 on an axis makes its boundary control points equalities: the chain keeps them.
TEST(CostMatchedSamplerTest, AZeroEpsilonKeepsThoseControlPointsFixed) {
  RandomTrajectoryOptions random;
  random.limits.epsilon(kYaw) = 0.0;
  const RandomTrajectory r = GenerateRandomTrajectory(random);
  CostMatchedOptions options;
  options.target_cost = 2.0 * KnotAccelerationCost(r.trajectory);
  options.burn_in = 2000;
  const CostMatchedTrajectory m = SampleCostMatchedTrajectory(r.trajectory, r.trajectory, r.start,
                                                              r.end, random.limits, options);
  EXPECT_NEAR(m.cost / options.target_cost, 1.0, options.tolerance + 1e-12);
  EXPECT_EQ(m.trajectory.control_points()(kYaw, 0), r.start(kYaw));
  EXPECT_EQ(m.trajectory.control_points()(kYaw, m.trajectory.num_control_points() - 1),
            r.end(kYaw));
}

TEST(CostMatchedSamplerTest, AnUnreachableCostIsAClearError) {
  RandomTrajectoryOptions random;
  const RandomTrajectory r = GenerateRandomTrajectory(random);
  CostMatchedOptions options;
  // Beyond the envelope: refused at once.
  options.target_cost = 2.0 * KnotAccelerationEnvelope(r.trajectory, random.limits);
  const auto draw = [&] {
    SampleCostMatchedTrajectory(r.trajectory, r.trajectory, r.start, r.end, random.limits, options);
  };
  EXPECT_THAT(draw, ::testing::ThrowsMessage<Error>(HasSubstr("exceeds the largest cost")));
  // Within the envelope but far beyond what the chain reaches in 2000 steps.
  options.target_cost = 0.9 * KnotAccelerationEnvelope(r.trajectory, random.limits);
  options.max_approach_steps = 2000;
  EXPECT_THAT(draw, ::testing::ThrowsMessage<Error>(HasSubstr("max_approach_steps = 2000")));
  options.target_cost = 10.0;
  options.tolerance = 1.5;
  EXPECT_THAT(
      [&] {
        SampleCostMatchedTrajectory(r.trajectory, r.trajectory, r.start, r.end, random.limits,
                                    options);
      },
      ::testing::ThrowsMessage<Error>(HasSubstr("tolerance = 1.5")));
}

// Issue 28: an absurd start, end box or excursion is blamed on its option, not on the
// control point it would have made.
TEST(RandomTrajectoryTest, AnAbsurdStartEndOrExcursionIsBlamedOnItsOption) {
  const auto error = [](const RandomTrajectoryOptions& o) {
    try {
      o.Validate();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  RandomTrajectoryOptions o;
  o.start.x() = 1e308;
  EXPECT_THAT(error(o), HasSubstr("start[x] = 1e+308: must be within ±1e+05 m"));
  o = {};
  o.end_min.y() = -1e308;
  EXPECT_THAT(error(o), HasSubstr("end_min[y] = -1e+308: must be within ±1e+05 m"));
  o = {};
  o.excursion.z() = 1e308;
  EXPECT_THAT(error(o), HasSubstr("excursion[z] = 1e+308: the free control points would reach"));
  o = {};
  o.excursion.x() = 99999.0;  // 3 m of end box + 99999 m
  EXPECT_THAT(error(o), HasSubstr("excursion[x] = 99999"));
  EXPECT_EQ(error(RandomTrajectoryOptions()), "no error");
}

}  // namespace
}  // namespace oat
