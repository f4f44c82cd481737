#include "oat/estimation/updater.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/estimation/test_datasets.h"
#include "oat/estimation/test_manifold.h"

namespace oat::estimation {
namespace {

using testing::kStep;

// Every dense product in this file goes through these two, so that one general matrix
// product is compiled, not one per expression (compile time).
Eigen::MatrixXd Mul(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return a * b; }
Eigen::MatrixXd T(const Eigen::MatrixXd& a) { return a.transpose(); }

TEST(UpdaterTest, ReprojectionJacobiansMatchCentralDifferencesForBothCameras) {
  const sensor::PinholeCamera camera;
  const double baseline = 0.11;
  Random rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Vector3d p_WI = rng.Gaussian<3>();
    const Eigen::Quaterniond q_WI = QuaternionExp<double>(Eigen::Vector3d(rng.Gaussian<3>()));
    sensor::RigidTransform T_IC = testing::TrueExtrinsics();
    T_IC.p += 0.05 * rng.Gaussian<3>();
    T_IC.q = T_IC.q * QuaternionExp<double>(Eigen::Vector3d(0.05 * rng.Gaussian<3>()));
    // A point ~6 m in front of the left camera.
    const Eigen::Vector3d p_C(rng.Uniform(-2, 2), rng.Uniform(-1.5, 1.5), rng.Uniform(5, 7));
    const Eigen::Vector3d p_W = p_WI + q_WI * (T_IC.p + T_IC.q * p_C);
    for (int cam = 0; cam < 2; ++cam) {
      const auto project = [&](const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                               const Eigen::Vector3d& pic, const Eigen::Quaterniond& qic,
                               const Eigen::Vector3d& point) {
        Eigen::Vector2d pixel;
        EXPECT_TRUE(ProjectPoint(camera, baseline, cam, p, q.toRotationMatrix(), pic,
                                 qic.toRotationMatrix(), point, &pixel));
        return pixel;
      };
      Eigen::Vector2d pixel;
      ReprojectionJacobians J;
      ASSERT_TRUE(ProjectPoint(camera, baseline, cam, p_WI, q_WI.toRotationMatrix(), T_IC.p,
                               T_IC.q.toRotationMatrix(), p_W, &pixel, &J));
      Eigen::Matrix<double, 2, 6> clone, extrinsic;
      Eigen::Matrix<double, 2, 3> point;
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d e = kStep * Eigen::Vector3d::Unit(i);
        const auto rot = [&](const Eigen::Quaterniond& q, double s) {
          return q * QuaternionExp<double>(Eigen::Vector3d(s * e));
        };
        clone.col(i) = (project(p_WI + e, q_WI, T_IC.p, T_IC.q, p_W) -
                        project(p_WI - e, q_WI, T_IC.p, T_IC.q, p_W)) /
                       (2 * kStep);
        clone.col(3 + i) = (project(p_WI, rot(q_WI, 1), T_IC.p, T_IC.q, p_W) -
                            project(p_WI, rot(q_WI, -1), T_IC.p, T_IC.q, p_W)) /
                           (2 * kStep);
        extrinsic.col(i) = (project(p_WI, q_WI, T_IC.p + e, T_IC.q, p_W) -
                            project(p_WI, q_WI, T_IC.p - e, T_IC.q, p_W)) /
                           (2 * kStep);
        extrinsic.col(3 + i) = (project(p_WI, q_WI, T_IC.p, rot(T_IC.q, 1), p_W) -
                                project(p_WI, q_WI, T_IC.p, rot(T_IC.q, -1), p_W)) /
                               (2 * kStep);
        point.col(i) = (project(p_WI, q_WI, T_IC.p, T_IC.q, p_W + e) -
                        project(p_WI, q_WI, T_IC.p, T_IC.q, p_W - e)) /
                       (2 * kStep);
      }
      // Entries are up to ~500 px per m or rad; central differences are good to ~1e-8.
      EXPECT_LT((J.clone - clone).cwiseAbs().maxCoeff(), 1e-6) << "camera " << cam;
      EXPECT_LT((J.extrinsic - extrinsic).cwiseAbs().maxCoeff(), 1e-6) << "camera " << cam;
      EXPECT_LT((J.point - point).cwiseAbs().maxCoeff(), 1e-6) << "camera " << cam;
    }
  }
  // The right camera sees the point shifted by the baseline: u₁ = u₀ − fx b / z.
  Eigen::Vector2d u0, u1;
  const Eigen::Vector3d p_W =
      testing::TrueExtrinsics().p + testing::TrueExtrinsics().q * Eigen::Vector3d(0.3, 0.2, 6.0);
  const Eigen::Matrix3d R_IC = testing::TrueExtrinsics().q.toRotationMatrix();
  ASSERT_TRUE(ProjectPoint(camera, baseline, 0, Eigen::Vector3d::Zero(),
                           Eigen::Matrix3d::Identity(), testing::TrueExtrinsics().p, R_IC, p_W,
                           &u0));
  ASSERT_TRUE(ProjectPoint(camera, baseline, 1, Eigen::Vector3d::Zero(),
                           Eigen::Matrix3d::Identity(), testing::TrueExtrinsics().p, R_IC, p_W,
                           &u1));
  EXPECT_NEAR(u0.x() - u1.x(), camera.fx * baseline / 6.0, 1e-9);
  EXPECT_NEAR(u0.y(), u1.y(), 1e-9);
}

TEST(UpdaterTest, ReprojectionJacobiansAnnihilateGlobalTranslationAndYaw) {
  // Moving the clone and the point together by a global translation or a rotation about
  // z_W leaves every pixel unchanged, at any linearisation point — the property FEJ keeps
  // across clones linearised at different times.
  const sensor::PinholeCamera camera;
  Random rng(29);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Vector3d p_WI = rng.Gaussian<3>();
    const Eigen::Matrix3d R_WI =
        QuaternionExp<double>(Eigen::Vector3d(rng.Gaussian<3>())).toRotationMatrix();
    const sensor::RigidTransform T_IC = testing::TrueExtrinsics();
    const Eigen::Vector3d p_W =
        p_WI + R_WI * (T_IC.p + T_IC.q * Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1),
                                                         rng.Uniform(5, 7)));
    for (int cam = 0; cam < 2; ++cam) {
      Eigen::Vector2d pixel;
      ReprojectionJacobians J;
      ASSERT_TRUE(ProjectPoint(camera, 0.11, cam, p_WI, R_WI, T_IC.p, T_IC.q.toRotationMatrix(),
                               p_W, &pixel, &J));
      EXPECT_LT((J.clone.leftCols<3>() + J.point).norm(), 1e-9);
      const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
      Eigen::Matrix<double, 6, 1> n_clone;
      n_clone << z.cross(p_WI), R_WI.transpose() * z;
      EXPECT_LT((J.clone * n_clone + J.point * z.cross(p_W)).norm(), 1e-9);
    }
  }
}

TEST(UpdaterTest, NullspaceProjectionRemovesExactlyTheFeatureDirections) {
  Random rng(13);
  const int rows = 14, cols = 9;
  Eigen::MatrixXd H_f(rows, 3), H_x(rows, cols);
  Eigen::VectorXd r(rows);
  for (int i = 0; i < rows; ++i) {
    H_f.row(i) = rng.Gaussian<3>().transpose();
    for (int j = 0; j < cols; ++j) H_x(i, j) = rng.Gaussian();
    r[i] = rng.Gaussian();
  }
  // Independent oracle: the projector I − Q₁Q₁ᵀ onto the complement of range(H_f), with
  // Q₁ from Gram–Schmidt.
  Eigen::MatrixXd Q1 = H_f;
  for (int k = 0; k < 3; ++k) {
    for (int j = 0; j < k; ++j) Q1.col(k) -= Q1.col(j).dot(Q1.col(k)) * Q1.col(j);
    Q1.col(k).normalize();
  }
  const Eigen::MatrixXd projector = Eigen::MatrixXd::Identity(rows, rows) - Mul(Q1, T(Q1));
  const Eigen::MatrixXd HtH = Mul(T(H_x), Mul(projector, H_x));
  const Eigen::MatrixXd Htr = Mul(T(H_x), Mul(projector, r));
  const double rtr = Mul(T(r), Mul(projector, r))(0, 0);
  Eigen::MatrixXd Hf = H_f, Hx = H_x;
  Eigen::VectorXd rr = r;
  NullspaceProject(Hf, Hx, rr);
  EXPECT_LT(Hf.bottomRows(rows - 3).cwiseAbs().maxCoeff(), 1e-14);
  const Eigen::MatrixXd Ho = Hx.bottomRows(rows - 3);
  const Eigen::VectorXd ro = rr.tail(rows - 3);
  EXPECT_LT((Mul(T(Ho), Ho) - HtH).norm(), 1e-12 * HtH.norm());
  EXPECT_LT((Mul(T(Ho), ro) - Htr).norm(), 1e-12 * Htr.norm());
  EXPECT_NEAR(ro.squaredNorm(), rtr, 1e-12 * rtr);
}

TEST(UpdaterTest, WhitenedEkfUpdateMatchesTheTextbookKalmanUpdate) {
  Random rng(17);
  InitialState init;
  State state(init, {}, 0.05, 0.02, true);
  state.AugmentClone(0);
  state.AugmentClone(1);
  const int n = state.dim();  // 33
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = rng.Gaussian();
  state.P = 1e-3 * Mul(A, T(A)) + 1e-4 * Eigen::MatrixXd::Identity(n, n);
  const int na = n - kImuDim;
  Eigen::MatrixXd H(5, na);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < na; ++j) H(i, j) = 10 * rng.Gaussian();
  Eigen::VectorXd r(5);
  for (int i = 0; i < 5; ++i) r[i] = rng.Gaussian();
  Eigen::MatrixXd H_full = Eigen::MatrixXd::Zero(5, n);
  H_full.rightCols(na) = H;
  const Eigen::MatrixXd HP = Mul(H_full, state.P);
  const Eigen::MatrixXd S = Mul(HP, T(H_full)) + Eigen::MatrixXd::Identity(5, 5);
  const Eigen::MatrixXd K = T(S.llt().solve(HP));  // P Hᵀ S⁻¹
  const Eigen::MatrixXd P_expected = state.P - Mul(K, HP);
  const Eigen::VectorXd dx = Mul(K, r);
  State updated = state;
  ASSERT_TRUE(WhitenedEkfUpdate(H, r, kImuDim, &updated));
  EXPECT_LT((updated.P - P_expected).norm(), 1e-10 * state.P.norm());
  EXPECT_LT((updated.imu.p_WI - dx.head<3>()).norm(), 1e-12);
  EXPECT_LT((updated.T_IC.p - dx.segment<3>(kImuDim)).norm(), 1e-12);
  EXPECT_LT((updated.clones[1].p_WI - dx.segment<3>(n - 6)).norm(), 1e-12);
  EXPECT_LT(
      RotationAngle(updated.clones[1].q_WI, QuaternionExp<double>(Eigen::Vector3d(dx.tail<3>()))),
      1e-12);
  // A non-finite measurement is refused and leaves the state as it was.
  Eigen::VectorXd bad = r;
  bad[2] = NAN;
  State untouched = state;
  EXPECT_FALSE(WhitenedEkfUpdate(H, bad, kImuDim, &untouched));
  EXPECT_EQ(untouched.P, state.P);
  EXPECT_EQ(untouched.imu.p_WI, state.imu.p_WI);
}

/// A state with six clones at the true poses of a synthetic dataset's first frames, a
/// generic well-conditioned covariance, and the tracks of the landmarks seen in all six.
struct UpdateFixture {
  explicit UpdateFixture(const testing::SyntheticOptions& options)
      : dataset(testing::MakeSyntheticDataset(options)),
        state(InitialStateFromGroundTruth(dataset), {}, 0.05, 0.02, true) {
    state.T_IC = dataset.calibration.T_IC_true;
    std::map<std::uint64_t, FeatureTrack> by_id;
    for (int k = 0; k < 6; ++k) {
      const sensor::GroundTruthSample g =
          InterpolateGroundTruth(dataset.ground_truth, dataset.frames[k].t);
      state.imu.p_WI = g.p_WI;
      state.imu.q_WI = g.q_WI;
      state.imu_fej = state.imu;
      state.AugmentClone(k);
      for (const sensor::FeatureObservation& o : dataset.frames[k].observations) {
        by_id[o.landmark_id].id = o.landmark_id;
        by_id[o.landmark_id].observations.push_back(
            {static_cast<std::uint64_t>(k), o.camera, o.pixel});
      }
    }
    Random rng(19);
    const int n = state.dim();
    Eigen::MatrixXd A(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) A(i, j) = rng.Gaussian();
    state.P = 1e-6 * Mul(A, T(A)) / n + 1e-6 * Eigen::MatrixXd::Identity(n, n);
    for (auto& [id, track] : by_id) {
      if (track.observations.size() == 12) tracks.push_back(track);
    }
  }
  std::vector<const FeatureTrack*> Pointers() const {
    std::vector<const FeatureTrack*> p;
    for (const FeatureTrack& t : tracks) p.push_back(&t);
    return p;
  }
  sensor::Dataset dataset;
  State state;
  std::vector<FeatureTrack> tracks;
};

TEST(UpdaterTest, NormalEquationAndGivensQrCompressionsGiveTheSameUpdate) {
  // Two independent routes to the compressed system: J accumulated by the orthogonality
  // identity from the unprojected H_x, and the R factor of the projected rows by Givens.
  testing::SyntheticOptions options;
  options.landmarks_per_frame = 60;
  const UpdateFixture f(options);
  ASSERT_GT(f.tracks.size(), 20u);  // 20 features · 21 rows > 51 state columns
  UpdaterOptions qr;
  qr.compression = UpdateCompression::kGivensQr;
  State a = f.state, b = f.state;
  const UpdateStats sa =
      MsckfUpdater(f.dataset.calibration, {}, true, 1.0).Update(f.Pointers(), &a);
  const UpdateStats sb =
      MsckfUpdater(f.dataset.calibration, qr, true, 1.0).Update(f.Pointers(), &b);
  ASSERT_TRUE(sa.applied);
  ASSERT_TRUE(sb.applied);
  EXPECT_EQ(sa.features_used, sb.features_used);
  EXPECT_GT(sa.rows, a.dim() - kImuDim);  // more rows than columns: compression matters
  EXPECT_LT((a.P - b.P).norm(), 1e-8 * a.P.norm());
  // The corrections are ~1 mm; they agree to 1e-6 of that.
  EXPECT_LT((a.T_IC.p - b.T_IC.p).norm(), 1e-9);
  for (int i = 0; i < a.num_clones(); ++i) {
    EXPECT_LT((a.clones[i].p_WI - b.clones[i].p_WI).norm(), 1e-9);
    EXPECT_LT(RotationAngle(a.clones[i].q_WI, b.clones[i].q_WI), 1e-9);
  }
  // The update reduced the extrinsic uncertainty.
  EXPECT_LT(a.P.block(kImuDim, kImuDim, 6, 6).trace(),
            f.state.P.block(kImuDim, kImuDim, 6, 6).trace());
}

TEST(UpdaterTest, GivensQrAppendAccumulatesTheNormalEquations) {
  Random rng(31);
  const int n = 7;
  Eigen::MatrixXd R_t = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd r_t = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd HtH = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd Htr = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < 12; ++k) {
    Eigen::VectorXd row(n);
    for (int j = 0; j < n; ++j) row[j] = j < k % 3 ? 0.0 : rng.Gaussian();
    const double residual = rng.Gaussian();
    HtH += Mul(row, T(row));
    Htr += residual * row;
    GivensQrAppend(row, residual, &R_t, &r_t);
  }
  const Eigen::MatrixXd R = R_t.triangularView<Eigen::Lower>().transpose();
  EXPECT_LT((Mul(T(R), R) - HtH).norm(), 1e-12 * HtH.norm());
  EXPECT_LT((Mul(T(R), r_t) - Htr).norm(), 1e-12 * Htr.norm());
}

TEST(UpdaterTest, ChiSquaredGateRejectsAnOutlierTrack) {
  testing::SyntheticOptions options;
  options.landmarks_per_frame = 20;
  UpdateFixture f(options);
  ASSERT_GE(f.tracks.size(), 5u);
  MsckfUpdater updater(f.dataset.calibration, {}, true, 1.0);
  State clean = f.state;
  const UpdateStats good = updater.Update(f.Pointers(), &clean);
  // With 1 px noise a few good tracks may fail a 95 % gate, not many.
  EXPECT_LE(good.rejected_chi2, 2);
  // 7 px off in one view: small enough to triangulate (RMS < 4 px), not to pass the gate.
  f.tracks[0].observations[5].pixel += Eigen::Vector2d(6.0, -4.0);
  State dirty = f.state;
  const UpdateStats bad = updater.Update(f.Pointers(), &dirty);
  EXPECT_EQ(bad.rejected_chi2, good.rejected_chi2 + 1);
  EXPECT_EQ(bad.features_used, good.features_used - 1);
  EXPECT_EQ(bad.rejected_triangulation, good.rejected_triangulation);
}

TEST(UpdaterTest, ShortTracksAreNotUsed) {
  testing::SyntheticOptions options;
  options.landmarks_per_frame = 10;
  UpdateFixture f(options);
  FeatureTrack one_clone = f.tracks.front();
  one_clone.observations.resize(2);  // both cameras of clone 0 only
  MsckfUpdater updater(f.dataset.calibration, {}, true, 1.0);
  State s = f.state;
  const UpdateStats stats = updater.Update({&one_clone}, &s);
  EXPECT_EQ(stats.rejected_too_short, 1);
  EXPECT_FALSE(stats.applied);
  EXPECT_EQ(s.P, f.state.P);
}

}  // namespace
}  // namespace oat::estimation
