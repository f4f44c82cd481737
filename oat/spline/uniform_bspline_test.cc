#include "oat/spline/uniform_bspline.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "oat/common/test_jacobian.h"

namespace oat {
namespace {

constexpr int kDim = 3;
using Spline = UniformBSpline<double, kDim>;

Spline MakeRandomSpline(int order, int num_points, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-2.0, 2.0);
  Spline::ControlPoints c(kDim, num_points);
  for (int i = 0; i < c.size(); ++i) c.data()[i] = uniform(rng);
  return Spline(order, /*t0=*/0.3, /*dt=*/0.4, c);
}

// Independent oracle: Cox–de Boor recursion on the uniform knot vector τ_j = τ_0 + jΔt,
// τ_0 = t0 − (k − 1)Δt, for which segment i is [τ_{i+k−1}, τ_{i+k}).
double CoxDeBoor(int j, int order, double t, double tau0, double dt) {
  const double tau_j = tau0 + j * dt;
  if (order == 1) return (t >= tau_j && t < tau_j + dt) ? 1.0 : 0.0;
  const double left = (t - tau_j) / ((order - 1) * dt);
  const double right = (tau_j + order * dt - t) / ((order - 1) * dt);
  return left * CoxDeBoor(j, order - 1, t, tau0, dt) +
         right * CoxDeBoor(j + 1, order - 1, t, tau0, dt);
}

Eigen::Vector3d DeBoorValue(const Spline& s, double t) {
  Eigen::Vector3d y = Eigen::Vector3d::Zero();
  for (int j = 0; j < s.num_control_points(); ++j) {
    const double tau0 = s.t0() - (s.order() - 1) * s.dt();
    y += CoxDeBoor(j, s.order(), t, tau0, s.dt()) * s.control_points().col(j);
  }
  return y;
}

std::vector<double> SampleTimes(const Spline& s, int count) {
  std::vector<double> times;
  for (int i = 0; i < count; ++i) {
    // Avoid landing exactly on knots, where one-sided FD would straddle a joint.
    times.push_back(s.t0() + (i + 0.37) / count * s.duration());
  }
  return times;
}

class SplineOrderTest : public ::testing::TestWithParam<int> {};

TEST_P(SplineOrderTest, MatchesCoxDeBoorRecursion) {
  const Spline s = MakeRandomSpline(GetParam(), GetParam() + 6, 1);
  for (const double t : SampleTimes(s, 53)) {
    EXPECT_LT((s.Evaluate(t) - DeBoorValue(s, t)).norm(), 1e-12) << "t = " << t;
  }
}

TEST_P(SplineOrderTest, BasisIsAPartitionOfUnity) {
  const Spline s = MakeRandomSpline(GetParam(), GetParam() + 4, 2);
  for (const double t : SampleTimes(s, 31)) {
    EXPECT_NEAR(s.Weights(t, 0).weights.sum(), 1.0, 1e-13);
    EXPECT_GE(s.Weights(t, 0).weights.minCoeff(), -1e-15);  // and non-negative
    for (int d = 1; d < GetParam(); ++d) EXPECT_NEAR(s.Weights(t, d).weights.sum(), 0.0, 1e-9);
  }
}

TEST_P(SplineOrderTest, ReproducesPolynomialsOfDegreeBelowOrder) {
  const int k = GetParam();
  const int n = k + 5;
  const double t0 = -0.2, dt = 0.3;
  const Spline basis(k, t0, dt, Spline::ControlPoints::Zero(kDim, n));
  // A polynomial of degree k − 1 in each coordinate.
  const auto poly = [k](double t, int axis) {
    double value = 0.0, power = 1.0;
    for (int p = 0; p < k; ++p, power *= t) value += (0.5 + p - 0.3 * axis) * power;
    return value;
  };
  // Least-squares fit of the control points; if the spline space contains the polynomial
  // the fit is exact everywhere, which is checked at other times.
  const int m = 4 * n;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  Eigen::MatrixXd b(m, kDim);
  for (int r = 0; r < m; ++r) {
    const double t = t0 + (r + 0.5) / m * basis.duration();
    const BasisWeights w = basis.Weights(t);
    for (int j = 0; j < k; ++j) A(r, w.first + j) = w.weights(j);
    for (int a = 0; a < kDim; ++a) b(r, a) = poly(t, a);
  }
  const Eigen::MatrixXd c = A.colPivHouseholderQr().solve(b).transpose();
  const Spline fit(k, t0, dt, c);
  for (const double t : SampleTimes(fit, 41)) {
    for (int a = 0; a < kDim; ++a) EXPECT_NEAR(fit.Evaluate(t)(a), poly(t, a), 1e-9);
  }
}

TEST_P(SplineOrderTest, TimeDerivativesMatchCentralDifferences) {
  const Spline s = MakeRandomSpline(GetParam(), GetParam() + 5, 3);
  // The spline's scale in time is its knot spacing.
  const oat::testing::NumericDiffOptions step{.step =
                                                  oat::testing::kCentralDifferenceStep * s.dt()};
  for (const double t : SampleTimes(s, 23)) {
    for (int d = 1; d < GetParam(); ++d) {
      const Eigen::Vector3d fd = oat::testing::NumericDerivative(
          [&](double time) { return s.Evaluate(time, d - 1); }, t, step);
      const Eigen::Vector3d exact = s.Evaluate(t, d);
      EXPECT_LT((fd - exact).norm(), 1e-6 * (1.0 + exact.norm())) << "d = " << d << " t = " << t;
    }
    EXPECT_LT(s.Evaluate(t, GetParam()).norm(), 1e-15);  // derivative of order k vanishes
  }
}

TEST_P(SplineOrderTest, ControlPointJacobianMatchesFiniteDifferences) {
  const Spline s = MakeRandomSpline(GetParam(), GetParam() + 3, 4);
  for (const double t : SampleTimes(s, 7)) {
    for (int d = 0; d < GetParam(); ++d) {
      const auto y = [&](const Spline::ControlPoints& c) {
        return Spline(s.order(), s.t0(), s.dt(), c).Evaluate(t, d);
      };
      // 5e-7 per entry bounds each column's norm (3 entries) by 1e-6 (1 + ‖column‖).
      EXPECT_TRUE(oat::testing::CheckJacobian(y, s.control_points(), s.Jacobian(t, d),
                                              {.absolute = 5e-7, .relative = 5e-7}))
          << "t = " << t << ", d = " << d;
    }
  }
}

TEST_P(SplineOrderTest, DerivativeSplineEqualsTimeDerivative) {
  const Spline s = MakeRandomSpline(GetParam(), GetParam() + 4, 5);
  for (int d = 0; d < GetParam(); ++d) {
    const Spline derivative = s.Derivative(d);
    EXPECT_EQ(derivative.order(), GetParam() - d);
    EXPECT_EQ(derivative.num_control_points(), s.num_control_points() - d);
    EXPECT_DOUBLE_EQ(derivative.t_end(), s.t_end());
    // And DifferenceMatrix gives the same control points, one coordinate at a time.
    const Eigen::MatrixXd D = DifferenceMatrix(s.num_control_points(), d, s.dt());
    const Eigen::MatrixXd expected = derivative.control_points().transpose();
    EXPECT_LT((D * s.control_points().transpose() - expected).norm(),
              1e-12 * (1.0 + expected.norm()));
    for (const double t : SampleTimes(s, 19)) {
      const Eigen::Vector3d a = derivative.Evaluate(t), b = s.Evaluate(t, d);
      EXPECT_LT((a - b).norm(), 1e-9 * (1.0 + b.norm())) << "d = " << d;
    }
  }
}

TEST_P(SplineOrderTest, EvaluateUpToAgreesWithEvaluate) {
  const Spline s = MakeRandomSpline(GetParam(), GetParam() + 3, 9);
  for (const double t : SampleTimes(s, 13)) {
    const Eigen::Matrix<double, kDim, Eigen::Dynamic> all = s.EvaluateUpTo(t, GetParam());
    ASSERT_EQ(all.cols(), GetParam() + 1);
    for (int d = 0; d <= GetParam(); ++d) {
      EXPECT_LT((all.col(d) - s.Evaluate(t, d)).norm(), 1e-12 * (1.0 + all.col(d).norm()));
    }
  }
}

// Gauss–Legendre nodes and weights on [0, 1] by the Golub–Welsch eigenvalue method.
void GaussLegendre(int n, Eigen::VectorXd* nodes, Eigen::VectorXd* weights) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) J(i, i - 1) = J(i - 1, i) = i / std::sqrt(4.0 * i * i - 1.0);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J);
  *nodes = (eig.eigenvalues().array() + 1.0) / 2.0;
  *weights = eig.eigenvectors().row(0).transpose().array().square();  // sums to 1 on [0, 1]
}

TEST_P(SplineOrderTest, DerivativeEnergyMatchesQuadrature) {
  const Spline s = MakeRandomSpline(GetParam(), GetParam() + 6, 6);
  Eigen::Matrix3d W;
  W << 2.0, 0.3, 0.0, 0.3, 1.0, -0.2, 0.0, -0.2, 0.5;
  Eigen::VectorXd nodes, weights;
  GaussLegendre(12, &nodes, &weights);  // exact for degree ≤ 23 per segment
  const Eigen::VectorXd x = s.control_points().reshaped();
  for (int d = 0; d < GetParam(); ++d) {
    double quadrature = 0.0;
    for (int seg = 0; seg < s.num_segments(); ++seg) {
      for (int q = 0; q < nodes.size(); ++q) {
        const Eigen::Vector3d y = s.Evaluate(s.t0() + (seg + nodes(q)) * s.dt(), d);
        quadrature += weights(q) * s.dt() * y.dot(W * y);
      }
    }
    const double exact = x.dot(s.DerivativeEnergyMatrix(d, W) * x);
    EXPECT_NEAR(exact, quadrature, 1e-9 * (1.0 + std::abs(quadrature))) << "d = " << d;
  }
}

INSTANTIATE_TEST_SUITE_P(Orders2To10, SplineOrderTest, ::testing::Range(2, kMaxSplineOrder + 1));

TEST(SplineTest, CubicBlendingMatrixIsTheTextbookOne) {
  Eigen::Matrix4d expected;
  expected << 1, -3, 3, -1, 4, 0, -6, 3, 1, 3, 3, -3, 0, 0, 0, 1;
  expected /= 6.0;
  EXPECT_LT((Eigen::MatrixXd(UniformBlendingMatrix(4)) - expected).norm(), 1e-15);
}

TEST(SplineTest, ValidRangeFollowsTheDesign) {
  // N + 1 = 15 control points, order 5, 0.5 s: [t0, t0 + (N + 2 − k) Δt] = [1, 6.5].
  const UniformBSpline<double, 4> s(5, 1.0, 0.5, Eigen::Matrix<double, 4, 15>::Zero());
  EXPECT_EQ(s.num_segments(), 11);
  EXPECT_DOUBLE_EQ(s.t_end(), 6.5);
  EXPECT_NO_THROW(s.Evaluate(6.5));
  EXPECT_NO_THROW(s.Evaluate(1.0));
}

TEST(SplineTest, RejectsTimesOutsideTheValidRange) {
  const Spline s = MakeRandomSpline(4, 8, 7);
  EXPECT_THROW(s.Evaluate(s.t0() - 1e-3), Error);
  EXPECT_THROW(s.Evaluate(s.t_end() + 1e-3), Error);
  EXPECT_THROW(s.Evaluate(std::numeric_limits<double>::quiet_NaN()), Error);
  EXPECT_THROW(s.Weights(s.t0(), -1), Error);
}

TEST(SplineTest, RejectsBadConstruction) {
  const Spline::ControlPoints c = Spline::ControlPoints::Zero(kDim, 5);
  EXPECT_THROW(Spline(0, 0.0, 0.5, c), Error);
  EXPECT_THROW(Spline(kMaxSplineOrder + 1, 0.0, 0.5, c), Error);
  EXPECT_THROW(Spline(6, 0.0, 0.5, c), Error);  // fewer control points than the order
  EXPECT_THROW(Spline(4, 0.0, 0.0, c), Error);
  EXPECT_THROW(Spline(4, 0.0, -1.0, c), Error);
  Spline::ControlPoints bad = c;
  bad(1, 2) = std::numeric_limits<double>::quiet_NaN();
  try {
    Spline(4, 0.0, 0.5, bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("control_points[2]"), std::string::npos) << e.what();
  }
}

// The same spline evaluated with autodiff control points: values agree with double and
// the derivatives carried by the scalar equal the analytic Jacobian.
TEST(SplineTest, AutodiffScalarAgreesWithDoubleAndJacobian) {
  using Ad = Eigen::AutoDiffScalar<Eigen::VectorXd>;
  const Spline s = MakeRandomSpline(5, 9, 8);
  const int num_params = kDim * s.num_control_points();
  UniformBSpline<Ad, kDim>::ControlPoints c(kDim, s.num_control_points());
  for (int i = 0; i < num_params; ++i) {
    c.data()[i] = Ad(s.control_points().data()[i], num_params, i);
  }
  const UniformBSpline<Ad, kDim> ad_spline(5, s.t0(), s.dt(), c);
  for (const double t : SampleTimes(s, 9)) {
    for (int d = 0; d < 5; ++d) {
      const auto y = ad_spline.Evaluate(t, d);
      const Eigen::Matrix<double, kDim, Eigen::Dynamic> J = s.Jacobian(t, d);
      for (int a = 0; a < kDim; ++a) {
        EXPECT_NEAR(y(a).value(), s.Evaluate(t, d)(a), 1e-12);
        EXPECT_LT((y(a).derivatives().transpose() - J.row(a)).norm(), 1e-12);
      }
    }
  }
}

}  // namespace
}  // namespace oat
