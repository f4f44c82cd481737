#include "oat/observability/landmark_information.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>

#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/common/test_jacobian.h"
#include "oat/model/stereo_landmark_model.h"
#include "oat/observability/observability_matrix.h"
#include "oat/observability/weights.h"

namespace oat {
namespace {

using Model = StereoLandmarkModel;

sensor::Calibration Rig() {
  sensor::Calibration rig;
  rig.T_IC_initial.p = Eigen::Vector3d(0.05, -0.03, 0.02);
  rig.T_IC_initial.q =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, -1).normalized()));
  rig.T_IC_true = rig.T_IC_initial;
  return rig;
}

// A moving, turning vehicle at a window start.
LandmarkWindowState<double> Motion() {
  LandmarkWindowState<double> x;
  x.R_WI = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.5, 1).normalized()).toRotationMatrix();
  x.v_W = Eigen::Vector3d(0.8, -0.4, 0.3);
  x.omega = Eigen::Vector3d(0.4, -0.9, 0.6);
  x.accel = Eigen::Vector3d(0.7, 0.2, 9.9);
  return x;
}

// The generic model's state for the same motion and a landmark at p_C in the left camera.
Eigen::Matrix<double, 26, 1> GenericState(const LandmarkWindowState<double>& x,
                                          const sensor::RigidTransform& T_IC,
                                          const Eigen::Vector3d& p_C) {
  const Eigen::Vector3d p(1.0, -2.0, 1.5);
  Eigen::Matrix<double, 26, 1> z = Eigen::Matrix<double, 26, 1>::Zero();
  z.segment<3>(0) = p;
  z.segment<4>(3) = Eigen::Quaterniond(x.R_WI).coeffs();
  z.segment<3>(7) = x.v_W;
  z.segment<3>(16) = T_IC.p;
  z.segment<4>(19) = T_IC.q.coeffs();
  z.segment<3>(23) = p + x.R_WI * (T_IC.q * p_C + T_IC.p);
  return z;
}

Eigen::Matrix<double, 6, 1> GenericInput(const LandmarkWindowState<double>& x) {
  Eigen::Matrix<double, 6, 1> u;
  u << x.omega, x.accel;
  return u;
}

Model GenericModel(const sensor::Calibration& rig) {
  Model model;
  model.camera = rig.camera;
  model.baseline = rig.baseline;
  return model;
}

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

}  // namespace
}  // namespace oat
