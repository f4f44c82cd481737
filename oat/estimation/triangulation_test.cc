#include "oat/estimation/triangulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "oat/common/random.h"
#include "oat/common/so3.h"

namespace oat::estimation {
namespace {

/// A camera at `centre` looking at `target` (optical axis z_C towards it), rolled by `roll`.
TriangulationView LookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target,
                         double roll) {
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  TriangulationView v;
  v.R_WC.col(0) = x;
  v.R_WC.col(1) = y;
  v.R_WC.col(2) = z;
  v.R_WC = v.R_WC * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  v.p_WC = centre;
  return v;
}

/// A stereo rig (baseline 0.11 m) at `n_clones` poses along an arc of `arc` rad around the
/// point at distance `range`, each camera aimed near (not at) the point; noisy pixels.
std::vector<TriangulationView> RigViews(const sensor::PinholeCamera& camera,
                                        const Eigen::Vector3d& p_W, double range, double arc,
                                        int n_clones, double pixel_sigma, Random* rng) {
  std::vector<TriangulationView> views;
  for (int i = 0; i < n_clones; ++i) {
    const double angle = arc * (static_cast<double>(i) / (n_clones - 1) - 0.5);
    const Eigen::Vector3d centre =
        p_W - range * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.05 * rng->Gaussian());
    const Eigen::Vector3d aim = p_W + 0.8 * rng->Gaussian<3>();
    const TriangulationView left = LookAt(centre, aim, 0.1 * rng->Gaussian());
    for (int c = 0; c < 2; ++c) {
      TriangulationView v = left;
      v.p_WC += c * 0.11 * v.R_WC.col(0);
      v.pixel =
          camera.Project(v.R_WC.transpose() * (p_W - v.p_WC)) + pixel_sigma * rng->Gaussian<2>();
      views.push_back(v);
    }
  }
  return views;
}

TEST(TriangulationTest, SymmetricEigenvaluesMatchAKnownSpectrum) {
  Random rng(2);
  for (const Eigen::Vector3d& spectrum :
       {Eigen::Vector3d(1.0, 4.0, 9.0), Eigen::Vector3d(2.0, 2.0, 5.0),
        Eigen::Vector3d(1e-6, 3.0, 3.0), Eigen::Vector3d(7.0, 7.0, 7.0)}) {
    const Eigen::Matrix3d R =
        QuaternionExp<double>(Eigen::Vector3d(rng.Gaussian<3>())).toRotationMatrix();
    const Eigen::Matrix3d A = R * spectrum.asDiagonal() * R.transpose();
    EXPECT_LT((SymmetricEigenvalues(A) - spectrum).norm(), 1e-9 * spectrum.norm()) << spectrum;
  }
}

TEST(TriangulationTest, RecoversAKnownPointExactlyFromNoiseFreeViews) {
  const sensor::PinholeCamera camera;
  Random rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d p_W = 3.0 * rng.Gaussian<3>();
    const double range = rng.Uniform(5.0, 7.0);
    // A short, mostly sideways motion: 11 clones over ~1 m.
    const std::vector<TriangulationView> views =
        RigViews(camera, p_W, range, 1.0 / range, 11, 0.0, &rng);
    const TriangulationResult linear = TriangulateLinear(camera, views, {});
    const TriangulationResult result = Triangulate(camera, views, {});
    ASSERT_TRUE(linear.ok());
    ASSERT_TRUE(result.ok());
    EXPECT_LT((linear.p_W - p_W).norm(), 1e-9);
    EXPECT_LT((result.p_W - p_W).norm(), 1e-9);
    EXPECT_LT(result.rms_reprojection_error, 1e-6);
  }
}

TEST(TriangulationTest, RecoversAPointToSubCentimetreFromOnePixelNoise) {
  // 11 clones × 2 cameras on a 90° arc around the point at 5–7 m, σ = 1 px. One view
  // places the point laterally to z σ / f ≈ 1.3 cm; 22 views from directions spread over
  // 90° bring that to ~4 mm per axis, ~7 mm in norm (measured RMS 7.3 mm, worst 19 mm).
  const sensor::PinholeCamera camera;
  Random rng(5);
  const int trials = 200;
  double sum_sq = 0.0, worst = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::Vector3d p_W = 3.0 * rng.Gaussian<3>();
    const std::vector<TriangulationView> views =
        RigViews(camera, p_W, rng.Uniform(5.0, 7.0), std::numbers::pi / 2, 11, 1.0, &rng);
    const TriangulationResult result = Triangulate(camera, views, {});
    ASSERT_TRUE(result.ok()) << "trial " << trial;
    const double error = (result.p_W - p_W).norm();
    sum_sq += error * error;
    worst = std::max(worst, error);
    EXPECT_LT(result.rms_reprojection_error, 2.0);
  }
  const double rms = std::sqrt(sum_sq / trials);
  std::printf("triangulation, 1 px: RMS 3D error %.2f mm, worst %.2f mm over %d points\n",
              1e3 * rms, 1e3 * worst, trials);
  EXPECT_LT(rms, 0.01) << "RMS 3D error " << rms << " m";
  EXPECT_LT(worst, 0.03) << "worst 3D error " << worst << " m";
  // The refinement must beat the linear solution on average.
  Random rng2(5);
  double sum_sq_linear = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::Vector3d p_W = 3.0 * rng2.Gaussian<3>();
    const std::vector<TriangulationView> views =
        RigViews(camera, p_W, rng2.Uniform(5.0, 7.0), std::numbers::pi / 2, 11, 1.0, &rng2);
    sum_sq_linear += (TriangulateLinear(camera, views, {}).p_W - p_W).squaredNorm();
  }
  EXPECT_LT(sum_sq, sum_sq_linear);
}

TEST(TriangulationTest, RejectsViewsWithoutParallax) {
  const sensor::PinholeCamera camera;
  Random rng(7);
  const Eigen::Vector3d p_W(0, 0, 6);
  std::vector<TriangulationView> views;
  for (int i = 0; i < 5; ++i) {
    TriangulationView v = LookAt(Eigen::Vector3d::Zero(), p_W + 0.5 * rng.Gaussian<3>(), 0.0);
    v.pixel = camera.Project(v.R_WC.transpose() * p_W);
    views.push_back(v);
  }
  EXPECT_EQ(Triangulate(camera, views, {}).status, TriangulationStatus::kNoParallax);
  EXPECT_EQ(Triangulate(camera, {views.front()}, {}).status, TriangulationStatus::kTooFewViews);
}

TEST(TriangulationTest, RejectsAPointBehindTheCameras) {
  // Rays that meet only behind the cameras: camera i at x = 0.5 i sees direction
  // (0.5 i / 6, 0, 1), and those lines intersect at depth −6.
  const sensor::PinholeCamera camera;
  std::vector<TriangulationView> views;
  const Eigen::Vector3d behind(0.0, 0.0, -6.0);
  for (int i = 0; i < 4; ++i) {
    TriangulationView v;
    v.p_WC = Eigen::Vector3d(0.5 * i, 0.0, 0.0);
    const Eigen::Vector3d p_C = behind - v.p_WC;
    v.pixel = camera.Project(-p_C);
    views.push_back(v);
  }
  EXPECT_FALSE(Triangulate(camera, views, {}).ok());
}

}  // namespace
}  // namespace oat::estimation
