#include "oat/common/so3.h"

#include <gtest/gtest.h>

namespace oat {
namespace {

TEST(So3Test, SkewIsTheCrossProductMatrix) {
  const Eigen::Vector3d v(0.3, -1.2, 2.0), w(-0.7, 0.4, 1.1);
  EXPECT_LT((Skew(v) * w - v.cross(w)).norm(), 1e-15);
  EXPECT_LT((Skew(v) + Skew(v).transpose()).norm(), 1e-15);
}

TEST(So3Test, ExpMatchesAngleAxis) {
  for (const double angle : {1e-9, 1e-4, 0.3, 2.0, 3.1}) {
    const Eigen::Vector3d axis = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
    const Eigen::Quaterniond expected(Eigen::AngleAxisd(angle, axis));
    const Eigen::Quaterniond q = QuaternionExp<double>(angle * axis);
    EXPECT_NEAR(q.angularDistance(expected), 0.0, 1e-12) << "angle " << angle;
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
  }
}

TEST(So3Test, LogInvertsExp) {
  for (const double angle : {0.0, 1e-10, 1e-3, 1.0, 3.0}) {
    const Eigen::Vector3d theta = angle * Eigen::Vector3d(0.2, 0.9, -0.4).normalized();
    EXPECT_LT((QuaternionLog(QuaternionExp(theta)) - theta).norm(), 1e-12) << "angle " << angle;
  }
}

TEST(So3Test, LogOfNegatedQuaternionIsTheSameRotation) {
  const Eigen::Vector3d theta(0.4, -0.1, 0.7);
  const Eigen::Quaterniond q = QuaternionExp(theta);
  EXPECT_LT((QuaternionLog(Eigen::Quaterniond(-q.coeffs())) - theta).norm(), 1e-12);
}

TEST(So3Test, RotationAngleOfKnownRotation) {
  const Eigen::Quaterniond a(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond b(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(RotationAngle(a, b), 0.3, 1e-12);
}

}  // namespace
}  // namespace oat
