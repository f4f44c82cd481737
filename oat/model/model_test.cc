#include <gtest/gtest.h>

#include <random>

#include "oat/common/jet.h"
#include "oat/common/test_jacobian.h"
#include "oat/model/linear_model.h"
#include "oat/model/manifold.h"
#include "oat/model/test_models.h"
#include "oat/model/unicycle_model.h"
#include "oat/model/visual_inertial_model.h"

namespace oat {
namespace {

using Vi = VisualInertialModel;
using ViState = Eigen::Matrix<double, 23, 1>;
using ViInput = Eigen::Matrix<double, 6, 1>;
using ViTangent = Eigen::Matrix<double, 21, 1>;

using testing::CheckJacobian;
using testing::JacobiansAgree;
using testing::NumericJacobian;
using testing::RandomViInput;
using testing::RandomViState;

TEST(ManifoldTest, MinusInvertsPlus) {
  const ViState z = RandomViState(1);
  ViTangent delta;
  for (int i = 0; i < 21; ++i) delta(i) = 0.1 * std::sin(i + 1.0);
  const ViState moved = Plus<double, 23, 21>(Vi::kBlocks, z, delta);
  EXPECT_LT((Minus<23, 21>(Vi::kBlocks, moved, z) - delta).norm(), 1e-12);
  EXPECT_NEAR(moved.segment<4>(Vi::kQ).norm(), 1.0, 1e-15);
}

TEST(ManifoldTest, PlusJacobianMatchesCentralDifferences) {
  const ViState z = RandomViState(2);
  const Eigen::Matrix<double, 23, 21> J = PlusJacobian<23, 21>(Vi::kBlocks, z);
  const auto plus = [&](const ViTangent& delta) {
    return Plus<double, 23, 21>(Vi::kBlocks, z, delta);
  };
  // 2e-10 per entry bounds each column's norm (23 entries) by 1e-9.
  EXPECT_TRUE(CheckJacobian(plus, ViTangent::Zero().eval(), J, {.absolute = 2e-10}));
}

TEST(ManifoldTest, FindBlockNamesTheValidBlocks) {
  EXPECT_EQ(FindBlock(Vi::kBlocks, "p_IC").tangent_offset, 15);
  try {
    FindBlock(Vi::kBlocks, "p_CI");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("p_IC"), std::string::npos);
  }
}

// Integrates ż = f(z, u − [n_g; n_a]) + [0; 0; 0; n_bg; n_ba; 0; 0] with RK4 for time τ.
ViState Flow(const ViState& z0, const ViInput& u, const Eigen::Matrix<double, 12, 1>& w,
             double tau) {
  const Vi model;
  const auto f = [&](const ViState& z) {
    ViInput noisy = u;
    noisy.head<3>() -= w.segment<3>(0);
    noisy.tail<3>() -= w.segment<3>(3);
    ViState z_dot = model.Dynamics<double>(z, noisy);
    z_dot.segment<3>(Vi::kBg) += w.segment<3>(6);
    z_dot.segment<3>(Vi::kBa) += w.segment<3>(9);
    return z_dot;
  };
  const int steps = 20;
  const double dt = tau / steps;
  ViState z = z0;
  for (int i = 0; i < steps; ++i) {
    const ViState k1 = f(z), k2 = f(z + 0.5 * dt * k1), k3 = f(z + 0.5 * dt * k2),
                  k4 = f(z + dt * k3);
    z += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    z.segment<4>(Vi::kQ).normalize();
  }
  return z;
}

// The error-state Jacobians against the flow: the map (δ₀, w) ↦ δ(τ) = flow(z ⊞ δ₀, w) ⊟
// flow(z, 0) has Jacobians ≈ exp(Fτ) and ≈ ∫ exp(F s) G ds; central differences in δ₀ and w
// with a Richardson extrapolation in τ recover F and G to O(τ²).
TEST(VisualInertialModelTest, ErrorStateJacobiansMatchTheLinearisedFlow) {
  const Vi model;
  const ViState z = RandomViState(3);
  const ViInput u = RandomViInput(3);
  Eigen::Matrix<double, 21, 21> F;
  Eigen::Matrix<double, 21, 12> G;
  model.ErrorStateJacobians<double>(z, u, &F, &G);
  const Eigen::Matrix<double, 12, 1> no_noise = Eigen::Matrix<double, 12, 1>::Zero();
  const auto numeric = [&](double tau, Eigen::Matrix<double, 21, 21>* Fn,
                           Eigen::Matrix<double, 21, 12>* Gn) {
    const ViState nominal = Flow(z, u, no_noise, tau);
    const auto from_start = [&](const ViTangent& delta) {
      return Minus<23, 21>(Vi::kBlocks,
                           Flow(Plus<double, 23, 21>(Vi::kBlocks, z, delta), u, no_noise, tau),
                           nominal);
    };
    const auto from_noise = [&](const Eigen::Matrix<double, 12, 1>& w) {
      return Minus<23, 21>(Vi::kBlocks, Flow(z, u, w, tau), nominal);
    };
    *Fn = (NumericJacobian(from_start, ViTangent::Zero().eval()) -
           Eigen::Matrix<double, 21, 21>::Identity()) /
          tau;
    *Gn = NumericJacobian(from_noise, no_noise) / tau;
  };
  const double tau = 2e-3;
  Eigen::Matrix<double, 21, 21> F1, F2;
  Eigen::Matrix<double, 21, 12> G1, G2;
  numeric(tau, &F1, &G1);
  numeric(tau / 2, &F2, &G2);
  const Eigen::Matrix<double, 21, 21> F_numeric = 2 * F2 - F1;
  const Eigen::Matrix<double, 21, 12> G_numeric = 2 * G2 - G1;
  EXPECT_TRUE(JacobiansAgree(F, F_numeric, {.absolute = 1e-4})) << "F";
  EXPECT_TRUE(JacobiansAgree(G, G_numeric, {.absolute = 1e-4})) << "G";
}

TEST(VisualInertialModelTest, MeasurementIsTheCameraPose) {
  const Vi model;
  const ViState z = RandomViState(4);
  const Eigen::Matrix<double, 7, 1> h = model.Measurement<double>(z);
  const Eigen::Quaterniond q(z.segment<4>(Vi::kQ)), q_IC(z.segment<4>(Vi::kQic));
  const Eigen::Isometry3d T_WI = Eigen::Translation3d(z.segment<3>(Vi::kP)) * q;
  const Eigen::Isometry3d T_IC = Eigen::Translation3d(z.segment<3>(Vi::kPic)) * q_IC;
  const Eigen::Isometry3d T_WC = T_WI * T_IC;
  EXPECT_LT((h.head<3>() - T_WC.translation()).norm(), 1e-14);
  EXPECT_LT((Eigen::Quaterniond(h.tail<4>()).toRotationMatrix() - T_WC.rotation()).norm(), 1e-14);
}

// For Euclidean models the error-state F is ∂f/∂z: check it with jets.
template <typename Model>
void ExpectFIsTheDynamicsJacobian(const Model& model, const Eigen::Matrix<double, 3, 1>& z,
                                  const Eigen::Matrix<double, Model::kInputDim, 1>& u) {
  using J = Jet<double, 3>;
  Eigen::Matrix<J, 3, 1> zj;
  for (int i = 0; i < 3; ++i) zj(i) = J::Variable(z(i), i, 3);
  const Eigen::Matrix<J, 3, 1> f = model.Dynamics(zj, u.template cast<J>().eval());
  Eigen::Matrix<double, 3, 3> F;
  Eigen::Matrix<double, 3, Model::kNoiseDim> G;
  model.ErrorStateJacobians(z, u, &F, &G);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(F(r, c), f(r).derivative(c), 1e-14);
  }
}

TEST(UnicycleModelTest, ErrorStateJacobianIsTheDynamicsJacobian) {
  ExpectFIsTheDynamicsJacobian(UnicycleModel<UnicycleSensor::kPosition>{},
                               Eigen::Vector3d(1.0, -2.0, 0.7), Eigen::Vector2d(1.5, 0.3));
  LinearModel<3, 1, 1> lti;
  lti.A << 0, 1, 0, 0, 0, 1, -1, -2, -3;
  lti.B << 0, 0, 1;
  ExpectFIsTheDynamicsJacobian(lti, Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Matrix<double, 1, 1>(2));
}

TEST(UnicycleModelTest, RangeSensorMeasuresDistanceToOrigin) {
  const UnicycleModel<UnicycleSensor::kRange> model;
  EXPECT_NEAR(model.Measurement<double>(Eigen::Vector3d(3, 4, 1))(0), 5.0, 1e-15);
}

}  // namespace
}  // namespace oat
