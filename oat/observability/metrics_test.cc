#include "oat/observability/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "oat/common/error.h"
#include "oat/common/test_jacobian.h"

namespace oat {
namespace {

constexpr MetricKind kAllKinds[] = {MetricKind::kTrace, MetricKind::kMinEig, MetricKind::kLogDet,
                                    MetricKind::kInverseCond, MetricKind::kAOptimal};

MetricOptions Options(MetricKind kind, bool marginal) {
  MetricOptions options;
  options.kind = kind;
  options.marginal = marginal;
  return options;
}

std::string Describe(const MetricOptions& options, const std::vector<int>& selection) {
  std::ostringstream text;
  text << MetricKindName(options.kind) << (options.marginal ? " marginal" : " sub-block")
       << " selection {";
  for (const int i : selection) text << ' ' << i;
  text << " }";
  return text.str();
}

/// Q diag(eigenvalues) Qᵀ with Q a random orthogonal matrix (QR of a Gaussian matrix).
Eigen::MatrixXd RandomSpd(unsigned seed, const Eigen::VectorXd& eigenvalues) {
  const int n = static_cast<int>(eigenvalues.size());
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd X(n, n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) X(i, j) = normal(rng);
  }
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(X).householderQ();
  const Eigen::MatrixXd M = Q * eigenvalues.asDiagonal() * Q.transpose();
  return 0.5 * (M + M.transpose());
}

/// A 6 × 6 SPD matrix with well-separated eigenvalues 1, 2, 3, 5, 8, 13.
Eigen::MatrixXd TestMatrix(unsigned seed = 7) {
  Eigen::VectorXd eigenvalues(6);
  eigenvalues << 1, 2, 3, 5, 8, 13;
  return RandomSpd(seed, eigenvalues);
}

/// A random n × n SPD matrix with eigenvalues uniform in [lo, hi].
Eigen::MatrixXd RandomSpdMatrix(unsigned seed, int n, double lo, double hi) {
  std::mt19937 rng(seed + 1000);
  std::uniform_real_distribution<double> uniform(lo, hi);
  Eigen::VectorXd eigenvalues(n);
  for (int i = 0; i < n; ++i) eigenvalues(i) = uniform(rng);
  return RandomSpd(seed, eigenvalues);
}

/// Smallest gap between consecutive eigenvalues of a symmetric matrix (∞ for 1 × 1).
double MinEigenvalueGap(const Eigen::MatrixXd& A) {
  const Eigen::VectorXd lambda = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A).eigenvalues();
  double gap = std::numeric_limits<double>::infinity();
  for (int i = 1; i < lambda.size(); ++i) gap = std::min(gap, lambda(i) - lambda(i - 1));
  return gap;
}

/// Checks ⟨Ḡ, dM⟩ against (J(M + h dM) − J(M − h dM)) / 2h for every dM = E_ij + E_ji
/// (i ≤ j, row by row: the columns of the check), h = ∛ε · max|M|.
/// With `scale`, of EvaluateScaledMetric.
void ExpectGradientMatchesCentralDifferences(const Eigen::MatrixXd& M,
                                             const std::vector<int>& selection,
                                             const MetricOptions& options,
                                             const Eigen::VectorXd& scale = {}) {
  SCOPED_TRACE(Describe(options, selection));
  Eigen::MatrixXd G;
  EvaluateScaledMetric(M, selection, options, scale, &G);
  const int n = static_cast<int>(M.rows());
  ASSERT_EQ(G.rows(), n);
  ASSERT_EQ(G.cols(), n);
  std::vector<Eigen::MatrixXd> directions;  // dM = E_ij + E_ji
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) {
      Eigen::MatrixXd dM = Eigen::MatrixXd::Zero(n, n);
      dM(i, j) += 1.0;
      dM(j, i) += 1.0;
      directions.push_back(dM);
    }
  }
  const int count = static_cast<int>(directions.size());
  Eigen::MatrixXd analytic(1, count);
  for (int k = 0; k < count; ++k) analytic(0, k) = G.cwiseProduct(directions[k]).sum();
  const auto plus = [&](const Eigen::MatrixXd& A, const Eigen::VectorXd& delta) {
    Eigen::MatrixXd B = A;
    for (int k = 0; k < count; ++k) {
      if (delta(k) != 0.0) B += delta(k) * directions[k];  // one at a time, in the check
    }
    return B;
  };
  const auto J = [&](const Eigen::MatrixXd& A) {
    return EvaluateScaledMetric(A, selection, options, scale);
  };
  EXPECT_TRUE(oat::testing::CheckJacobianOnManifold(
      J, M, plus, analytic, {.absolute = 1e-6, .relative = 1e-6},
      {.step = oat::testing::kCentralDifferenceStep * M.cwiseAbs().maxCoeff()}));
}

/// Runs `f`, expecting an Error whose message contains every one of `needles`.
template <typename F>
void ExpectErrorMentioning(F&& f, const std::vector<std::string>& needles) {
  try {
    f();
    ADD_FAILURE() << "no Error thrown";
  } catch (const Error& e) {
    const std::string message = e.what();
    for (const std::string& needle : needles) {
      EXPECT_NE(message.find(needle), std::string::npos)
          << "'" << needle << "' not in: " << message;
    }
  }
}

// ---------------------------------------------------------------------------------------
// Names.

TEST(MetricKindTest, NamesRoundTripThroughParse) {
  EXPECT_EQ(MetricKindName(MetricKind::kTrace), "trace");
  EXPECT_EQ(MetricKindName(MetricKind::kMinEig), "min_eig");
  EXPECT_EQ(MetricKindName(MetricKind::kLogDet), "log_det");
  EXPECT_EQ(MetricKindName(MetricKind::kInverseCond), "inverse_cond");
  EXPECT_EQ(MetricKindName(MetricKind::kAOptimal), "a_optimal");
  for (const MetricKind kind : kAllKinds) EXPECT_EQ(ParseMetricKind(MetricKindName(kind)), kind);
}

TEST(MetricKindTest, AOptimalRoundTripsThroughParse) {
  EXPECT_EQ(ParseMetricKind("a_optimal"), MetricKind::kAOptimal);
  EXPECT_EQ(ParseMetricKind(MetricKindName(MetricKind::kAOptimal)), MetricKind::kAOptimal);
  EXPECT_EQ(MetricKindName(ParseMetricKind("a_optimal", "planner.metric")), "a_optimal");
  ExpectErrorMentioning([] { ParseMetricKind("A_optimal"); }, {"metric", "A_optimal"});
}

TEST(MetricKindTest, ParseRejectsUnknownNameNamingFieldValueAndValidNames) {
  ExpectErrorMentioning(
      [] { ParseMetricKind("max_eig"); },
      {"metric", "max_eig", "trace", "min_eig", "log_det", "inverse_cond", "a_optimal"});
  ExpectErrorMentioning([] { ParseMetricKind("Trace", "planner.metric"); },
                        {"planner.metric", "Trace"});
}

// ---------------------------------------------------------------------------------------
// Known answers on the sub-block.

TEST(MetricSubBlockTest, TraceIsSumOfSelectedDiagonalEntries) {
  const Eigen::MatrixXd M = TestMatrix();
  EXPECT_NEAR(EvaluateMetric(M, {4, 1}, Options(MetricKind::kTrace, false)), M(4, 4) + M(1, 1),
              1e-14);
  EXPECT_NEAR(EvaluateMetric(M, {5, 0, 3}, Options(MetricKind::kTrace, false)),
              M(5, 5) + M(0, 0) + M(3, 3), 1e-14);
}

TEST(MetricSubBlockTest, MinEigMatchesTwoByTwoClosedForm) {
  // [[a, b], [b, c]] embedded at indices {4, 1} of a 6 × 6 with strong other couplings.
  const double a = 3.0, b = 1.5, c = 2.0;
  Eigen::MatrixXd M = Eigen::MatrixXd::Constant(6, 6, 0.3);
  M.diagonal().setConstant(10.0);
  M(4, 4) = a;
  M(1, 1) = c;
  M(4, 1) = M(1, 4) = b;
  const double expected = 0.5 * (a + c) - std::sqrt(0.25 * (a - c) * (a - c) + b * b);
  EXPECT_NEAR(EvaluateMetric(M, {4, 1}, Options(MetricKind::kMinEig, false)), expected, 1e-14);
  EXPECT_NEAR(EvaluateMetric(M, {1, 4}, Options(MetricKind::kMinEig, false)), expected, 1e-14);
}

TEST(MetricSubBlockTest, LogDetOfDiagonalIsSumOfLogs) {
  Eigen::VectorXd d(6);
  d << 0.5, 2.0, 3.0, 1e-3, 7.0, 0.0;
  const Eigen::MatrixXd M = d.asDiagonal();
  MetricOptions options = Options(MetricKind::kLogDet, false);
  options.log_det_epsilon = 1e-6;
  const double eps = options.log_det_epsilon;
  EXPECT_NEAR(EvaluateMetric(M, {4, 1, 3}, options),
              std::log(7.0 + eps) + std::log(2.0 + eps) + std::log(1e-3 + eps), 1e-13);
  // A singular selection is finite thanks to ε: log(0 + ε).
  EXPECT_NEAR(EvaluateMetric(M, {5}, options), std::log(eps), 1e-13);
}

TEST(MetricSubBlockTest, InverseCondOfDiagonalIsMinOverMax) {
  Eigen::VectorXd d(6);
  d << 0.5, 2.0, 3.0, 1e-3, 7.0, 4.0;
  const Eigen::MatrixXd M = d.asDiagonal();
  const MetricOptions options = Options(MetricKind::kInverseCond, false);
  EXPECT_NEAR(EvaluateMetric(M, {4, 1, 3}, options), 1e-3 / 7.0, 1e-15);
  EXPECT_NEAR(EvaluateMetric(M, {5, 2}, options), 3.0 / 4.0, 1e-15);
  EXPECT_DOUBLE_EQ(EvaluateMetric(M, {2}, options), 1.0);
}

TEST(MetricSubBlockTest, InverseCondMatchesTwoByTwoClosedForm) {
  const double a = 4.0, b = -1.0, c = 1.0;
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(3, 3);
  M(2, 2) = a;
  M(0, 0) = c;
  M(2, 0) = M(0, 2) = b;
  const double mean = 0.5 * (a + c);
  const double radius = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
  EXPECT_NEAR(EvaluateMetric(M, {2, 0}, Options(MetricKind::kInverseCond, false)),
              (mean - radius) / (mean + radius), 1e-14);
}

TEST(MetricSubBlockTest, InverseCondOfZeroInformationIsZeroWithZeroGradient) {
  const Eigen::MatrixXd M = Eigen::MatrixXd::Zero(4, 4);
  Eigen::MatrixXd G;
  EXPECT_EQ(EvaluateMetric(M, {1, 3}, Options(MetricKind::kInverseCond, false), &G), 0.0);
  EXPECT_TRUE(G.isZero(0.0));
}

TEST(MetricSubBlockTest, AOptimalOfDiagonalIsMinusSumOfReciprocals) {
  Eigen::VectorXd d(6);
  d << 0.5, 2.0, 3.0, 1e-3, 7.0, 0.0;
  const Eigen::MatrixXd M = d.asDiagonal();
  // The default ε and a large one, so that a missing or doubled ε is visible.
  for (const double eps : {1e-9, 0.25}) {
    MetricOptions options = Options(MetricKind::kAOptimal, false);
    options.log_det_epsilon = eps;
    SCOPED_TRACE("epsilon " + std::to_string(eps));
    const double expected = -(1.0 / (d(0) + eps) + 1.0 / (d(1) + eps));
    Eigen::MatrixXd G;
    EXPECT_NEAR(EvaluateMetric(M, {0, 1}, options, &G), expected, 1e-14 * std::abs(expected));
    EXPECT_NEAR(EvaluateMetric(M, {1, 0}, options), expected, 1e-14 * std::abs(expected));
    // Ḡ = (A + εI)⁻²: positive, since more information is better.
    for (int i = 0; i < 2; ++i) {
      const double expected_G = 1.0 / ((d(i) + eps) * (d(i) + eps));
      EXPECT_NEAR(G(i, i), expected_G, 1e-14 * expected_G) << i;
    }
    EXPECT_EQ(G(0, 1), 0.0);
    EXPECT_NEAR(G.sum(), G(0, 0) + G(1, 1), 1e-14 * G.sum());
    // A tiny and a zero eigenvalue: finite, −(1/(1e-3 + ε) + 1/ε).
    const double singular = -(1.0 / (1e-3 + eps) + 1.0 / eps);
    EXPECT_NEAR(EvaluateMetric(M, {3, 5}, options), singular, 1e-13 * std::abs(singular));
  }
}

TEST(MetricSubBlockTest, SelectionOrderPermutesSelectedMatrixButNotTheMetric) {
  const Eigen::MatrixXd M = TestMatrix();
  for (const bool marginal : {false, true}) {
    for (const MetricKind kind : kAllKinds) {
      const MetricOptions options = Options(kind, marginal);
      SCOPED_TRACE(Describe(options, {5, 0, 3}));
      const Eigen::MatrixXd A = SelectedInformation(M, {5, 0, 3}, options);
      const Eigen::MatrixXd B = SelectedInformation(M, {0, 3, 5}, options);
      // A is ordered as its selection: A(p, q) is information between selection[p], [q].
      const int to_b[] = {2, 0, 1};
      for (int p = 0; p < 3; ++p) {
        for (int q = 0; q < 3; ++q) EXPECT_NEAR(A(p, q), B(to_b[p], to_b[q]), 1e-12);
      }
      EXPECT_NEAR(EvaluateMetric(M, {5, 0, 3}, options), EvaluateMetric(M, {0, 3, 5}, options),
                  1e-12);
    }
  }
  EXPECT_EQ(SelectedInformation(M, {4, 1}, MetricOptions())(0, 1), M(4, 1));
  EXPECT_EQ(SelectedInformation(M, {4, 1}, MetricOptions())(0, 0), M(4, 4));
}

TEST(MetricSubBlockTest, OnlySymmetricPartOfMMatters) {
  const Eigen::MatrixXd M = TestMatrix();
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(6, 6);
  W(1, 4) = 0.7;
  W(4, 1) = -0.7;
  W(0, 2) = 0.3;
  W(2, 0) = -0.3;
  for (const bool marginal : {false, true}) {
    for (const MetricKind kind : kAllKinds) {
      const MetricOptions options = Options(kind, marginal);
      SCOPED_TRACE(Describe(options, {4, 1}));
      EXPECT_NEAR(EvaluateMetric(M + W, {4, 1}, options), EvaluateMetric(M, {4, 1}, options),
                  1e-12);
    }
  }
}

// ---------------------------------------------------------------------------------------
// The marginal (Schur complement).

TEST(MetricMarginalTest, EqualsInverseOfSelectedBlockOfInverse) {
  const Eigen::MatrixXd M = TestMatrix();
  const Eigen::MatrixXd M_inv = Eigen::FullPivLU<Eigen::MatrixXd>(M).inverse();
  for (const std::vector<int>& selection :
       {std::vector<int>{4, 1}, std::vector<int>{5, 0, 3}, std::vector<int>{2}}) {
    const int k = static_cast<int>(selection.size());
    Eigen::MatrixXd covariance_SS(k, k);
    for (int p = 0; p < k; ++p) {
      for (int q = 0; q < k; ++q) covariance_SS(p, q) = M_inv(selection[p], selection[q]);
    }
    const Eigen::MatrixXd expected = Eigen::FullPivLU<Eigen::MatrixXd>(covariance_SS).inverse();

    MetricOptions exact = Options(MetricKind::kTrace, true);
    exact.marginal_regularization = 0.0;
    EXPECT_LT((SelectedInformation(M, selection, exact) - expected).norm(), 1e-12 * M.norm());
    // The default regularisation moves it by about δ ‖M_SR M_RR⁻¹‖², δ ≈ 1e-10 · 5.
    EXPECT_LT(
        (SelectedInformation(M, selection, Options(MetricKind::kTrace, true)) - expected).norm(),
        1e-8 * M.norm());
  }
}

TEST(MetricMarginalTest, AOptimalIsMinusTraceOfSelectedBlockOfInverse) {
  // Schur complement: (M_SS − M_SR M_RR⁻¹ M_RS)⁻¹ = (M⁻¹)_SS, so J = −tr((M⁻¹)_SS) at δ = 0,
  // ε = 0: minus the summed marginal variances.
  MetricOptions options = Options(MetricKind::kAOptimal, true);
  options.marginal_regularization = 0.0;
  options.log_det_epsilon = 0.0;
  for (unsigned seed = 0; seed < 5; ++seed) {
    const Eigen::MatrixXd M = RandomSpdMatrix(seed, 7, 0.2, 20.0);
    const Eigen::MatrixXd M_inv = Eigen::FullPivLU<Eigen::MatrixXd>(M).inverse();
    for (const std::vector<int>& selection :
         {std::vector<int>{4, 1}, std::vector<int>{6, 0, 3}, std::vector<int>{2}}) {
      SCOPED_TRACE(Describe(options, selection) + " seed " + std::to_string(seed));
      double expected = 0.0;
      for (const int i : selection) expected -= M_inv(i, i);
      const double J = EvaluateMetric(M, selection, options);
      EXPECT_LE(std::abs(J - expected), 1e-10 * std::abs(expected)) << J << " vs " << expected;
      // And differs from the sub-block's −tr(M_SS⁻¹), which ignores the other states.
      MetricOptions sub_block = options;
      sub_block.marginal = false;
      EXPECT_GT(std::abs(EvaluateMetric(M, selection, sub_block) - expected),
                1e-6 * std::abs(expected));
    }
  }
}

TEST(MetricMarginalTest, TwoByTwoIsSchurComplementWithDocumentedRegularization) {
  // [[a, b], [b, c]], S = {0}: A = a − b² / (c + δ), δ = ρ max(1, c).
  const double a = 3.0, b = 1.2;
  MetricOptions options = Options(MetricKind::kTrace, true);
  options.marginal_regularization = 0.25;
  for (const double c : {0.4, 2.0}) {
    Eigen::Matrix2d M;
    M << a, b, b, c;
    const double delta = 0.25 * std::max(1.0, c);
    EXPECT_NEAR(EvaluateMetric(M, {0}, options), a - b * b / (c + delta), 1e-14) << "c = " << c;
  }
}

TEST(MetricMarginalTest, FullSelectionEqualsSubBlock) {
  const Eigen::MatrixXd M = TestMatrix();
  const std::vector<int> all = {3, 0, 5, 1, 4, 2};
  for (const MetricKind kind : kAllKinds) {
    Eigen::MatrixXd G_marginal, G_sub;
    EXPECT_EQ(EvaluateMetric(M, all, Options(kind, true), &G_marginal),
              EvaluateMetric(M, all, Options(kind, false), &G_sub));
    EXPECT_EQ(G_marginal, G_sub);
  }
  // All of M, reordered: the min eigenvalue is the smallest of M's, 1.
  EXPECT_NEAR(EvaluateMetric(M, all, Options(MetricKind::kMinEig, true)), 1.0, 1e-12);
}

TEST(MetricMarginalTest, UncoupledStatesLeaveSubBlockUnchanged) {
  // M = blockdiag(M_SS, M_RR) after permutation: M_SR = 0, so the marginal is M_SS.
  const Eigen::MatrixXd B = TestMatrix().topLeftCorner(3, 3);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(5, 5);
  const int s[] = {4, 1};
  const int r[] = {0, 2, 3};
  M(s[0], s[0]) = 2.0;
  M(s[1], s[1]) = 5.0;
  M(s[0], s[1]) = M(s[1], s[0]) = 1.0;
  for (int p = 0; p < 3; ++p) {
    for (int q = 0; q < 3; ++q) M(r[p], r[q]) = B(p, q);
  }
  Eigen::Matrix2d expected;
  expected << 2.0, 1.0, 1.0, 5.0;
  EXPECT_EQ(SelectedInformation(M, {4, 1}, Options(MetricKind::kTrace, true)),
            Eigen::MatrixXd(expected));
}

TEST(MetricMarginalTest, FiniteWhenTheOtherStatesAreUnobservable) {
  // State 1 carries no information at all: M_RR is singular without regularisation.
  Eigen::Matrix3d M;
  M << 2.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.5, 0.0, 3.0;
  for (const MetricKind kind : kAllKinds) {
    const double J = EvaluateMetric(M, {0}, Options(kind, true));
    EXPECT_TRUE(std::isfinite(J)) << MetricKindName(kind);
  }
  EXPECT_NEAR(EvaluateMetric(M, {0}, Options(MetricKind::kTrace, true)), 2.0 - 0.25 / 3.0, 1e-9);
}

TEST(MetricMarginalTest, NeverExceedsSubBlockInformation) {
  // M_SR M_RR⁻¹ M_RS ⪰ 0, so the marginal ⪯ the sub-block: every metric is monotone.
  for (unsigned seed = 0; seed < 5; ++seed) {
    const Eigen::MatrixXd M = TestMatrix(seed);
    for (const MetricKind kind : kAllKinds) {
      if (kind == MetricKind::kInverseCond) continue;  // A ratio: not Loewner-monotone.
      EXPECT_LT(EvaluateMetric(M, {4, 1}, Options(kind, true)),
                EvaluateMetric(M, {4, 1}, Options(kind, false)))
          << MetricKindName(kind) << " seed " << seed;
    }
  }
}

// ---------------------------------------------------------------------------------------
// Gradients.

const std::vector<std::vector<int>>& GradientSelections() {
  static const std::vector<std::vector<int>> selections = {
      {4, 1}, {5, 0, 3}, {2}, {3, 0, 5, 1, 4, 2}};
  return selections;
}

TEST(MetricGradientTest, TestMatrixSelectionsHaveSeparatedEigenvalues) {
  // Precondition of the finite-difference tests: min_eig and inverse_cond are smooth there.
  const Eigen::MatrixXd M = TestMatrix();
  for (const bool marginal : {false, true}) {
    for (const std::vector<int>& selection : GradientSelections()) {
      const Eigen::MatrixXd A =
          SelectedInformation(M, selection, Options(MetricKind::kTrace, marginal));
      EXPECT_GT(MinEigenvalueGap(A), 0.1)
          << Describe(Options(MetricKind::kTrace, marginal), selection);
    }
  }
}

TEST(MetricGradientTest, MatchesCentralDifferences) {
  const Eigen::MatrixXd M = TestMatrix();
  for (const bool marginal : {false, true}) {
    for (const MetricKind kind : kAllKinds) {
      for (const std::vector<int>& selection : GradientSelections()) {
        ExpectGradientMatchesCentralDifferences(M, selection, Options(kind, marginal));
      }
    }
  }
}

TEST(MetricGradientTest, MatchesCentralDifferencesThroughTheRegularization) {
  // A large ρ makes δ = ρ max(1, tr(M_RR)/|R|) matter; M scaled by 10 (mean diagonal > 1,
  // δ follows M_RR) and by 0.05 (mean diagonal < 1, δ = ρ fixed).
  for (const double scale : {10.0, 0.05}) {
    const Eigen::MatrixXd M = scale * TestMatrix();
    for (const MetricKind kind : kAllKinds) {
      MetricOptions options = Options(kind, true);
      options.marginal_regularization = 0.05;
      SCOPED_TRACE("scale " + std::to_string(scale));
      ExpectGradientMatchesCentralDifferences(M, {4, 1}, options);
      ExpectGradientMatchesCentralDifferences(M, {5, 0, 3}, options);
    }
  }
}

TEST(MetricGradientTest, LogDetMatchesCentralDifferencesWithLargeEpsilon) {
  // ε enters (A + εI)⁻¹; a large ε makes a wrong ε in the gradient visible.
  MetricOptions options = Options(MetricKind::kLogDet, false);
  options.log_det_epsilon = 0.5;
  ExpectGradientMatchesCentralDifferences(TestMatrix(), {4, 1}, options);
  options.marginal = true;
  ExpectGradientMatchesCentralDifferences(TestMatrix(), {5, 0, 3}, options);
}

TEST(MetricGradientTest, AOptimalMatchesCentralDifferencesOnRandomSpdMatrices) {
  for (unsigned seed = 0; seed < 4; ++seed) {
    const Eigen::MatrixXd M = RandomSpdMatrix(seed, 6, 0.5, 10.0);
    SCOPED_TRACE("seed " + std::to_string(seed));
    for (const bool marginal : {false, true}) {
      for (const double eps : {1e-9, 0.5}) {  // a large ε makes a wrong ε visible
        MetricOptions options = Options(MetricKind::kAOptimal, marginal);
        options.log_det_epsilon = eps;
        SCOPED_TRACE("epsilon " + std::to_string(eps));
        for (const std::vector<int>& selection : GradientSelections()) {
          ExpectGradientMatchesCentralDifferences(M, selection, options);
        }
      }
    }
  }
}

// Scales (D M D, issue 32): the closed forms −Σ (M⁻¹)_pp / s_p² (marginal a_optimal) and
// log det A + 2 Σ log s_p, and every kind's gradient D Ḡ' D against central differences.
TEST(MetricScaleTest, ScaledMetricsMatchTheirClosedForms) {
  const Eigen::MatrixXd M = RandomSpdMatrix(2, 6, 0.5, 10.0);
  const std::vector<int> selection = {4, 1, 5};
  Eigen::VectorXd s(3);
  s << 0.05, 0.0175, 0.01;
  const Eigen::MatrixXd P = M.inverse();
  MetricOptions a_optimal = Options(MetricKind::kAOptimal, true);
  a_optimal.log_det_epsilon = 0.0;
  a_optimal.marginal_regularization = 0.0;
  double expected = 0.0;
  for (int p = 0; p < 3; ++p) expected -= P(selection[p], selection[p]) / (s(p) * s(p));
  EXPECT_NEAR(EvaluateScaledMetric(M, selection, a_optimal, s), expected,
              1e-10 * std::abs(expected));
  MetricOptions log_det = Options(MetricKind::kLogDet, false);
  log_det.log_det_epsilon = 0.0;
  const double unscaled = EvaluateMetric(M, selection, log_det);
  EXPECT_NEAR(EvaluateScaledMetric(M, selection, log_det, s),
              unscaled + 2.0 * s.array().log().sum(), 1e-10);
  // No scale is the unscaled metric, to the bit.
  EXPECT_EQ(EvaluateScaledMetric(M, selection, a_optimal, Eigen::VectorXd()),
            EvaluateMetric(M, selection, a_optimal));
}

TEST(MetricScaleTest, GradientMatchesCentralDifferences) {
  const Eigen::MatrixXd M = RandomSpdMatrix(5, 6, 0.5, 10.0);
  Eigen::VectorXd s(2);
  s << 0.3, 2.5;
  for (const MetricKind kind : kAllKinds) {
    for (const bool marginal : {false, true}) {
      ExpectGradientMatchesCentralDifferences(M, {3, 0}, Options(kind, marginal), s);
    }
  }
}

TEST(MetricScaleTest, BadScalesNameTheField) {
  const Eigen::MatrixXd M = TestMatrix();
  ExpectErrorMentioning(
      [&] {
        EvaluateScaledMetric(M, {0, 1}, MetricOptions{}, Eigen::Vector3d(1, 1, 1));
      },
      {"scale (size) = 3", "one per selected coordinate (2)"});
  ExpectErrorMentioning(
      [&] {
        EvaluateScaledMetric(M, {0, 1}, MetricOptions{}, Eigen::Vector2d(1, -2));
      },
      {"scale[1] = -2", "must be a finite number > 0"});
}

TEST(MetricGradientTest, IsSymmetric) {
  const Eigen::MatrixXd M = TestMatrix(3);
  for (const bool marginal : {false, true}) {
    for (const MetricKind kind : kAllKinds) {
      Eigen::MatrixXd G;
      EvaluateMetric(M, {5, 0, 3}, Options(kind, marginal), &G);
      EXPECT_EQ(G, G.transpose()) << Describe(Options(kind, marginal), {5, 0, 3});
    }
  }
}

TEST(MetricGradientTest, SubBlockGradientVanishesOutsideSelection) {
  const Eigen::MatrixXd M = TestMatrix();
  for (const MetricKind kind : kAllKinds) {
    Eigen::MatrixXd G;
    EvaluateMetric(M, {4, 1}, Options(kind, false), &G);
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 6; ++j) {
        const bool selected = (i == 4 || i == 1) && (j == 4 || j == 1);
        if (!selected) {
          EXPECT_EQ(G(i, j), 0.0) << MetricKindName(kind) << " " << i << j;
        }
      }
    }
  }
  // tr of the sub-block: Ḡ is the selector.
  Eigen::MatrixXd G;
  EvaluateMetric(M, {4, 1}, Options(MetricKind::kTrace, false), &G);
  EXPECT_EQ(G(4, 4), 1.0);
  EXPECT_EQ(G(1, 1), 1.0);
  EXPECT_EQ(G(4, 1), 0.0);
}

// ---------------------------------------------------------------------------------------
// Bad input.

TEST(MetricErrorTest, EmptySelectionNamesSelection) {
  const Eigen::MatrixXd M = TestMatrix();
  ExpectErrorMentioning([&] { EvaluateMetric(M, {}, MetricOptions()); }, {"selection", "empty"});
  ExpectErrorMentioning([&] { SelectedInformation(M, {}, MetricOptions()); }, {"selection"});
}

TEST(MetricErrorTest, OutOfRangeIndexNamesFieldAndValue) {
  const Eigen::MatrixXd M = TestMatrix();
  ExpectErrorMentioning(
      [&] {
        EvaluateMetric(M, {1, 7}, MetricOptions());
      },
      {"selection[1]", "7", "[0, 6)"});
  ExpectErrorMentioning([&] { EvaluateMetric(M, {-1}, MetricOptions()); }, {"selection[0]", "-1"});
  ExpectErrorMentioning([&] { SelectedInformation(M, {6}, Options(MetricKind::kTrace, true)); },
                        {"selection[0]", "6"});
}

TEST(MetricErrorTest, DuplicateIndexNamesBothPositions) {
  const Eigen::MatrixXd M = TestMatrix();
  ExpectErrorMentioning(
      [&] {
        EvaluateMetric(M, {4, 1, 4}, MetricOptions());
      },
      {"selection[2]", "4", "selection[0]"});
}

TEST(MetricErrorTest, NonFiniteEntryOfMNamesTheEntry) {
  Eigen::MatrixXd M = TestMatrix();
  M(2, 3) = std::numeric_limits<double>::quiet_NaN();
  ExpectErrorMentioning([&] { EvaluateMetric(M, {4, 1}, MetricOptions()); }, {"M(2, 3)", "nan"});
  M(2, 3) = std::numeric_limits<double>::infinity();
  ExpectErrorMentioning([&] { SelectedInformation(M, {0}, MetricOptions()); }, {"M(2, 3)", "inf"});
}

TEST(MetricErrorTest, NonSquareMNamesShape) {
  const Eigen::MatrixXd M = Eigen::MatrixXd::Identity(6, 5);
  ExpectErrorMentioning([&] { EvaluateMetric(M, {0}, MetricOptions()); }, {"M", "6 x 5", "square"});
}

TEST(MetricErrorTest, NegativeOptionsNameTheOption) {
  const Eigen::MatrixXd M = TestMatrix();
  MetricOptions options;
  options.log_det_epsilon = -1.0;
  ExpectErrorMentioning([&] { EvaluateMetric(M, {0}, options); }, {"log_det_epsilon", "-1"});
  options = MetricOptions();
  options.marginal_regularization = -0.5;
  ExpectErrorMentioning([&] { EvaluateMetric(M, {0}, options); },
                        {"marginal_regularization", "-0.5"});
}

TEST(MetricErrorTest, UnregularizedMarginalOverUnobservableStateThrows) {
  // State 1 carries no information and δ = 0: M_RR + δI is singular.
  Eigen::Matrix3d M;
  M << 2.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.5, 0.0, 3.0;
  MetricOptions options = Options(MetricKind::kTrace, true);
  options.marginal_regularization = 0.0;
  ExpectErrorMentioning([&] { EvaluateMetric(M, {0}, options); }, {"M_RR", "singular"});
}

TEST(MetricErrorTest, LogDetOfIndefiniteSelectionThrows) {
  Eigen::Matrix2d M;
  M << 1.0, 0.0, 0.0, -1.0;
  ExpectErrorMentioning(
      [&] {
        EvaluateMetric(M, {0, 1}, Options(MetricKind::kLogDet, false));
      },
      {"log_det_epsilon", "positive definite"});
}

TEST(MetricErrorTest, AOptimalOfIndefiniteSelectionThrows) {
  Eigen::Matrix2d M;
  M << 1.0, 0.0, 0.0, -1.0;
  ExpectErrorMentioning(
      [&] {
        EvaluateMetric(M, {0, 1}, Options(MetricKind::kAOptimal, false));
      },
      {"a_optimal", "log_det_epsilon", "positive definite", "-1"});
  // The marginal of [[1, 2], [2, 1]] on {0} is 1 − 4 = −3 (δ = 0), with or without gradient.
  Eigen::Matrix2d N;
  N << 1.0, 2.0, 2.0, 1.0;
  MetricOptions options = Options(MetricKind::kAOptimal, true);
  options.marginal_regularization = 0.0;
  Eigen::MatrixXd G;
  ExpectErrorMentioning([&] { EvaluateMetric(N, {0}, options, &G); },
                        {"a_optimal", "positive definite", "-3"});
  // A zero selection at ε = 0 is not positive definite either: an Error, not −inf or NaN.
  MetricOptions no_epsilon = Options(MetricKind::kAOptimal, false);
  no_epsilon.log_det_epsilon = 0.0;
  ExpectErrorMentioning(
      [&] {
        EvaluateMetric(Eigen::MatrixXd::Zero(3, 3), {0, 2}, no_epsilon);
      },
      {"a_optimal", "positive definite"});
}

TEST(MetricErrorTest, AOptimalThatOverflowsThrowsInsteadOfReturningInfinity) {
  // Positive definite, but 1/1e-310 overflows: J would be −inf.
  MetricOptions options = Options(MetricKind::kAOptimal, false);
  options.log_det_epsilon = 0.0;
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(3, 3);
  M(1, 1) = 1e-310;
  ExpectErrorMentioning([&] { EvaluateMetric(M, {0, 1}, options); }, {"a_optimal", "singular"});
  // J = −(1 + 1e200) is finite but its gradient 1e400 is not.
  M(1, 1) = 1e-200;
  EXPECT_TRUE(std::isfinite(EvaluateMetric(M, {0, 1}, options)));
  Eigen::MatrixXd G;
  ExpectErrorMentioning([&] { EvaluateMetric(M, {0, 1}, options, &G); }, {"a_optimal", "gradient"});
}

}  // namespace
}  // namespace oat
