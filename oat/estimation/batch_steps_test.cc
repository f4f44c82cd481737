#include "oat/estimation/batch_steps.h"

#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/common/test_errors.h"
#include "oat/estimation/test_datasets.h"

namespace oat::estimation::batch {
namespace {

using oat::testing::ErrorOf;
using testing::MakeSyntheticDataset;
using testing::SyntheticOptions;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

sensor::Dataset Synthetic(double duration, bool noise, double imu_rate = 400.0) {
  SyntheticOptions o;
  o.duration = duration;
  o.imu_rate = imu_rate;
  o.imu_noise = o.pixel_noise = noise;
  return MakeSyntheticDataset(o);
}

std::vector<const sensor::FeatureFrame*> AllFrames(const sensor::Dataset& d) {
  std::vector<const sensor::FeatureFrame*> frames;
  for (const sensor::FeatureFrame& f : d.frames) frames.push_back(&f);
  return frames;
}

/// The rig's front end at σ = 1 px without blur-aware weighting: the pixels as measured.
FeatureModel PinholeFrontEnd(const sensor::Dataset& d) {
  return FeatureModel(d.calibration, 1.0, BlurAwareOptions{});
}

ImuState TruthAt(const sensor::Dataset& d, double t) {
  const sensor::GroundTruthSample g = InterpolateGroundTruth(d.ground_truth, t);
  return {g.p_WI, g.q_WI, g.v_W, g.b_g, g.b_a};
}

// ---- Step 0

TEST(BatchStepsTest, CheckInputsNamesEverySigmaTheResidualsDivideBy) {
  const sensor::Dataset d = Synthetic(1.0, true);
  EXPECT_NO_THROW(CheckInputs(d, {}, nullptr));
  const auto check_with_zero = [&](double sensor::Calibration::*field, bool calibrate) {
    sensor::Dataset bad = d;
    bad.calibration.*field = 0.0;
    BatchOptions options;
    options.calibrate_extrinsics = calibrate;
    CheckInputs(bad, options, nullptr);
  };
  const auto error_with = [&](double sensor::Calibration::*field, bool calibrate) {
    return ErrorOf([&] { check_with_zero(field, calibrate); });
  };
  EXPECT_TRUE(Contains(error_with(&sensor::Calibration::pixel_noise, true),
                       "camera.pixel_noise = 0: the batch estimator weighs its pixels by 1/σ"));
  EXPECT_TRUE(Contains(error_with(&sensor::Calibration::prior_std_p_IC, true),
                       "extrinsics.prior_std_p_IC = 0"));
  EXPECT_TRUE(Contains(error_with(&sensor::Calibration::prior_std_q_IC, true),
                       "extrinsics.prior_std_q_IC = 0"));
  // Held, T_IC has no prior residual: its σ is not divided by.
  EXPECT_NO_THROW(check_with_zero(&sensor::Calibration::prior_std_p_IC, false));
  // t_d's guess and σ: the rig's own bounds, which CheckInputs applies (the σ is > 0).
  sensor::Dataset no_td_sigma = d;
  no_td_sigma.calibration.timeshift_prior_std = 0.0;
  EXPECT_TRUE(Contains(ErrorOf([&] { CheckInputs(no_td_sigma, {}, nullptr); }),
                       "camera.timeshift_prior_std = 0: must be in [1e-09, 1]"));
  sensor::Dataset nan_td = d;
  nan_td.calibration.timeshift_cam_imu = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(Contains(ErrorOf([&] { CheckInputs(nan_td, {}, nullptr); }),
                       "camera.timeshift_cam_imu = nan"))
      << ErrorOf([&] { CheckInputs(nan_td, {}, nullptr); });
  sensor::Dataset bad = d;
  bad.calibration.imu_noise.accel_random_walk = 0.0;
  EXPECT_TRUE(
      Contains(ErrorOf([&] { CheckInputs(bad, {}, nullptr); }),
               "imu.accel_random_walk = 0: the batch estimator weighs its bias random walk"));
  BatchOptions msckf;
  msckf.initialisation = BatchInitialisation::kMsckf;
  EXPECT_TRUE(Contains(ErrorOf([&] { CheckInputs(d, msckf, nullptr); }), "no MSCKF estimates"));
}

// ---- Step 1

TEST(BatchStepsTest, SelectFramesKeepsThoseAtOrAfterTheInitialTime) {
  sensor::Dataset d;
  for (int k = 0; k < 10; ++k) d.frames.push_back({0.125 * k, {}});  // exact binary times
  const std::vector<const sensor::FeatureFrame*> from_mid = SelectFrames(d, 0.3);
  ASSERT_EQ(from_mid.size(), 7u);  // 0.375 … 1.125
  EXPECT_EQ(from_mid.front(), &d.frames[3]);
  EXPECT_EQ(from_mid.back(), &d.frames[9]);
  EXPECT_EQ(SelectFrames(d, 0.25).front(), &d.frames[2]);  // at t0 itself: kept
  EXPECT_EQ(SelectFrames(d, 1.0).size(), 2u);
  EXPECT_TRUE(Contains(ErrorOf([&] { SelectFrames(d, 1.1); }),
                       "at least two feature frames at or after t = 1.1 s; the dataset has 1"));
}

// ---- Step 2

TEST(BatchStepsTest, PreintegrateFramesGivesOneIntervalPerPairAndFindsTheGapInIt) {
  sensor::Dataset d = Synthetic(1.0, true);
  const double t4 = d.frames[4].t;
  std::erase_if(d.imu,
                [&](const sensor::ImuSample& s) { return s.t > t4 + 0.02 && s.t < t4 + 0.06; });
  double longest = 0.0;  // the oracle: the longest step between the remaining samples
  for (size_t i = 1; i < d.imu.size(); ++i)
    longest = std::max(longest, d.imu[i].t - d.imu[i - 1].t);
  const std::vector<const sensor::FeatureFrame*> frames = AllFrames(d);
  BatchSummary summary;
  const FrameIntervals intervals =
      PreintegrateFrames(d.imu, frames, d.calibration, PropagatorOptions{}, &summary);
  ASSERT_EQ(intervals.preintegrations.size(), frames.size() - 1);
  ASSERT_EQ(intervals.has_gap.size(), frames.size() - 1);
  for (size_t k = 0; k + 1 < frames.size(); ++k) {
    EXPECT_NEAR(intervals.preintegrations[k].dt(), frames[k + 1]->t - frames[k]->t, 1e-12) << k;
    EXPECT_EQ(intervals.has_gap[k], k == 4) << k;
  }
  EXPECT_EQ(summary.imu_gaps, 1);
  EXPECT_NEAR(summary.longest_imu_gap, longest, 1e-12);
  EXPECT_GT(longest, 0.04);
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_TRUE(Contains(summary.warnings[0], "1 IMU gap(s)"));

  sensor::Dataset twice = Synthetic(1.0, true);
  twice.frames[3].t = twice.frames[2].t;
  EXPECT_TRUE(Contains(ErrorOf([&] {
                         PreintegrateFrames(twice.imu, AllFrames(twice), twice.calibration, {},
                                            &summary);
                       }),
                       "times must increase"));
}

// ---- Step 3

TEST(BatchStepsTest, BuildTracksGroupsByLandmarkAndKeepsTheFirstOfADuplicate) {
  const Eigen::Vector2d a(10, 20), b(30, 40), c(50, 60);
  sensor::Dataset d;
  d.frames = {{0.0, {{0, 7, a}, {1, 7, b}, {0, 9, a}, {0, 7, c}}},  // 7 in C0 twice
              {0.1, {{0, 7, a}, {1, 9, b}, {1, 9, c}}},             // 9 in C1 twice
              {0.2, {{0, 5, c}}}};
  BatchSummary summary;
  const Tracks tracks = BuildTracks(AllFrames(d), PinholeFrontEnd(d), {}, &summary);
  ASSERT_EQ(tracks.size(), 3u);
  const std::vector<Observation>& t7 = tracks.at(7);
  ASSERT_EQ(t7.size(), 3u);
  EXPECT_EQ(t7[0].frame, 0);
  EXPECT_EQ(t7[0].pixel, a);  // the first of the duplicate, not c
  EXPECT_EQ(t7[1].camera, 1);
  EXPECT_EQ(t7[2].frame, 1);
  ASSERT_EQ(tracks.at(9).size(), 2u);
  EXPECT_EQ(tracks.at(9)[1].pixel, b);
  ASSERT_EQ(tracks.at(5).size(), 1u);
  EXPECT_EQ(tracks.at(5)[0].frame, 2);
  EXPECT_EQ(summary.duplicate_observations, 2);
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_TRUE(Contains(summary.warnings[0], "2 duplicate observation(s)"));

  d.frames[1].observations[0].camera = 2;
  EXPECT_TRUE(
      Contains(ErrorOf([&] { BuildTracks(AllFrames(d), PinholeFrontEnd(d), {}, &summary); }),
               "camera = 2: must be 0 or 1"));
}

// ---- Step 4

// Noise-free IMU at 2 kHz: integration from the truth stays on the truth within the
// preintegration's O(Δt²) model error.
TEST(BatchStepsTest, ImuInitialisationFromTheTruthFollowsTheTruth) {
  const sensor::Dataset d = Synthetic(3.0, false, 2000.0);
  const std::vector<const sensor::FeatureFrame*> frames = AllFrames(d);
  const InitialState initial = InitialStateFromGroundTruth(d);
  const ImuState at_first =
      FirstFrameState(d.imu, initial, frames[0]->t, d.calibration, PropagatorOptions{});
  EXPECT_EQ(at_first.p_WI, initial.imu.p_WI);  // at its own time: itself
  EXPECT_EQ(at_first.v_W, initial.imu.v_W);

  InitialState earlier = initial;
  earlier.t = frames[1]->t - 0.05;
  earlier.imu = TruthAt(d, earlier.t);
  const ImuState propagated =
      FirstFrameState(d.imu, earlier, frames[1]->t, d.calibration, PropagatorOptions{});
  EXPECT_LT((propagated.p_WI - TruthAt(d, frames[1]->t).p_WI).norm(), 1e-7);

  BatchSummary summary;
  const FrameIntervals intervals = PreintegrateFrames(d.imu, frames, d.calibration, {}, &summary);
  Parameters params(static_cast<int>(frames.size()), 0);
  InitialiseStates(at_first, intervals, frames, initial, 0.0, {}, nullptr, &params);
  double worst_p = 0.0, worst_q = 0.0, worst_v = 0.0;
  for (int k = 0; k < params.frames(); ++k) {
    const ImuState x = GetImuState(params.pose(k), params.sb(k));
    const ImuState truth = TruthAt(d, frames[static_cast<size_t>(k)]->t);
    worst_p = std::max(worst_p, (x.p_WI - truth.p_WI).norm());
    worst_q = std::max(worst_q, RotationAngle(x.q_WI, truth.q_WI));
    worst_v = std::max(worst_v, (x.v_W - truth.v_W).norm());
  }
  std::printf("IMU initialisation over 3 s at 2 kHz: worst %.2e m, %.2e rad, %.2e m/s\n", worst_p,
              worst_q, worst_v);
  // Measured: 1.0e-6 m, 2.3e-7 rad, 1.5e-6 m/s.
  EXPECT_LT(worst_p, 1e-5);
  EXPECT_LT(worst_q, 1e-6);
  EXPECT_LT(worst_v, 1e-5);
  EXPECT_EQ(PositionOf(params.extrinsic()), initial.T_IC.p);
}

TEST(BatchStepsTest, MsckfInitialisationTakesItsEstimatesWhereItHasThem) {
  const sensor::Dataset d = Synthetic(1.0, false, 2000.0);
  const std::vector<const sensor::FeatureFrame*> frames = AllFrames(d);
  const InitialState initial = InitialStateFromGroundTruth(d);
  BatchSummary summary;
  const FrameIntervals intervals = PreintegrateFrames(d.imu, frames, d.calibration, {}, &summary);
  // Estimates at frames 0 and 3 only, off the truth by 1 m so that they are recognised.
  std::vector<EstimateSample> msckf(2);
  for (const int k : {0, 3}) {
    EstimateSample& e = msckf[k == 0 ? 0 : 1];
    const ImuState truth = TruthAt(d, frames[static_cast<size_t>(k)]->t);
    e.t = frames[static_cast<size_t>(k)]->t;
    e.p_WI = truth.p_WI + Eigen::Vector3d(1, 0, 0);
    e.q_WI = truth.q_WI;
    e.v_W = truth.v_W;
    e.p_IC = Eigen::Vector3d(0.2 * (k + 1), 0.1, 0.0);
  }
  BatchOptions options;
  options.initialisation = BatchInitialisation::kMsckf;
  Parameters params(static_cast<int>(frames.size()), 0);
  InitialiseStates(initial.imu, intervals, frames, initial, 0.0, options, &msckf, &params);
  EXPECT_EQ(PositionOf(params.pose(0)), msckf[0].p_WI);
  EXPECT_EQ(PositionOf(params.pose(3)), msckf[1].p_WI);
  // Between them and after them, predicted from the last estimate: the truth + 1 m.
  for (const int k : {1, 2, 4, 5}) {
    const Eigen::Vector3d offset =
        PositionOf(params.pose(k)) - TruthAt(d, frames[static_cast<size_t>(k)]->t).p_WI;
    EXPECT_LT((offset - Eigen::Vector3d(1, 0, 0)).norm(), 1e-6) << k;
  }
  EXPECT_EQ(PositionOf(params.extrinsic()), msckf.back().p_IC);  // the last estimate's T_IC
  options.calibrate_extrinsics = false;                          // held: its initial value
  InitialiseStates(initial.imu, intervals, frames, initial, 0.0, options, &msckf, &params);
  EXPECT_EQ(PositionOf(params.extrinsic()), initial.T_IC.p);
  // t_d starts from the value given (the rig's), not the MSCKF's, estimated or not.
  for (EstimateSample& e : msckf) e.t_d = 0.02;
  options.calibrate_time_offset = true;
  InitialiseStates(initial.imu, intervals, frames, initial, 0.004, options, &msckf, &params);
  EXPECT_EQ(*params.time_offset(), 0.004);
}

// ---- Step 5

/// Frames at the truth, T_IC the true one.
void SetTruth(const sensor::Dataset& d, const std::vector<const sensor::FeatureFrame*>& frames,
              Parameters* params) {
  for (int k = 0; k < params->frames(); ++k) {
    SetImuState(TruthAt(d, frames[static_cast<size_t>(k)]->t), params->pose(k), params->sb(k));
  }
  SetPose(d.calibration.T_IC_true.p, d.calibration.T_IC_true.q, params->extrinsic());
}

TEST(BatchStepsTest, TriangulationFromTheTruePosesFindsTheTrueLandmarks) {
  sensor::Dataset d = Synthetic(2.0, false);
  const std::uint64_t lone = 999999;  // seen once: rejected (too few views)
  d.frames[5].observations.push_back({0, lone, Eigen::Vector2d(300, 200)});
  const std::vector<const sensor::FeatureFrame*> frames = AllFrames(d);
  BatchSummary summary;
  const Tracks tracks = BuildTracks(frames, PinholeFrontEnd(d), {}, &summary);
  Parameters params(static_cast<int>(frames.size()), tracks.size());
  SetTruth(d, frames, &params);
  const std::vector<Landmark> landmarks = TriangulateLandmarks(
      tracks, d.calibration, BatchOptions::InitialTriangulation(), &params, &summary);
  EXPECT_EQ(summary.landmarks, static_cast<long>(landmarks.size()));
  EXPECT_EQ(summary.landmarks + summary.landmarks_rejected, static_cast<long>(tracks.size()));
  EXPECT_GE(summary.landmarks_rejected, 1);
  EXPECT_GT(landmarks.size(), 40u);
  double worst = 0.0;
  for (const Landmark& l : landmarks) {
    ASSERT_NE(l.id, lone);
    worst = std::max(worst, (l.p_W - d.landmarks[l.id].p_W).norm());
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_TRUE(std::is_sorted(landmarks.begin(), landmarks.end(),
                             [](const Landmark& a, const Landmark& b) { return a.id < b.id; }));

  // Every track a single view: none triangulates.
  sensor::Dataset lonely;
  lonely.frames = {{0.0, {{0, 1, Eigen::Vector2d(300, 200)}}},
                   {0.1, {{0, 2, Eigen::Vector2d(310, 200)}}}};
  BatchSummary none;
  const Tracks single = BuildTracks(AllFrames(lonely), PinholeFrontEnd(lonely), {}, &none);
  Parameters two(2, single.size());
  for (int k = 0; k < 2; ++k) SetImuState(ImuState{}, two.pose(k), two.sb(k));
  SetPose(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), two.extrinsic());
  EXPECT_TRUE(
      Contains(ErrorOf([&] { TriangulateLandmarks(single, d.calibration, {}, &two, &none); }),
               "triangulated no landmark (2 rejected)"));
}

// ---- Step 6

/// Steps 1–5 on a dataset, as RunBatch runs them.
struct Assembled {
  std::vector<const sensor::FeatureFrame*> frames;
  FrameIntervals intervals;
  Tracks tracks;
  ImuState first;
  std::vector<Landmark> landmarks;
  BatchSummary summary;
};

Assembled AssembleSteps(const sensor::Dataset& d, const BatchOptions& options,
                        std::unique_ptr<Parameters>* params) {
  Assembled a;
  const InitialState initial = InitialStateFromGroundTruth(d);
  a.frames = SelectFrames(d, initial.t);
  a.intervals = PreintegrateFrames(d.imu, a.frames, d.calibration, options.propagation, &a.summary);
  a.tracks = BuildTracks(a.frames, PinholeFrontEnd(d), {}, &a.summary);
  *params = std::make_unique<Parameters>(static_cast<int>(a.frames.size()), a.tracks.size());
  a.first = FirstFrameState(d.imu, initial, a.frames[0]->t, d.calibration, options.propagation);
  InitialiseStates(a.first, a.intervals, a.frames, initial, d.calibration.TimeOffset(), options,
                   nullptr, params->get());
  a.landmarks = TriangulateLandmarks(a.tracks, d.calibration, options.triangulation, params->get(),
                                     &a.summary);
  return a;
}

TEST(BatchStepsTest, TheProblemHasTheClosedFormCountsOfBlocksAndResiduals) {
  const sensor::Dataset d = Synthetic(1.5, true);
  for (const bool calibrate : {true, false}) {
    BatchOptions options;
    options.calibrate_extrinsics = calibrate;
    std::unique_ptr<Parameters> params;
    Assembled a = AssembleSteps(d, options, &params);
    // The oracle: each landmark's observations counted straight from the dataset.
    std::map<std::uint64_t, long> seen;
    for (const sensor::FeatureFrame& f : d.frames) {
      for (const sensor::FeatureObservation& o : f.observations) ++seen[o.landmark_id];
    }
    long observations = 0;
    for (const Landmark& l : a.landmarks) observations += seen[l.id];
    const int n = static_cast<int>(a.frames.size());
    const int c = calibrate ? 1 : 0;
    const int L = static_cast<int>(a.landmarks.size());

    BatchProblem problem(options, params.get());
    ceres::Problem& p = problem.problem();
    EXPECT_EQ(p.NumParameterBlocks(), 2 * n + 1);
    EXPECT_EQ(p.NumResidualBlocks(), 0);
    EXPECT_EQ(p.IsParameterBlockConstant(params->extrinsic()), !calibrate);
    AddPriors(a.first, d.calibration.T_IC_initial, d.calibration, options, params.get(), &problem);
    EXPECT_EQ(p.NumResidualBlocks(), 2 + c);
    EXPECT_EQ(p.NumResiduals(), 6 + 9 + 6 * c);
    AddImuFactors(a.intervals, d.calibration, options.propagation, params.get(), &problem);
    EXPECT_EQ(p.NumResidualBlocks(), 2 + c + 2 * (n - 1));
    EXPECT_EQ(p.NumResiduals(), 6 + 9 + 6 * c + (9 + 6) * (n - 1));
    const long added = AddReprojections(a.tracks, a.landmarks, d.calibration,
                                        FrameGyroReadings(d.imu, a.frames), params.get(), &problem);
    EXPECT_EQ(added, observations);
    EXPECT_EQ(p.NumParameterBlocks(), 2 * n + 1 + L);
    EXPECT_EQ(p.NumResidualBlocks(), 2 + c + 2 * (n - 1) + observations);
    EXPECT_EQ(p.NumResiduals(), 6 + 9 + 6 * c + 15 * (n - 1) + 2 * observations);
    EXPECT_EQ(problem.ordering()->NumGroups(), 2);
    EXPECT_EQ(problem.ordering()->GroupSize(0), L);
    EXPECT_EQ(problem.ordering()->GroupSize(1), 2 * n + 1);
    for (int i = 0; i < L; ++i) {
      EXPECT_EQ(Eigen::Map<const Eigen::Vector3d>(params->point(static_cast<size_t>(i))),
                a.landmarks[static_cast<size_t>(i)].p_W);
    }
  }
}

TEST(BatchStepsTest, TheTimeOffsetBlockIsInTheProblemUnlessHeldAtExactlyZero) {
  // Held at 0: no t_d block, no prior, the unshifted reprojections (pose, T_IC, landmark).
  // Held at 5 ms: a constant t_d block, no prior, every reprojection time-shifted (pose, speed
  // and biases, T_IC, landmark, t_d). Estimated: a variable t_d block and its prior.
  const sensor::Dataset d = Synthetic(1.5, true);
  for (const auto& [calibrate, t_d] : {std::pair{false, 0.0}, std::pair{false, 0.005},
                                       std::pair{true, 0.0}, std::pair{true, 0.005}}) {
    sensor::Dataset shifted = d;
    shifted.calibration.timeshift_cam_imu = t_d;
    BatchOptions options;
    options.calibrate_time_offset = calibrate;
    std::unique_ptr<Parameters> params;
    Assembled a = AssembleSteps(shifted, options, &params);
    EXPECT_EQ(*params->time_offset(), t_d);
    const int n = static_cast<int>(a.frames.size());
    const bool has = calibrate || t_d != 0.0;
    BatchProblem problem(options, params.get());
    ceres::Problem& p = problem.problem();
    EXPECT_EQ(problem.has_time_offset(), has);
    EXPECT_EQ(p.NumParameterBlocks(), 2 * n + 1 + (has ? 1 : 0));
    EXPECT_EQ(p.HasParameterBlock(params->time_offset()), has);
    if (has) {
      EXPECT_EQ(p.IsParameterBlockConstant(params->time_offset()), !calibrate);
    }
    AddPriors(a.first, shifted.calibration.T_IC_initial, shifted.calibration, options, params.get(),
              &problem);
    EXPECT_EQ(p.NumResidualBlocks(), 3 + (calibrate ? 1 : 0));
    const long added =
        AddReprojections(a.tracks, a.landmarks, shifted.calibration,
                         FrameGyroReadings(shifted.imu, a.frames), params.get(), &problem);
    std::vector<ceres::ResidualBlockId> on_pose;
    p.GetResidualBlocksForParameterBlock(params->pose(1), &on_pose);
    ASSERT_FALSE(on_pose.empty());
    for (const ceres::ResidualBlockId id : on_pose) {
      std::vector<double*> blocks;
      p.GetParameterBlocksForResidualBlock(id, &blocks);
      EXPECT_EQ(blocks.size(), has ? 5u : 3u);
      if (has) {
        EXPECT_EQ(blocks[1], params->sb(1));
        EXPECT_EQ(blocks[4], params->time_offset());
      }
    }
    if (has) {
      std::vector<ceres::ResidualBlockId> on_td;
      p.GetResidualBlocksForParameterBlock(params->time_offset(), &on_td);
      EXPECT_EQ(static_cast<long>(on_td.size()), added + (calibrate ? 1 : 0));
      // The gyroscope readings are one per frame, or the reprojections refuse them.
      BatchProblem again(options, params.get());
      EXPECT_TRUE(Contains(ErrorOf([&] {
                             AddReprojections(a.tracks, a.landmarks, shifted.calibration, {},
                                              params.get(), &again);
                           }),
                           "0 gyroscope readings for the time offset's reprojections of"));
    }
  }
}

TEST(BatchStepsTest, FrameGyroReadingsAreTheGyroscopeAtEachStamp) {
  const sensor::Dataset d = Synthetic(1.0, false);
  const std::vector<const sensor::FeatureFrame*> frames = AllFrames(d);
  const std::vector<Eigen::Vector3d> gyro = FrameGyroReadings(d.imu, frames);
  ASSERT_EQ(gyro.size(), frames.size());
  for (size_t k = 0; k < frames.size(); ++k) {
    // Noise-free and zero biases: the truth's angular velocity at the stamp.
    EXPECT_LT((gyro[k] - InterpolateGroundTruth(d.ground_truth, frames[k]->t).omega_I).norm(), 1e-9)
        << k;
  }
}

// The bias random walk between frames k and k + 1 is (b_j − b_i) / (σ_walk √Δt), σ_walk the
// rig's times √gap_noise_inflation across a gap.
TEST(BatchStepsTest, TheBiasWalkIsInflatedAcrossAnImuGapOnly) {
  sensor::Dataset d = Synthetic(1.0, true);
  const double t4 = d.frames[4].t;
  std::erase_if(d.imu,
                [&](const sensor::ImuSample& s) { return s.t > t4 + 0.02 && s.t < t4 + 0.06; });
  const std::vector<const sensor::FeatureFrame*> frames = AllFrames(d);
  const PropagatorOptions propagation;
  BatchSummary summary;
  const FrameIntervals intervals =
      PreintegrateFrames(d.imu, frames, d.calibration, propagation, &summary);
  Parameters params(static_cast<int>(frames.size()), 0);
  const Eigen::Vector3d db_g(1e-3, -2e-3, 3e-3), db_a(0.01, 0.02, -0.03);
  for (int k = 0; k < params.frames(); ++k) {
    Eigen::Map<Eigen::Vector3d>{params.sb(k) + 3} = k * db_g;
    Eigen::Map<Eigen::Vector3d>{params.sb(k) + 6} = k * db_a;
  }
  BatchProblem problem(BatchOptions{}, &params);
  AddImuFactors(intervals, d.calibration, propagation, &params, &problem);
  std::vector<ceres::ResidualBlockId> blocks;
  problem.problem().GetResidualBlocks(&blocks);
  int walks = 0;
  for (const ceres::ResidualBlockId id : blocks) {
    std::vector<double*> parameters;
    problem.problem().GetParameterBlocksForResidualBlock(id, &parameters);
    if (parameters.size() != 2) continue;  // the IMU factor's four
    const int k = static_cast<int>((parameters[0] - params.sb(0)) / Parameters::kFrameSize);
    ASSERT_EQ(parameters[1], params.sb(k + 1));
    double residual[6];
    ASSERT_TRUE(problem.problem().EvaluateResidualBlock(id, false, nullptr, residual, nullptr));
    const double inflation = k == 4 ? std::sqrt(propagation.gap_noise_inflation) : 1.0;
    const double sqrt_dt =
        std::sqrt(frames[static_cast<size_t>(k + 1)]->t - frames[static_cast<size_t>(k)]->t);
    const double s_g = d.calibration.imu_noise.gyro_random_walk * inflation * sqrt_dt;
    const double s_a = d.calibration.imu_noise.accel_random_walk * inflation * sqrt_dt;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(residual[i], db_g[i] / s_g, 1e-9 * std::abs(db_g[i] / s_g)) << k;
      EXPECT_NEAR(residual[3 + i], db_a[i] / s_a, 1e-9 * std::abs(db_a[i] / s_a)) << k;
    }
    ++walks;
  }
  EXPECT_EQ(walks, params.frames() - 1);
}

// ---- Steps 7 and 8, on a tiny problem with a closed form

/// r = A x − b on x = [p_WI, q_WI.xyz, v_W, b_g, b_a, p_IC, q_IC.xyz, p_W] (24 coordinates of
/// one frame, T_IC and one landmark). At q = identity the right perturbation moves q.xyz by
/// δθ/2, so the tangent Jacobian is A D, D = diag(1₃, ½ 1₃, 1₉, 1₃, ½ 1₃, 1₃).
struct LinearCost {
  static constexpr int kRows = 30, kCols = 24;
  Eigen::Matrix<double, kRows, kCols> A;
  Eigen::Matrix<double, kRows, 1> b;

  template <typename T>
  bool operator()(const T* pose, const T* sb, const T* extrinsic, const T* point, T* r) const {
    Eigen::Matrix<T, kCols, 1> x;
    for (int i = 0; i < 6; ++i) x[i] = pose[i];
    for (int i = 0; i < 9; ++i) x[6 + i] = sb[i];
    for (int i = 0; i < 6; ++i) x[15 + i] = extrinsic[i];
    for (int i = 0; i < 3; ++i) x[21 + i] = point[i];
    Eigen::Map<Eigen::Matrix<T, kRows, 1>>{r} = A.cast<T>() * x - b.cast<T>();
    return true;
  }
};

Eigen::Matrix<double, 24, 1> TangentScale() {
  Eigen::Matrix<double, 24, 1> D = Eigen::Matrix<double, 24, 1>::Ones();
  D.segment<3>(3).setConstant(0.5);
  D.segment<3>(18).setConstant(0.5);
  return D;
}

Eigen::Matrix<double, 30, 24> RandomA(std::uint64_t seed) {
  Random rng(seed);
  Eigen::Matrix<double, 30, 24> A;
  for (int j = 0; j < A.cols(); ++j) {
    for (int i = 0; i < A.rows(); ++i) A(i, j) = rng.Gaussian();
  }
  return A;
}

/// One frame, T_IC and one landmark under LinearCost alone, the landmark eliminated first.
void AddLinearCost(const LinearCost& cost, Parameters* params, BatchProblem* problem) {
  problem->problem().AddResidualBlock(
      new ceres::AutoDiffCostFunction<LinearCost, 30, kPoseSize, kSpeedBiasSize, kPoseSize,
                                      kLandmarkSize>(new LinearCost(cost)),
      nullptr, params->pose(0), params->sb(0), params->extrinsic(), params->point(0));
  problem->ordering()->AddElementToGroup(params->point(0), 0);
}

void ResetToIdentity(Parameters* params) {
  SetImuState(ImuState{}, params->pose(0), params->sb(0));
  SetPose(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(), params->extrinsic());
  Eigen::Map<Eigen::Vector3d>{params->point(0)}.setZero();
}

TEST(BatchStepsTest, SolveFindsTheKnownMinimumOfAZeroResidualProblem) {
  // x*: small rotations, so that q.xyz of a unit quaternion; b = A x*, the minimum ½‖r‖² = 0.
  const Eigen::Quaterniond q_WI = QuaternionExp(Eigen::Vector3d(0.1, -0.2, 0.05));
  const Eigen::Quaterniond q_IC = QuaternionExp(Eigen::Vector3d(-0.05, 0.1, 0.2));
  Eigen::Matrix<double, 24, 1> x_star;
  Random rng(7);
  for (int i = 0; i < 24; ++i) x_star[i] = rng.Gaussian();
  x_star.segment<3>(3) = q_WI.vec();
  x_star.segment<3>(18) = q_IC.vec();
  LinearCost cost{RandomA(3), {}};
  cost.b = cost.A * x_star;
  Parameters params(1, 1);
  ResetToIdentity(&params);
  Eigen::Matrix<double, 24, 1> x0 = Eigen::Matrix<double, 24, 1>::Zero();  // q.xyz = 0 too
  BatchProblem problem(BatchOptions{}, &params);
  AddLinearCost(cost, &params, &problem);
  BatchSummary summary;
  // The progress hook sees iteration 0 (the initial evaluation) and the steps after it, in
  // order, with Ceres's cost (Ceres calls it for each iteration it continues past, so the
  // last step, which ends the solve, may be left out).
  BatchOptions options;
  std::vector<std::pair<int, double>> seen;
  options.progress = [&seen](int iteration, double cost) { seen.emplace_back(iteration, cost); };
  SolveProblem(options, &problem, &summary);
  ASSERT_GE(seen.size(), 2u);
  EXPECT_LE(static_cast<int>(seen.size()), summary.iterations + 1);
  for (size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i].first, static_cast<int>(i));
  EXPECT_EQ(seen.front().second, summary.initial_cost);
  EXPECT_LT(seen.back().second, seen.front().second);
  EXPECT_GE(seen.back().second, summary.final_cost);
  EXPECT_TRUE(summary.converged) << summary.Status();
  EXPECT_EQ(summary.termination, "CONVERGENCE");
  EXPECT_GE(summary.iterations, 1);
  EXPECT_NEAR(summary.initial_cost, 0.5 * (cost.A * x0 - cost.b).squaredNorm(),
              1e-12 * summary.initial_cost);
  EXPECT_LT(summary.final_cost, 1e-20);
  EXPECT_LT((PositionOf(params.pose(0)) - x_star.head<3>()).norm(), 1e-9);
  EXPECT_LT(RotationAngle(RotationOf(params.pose(0)), q_WI), 1e-9);
  EXPECT_LT(
      (Eigen::Map<const Eigen::Matrix<double, 9, 1>>(params.sb(0)) - x_star.segment<9>(6)).norm(),
      1e-9);
  EXPECT_LT(RotationAngle(RotationOf(params.extrinsic()), q_IC), 1e-9);
  EXPECT_LT((Eigen::Map<const Eigen::Vector3d>(params.point(0)) - x_star.tail<3>()).norm(), 1e-9);
  EXPECT_TRUE(summary.warnings.empty());
}

struct FailingCost {
  template <typename T>
  bool operator()(const T*, T*) const {
    return false;
  }
};

TEST(BatchStepsTest, ASolveThatCannotEvaluateIsAnError) {
  Parameters params(1, 1);
  ResetToIdentity(&params);
  BatchProblem problem(BatchOptions{}, &params);
  AddLinearCost(LinearCost{RandomA(3), Eigen::Matrix<double, 30, 1>::Zero()}, &params, &problem);
  problem.problem().AddResidualBlock(
      new ceres::AutoDiffCostFunction<FailingCost, 1, kSpeedBiasSize>(new FailingCost), nullptr,
      params.sb(0));
  BatchSummary summary;
  EXPECT_TRUE(Contains(ErrorOf([&] { SolveProblem(BatchOptions{}, &problem, &summary); }),
                       "batch estimator: the solve failed (FAILURE"));
}

/// (JᵀJ)⁻¹ of the tangent Jacobian J = A D, on the columns `keep` (the others held), placed
/// in the 21 × 21 frame layout: columns 0 … 20 of x are the frame's and T_IC's.
EstimateCovariance OracleCovariance(const Eigen::Matrix<double, 30, 24>& A,
                                    const std::vector<int>& keep) {
  const Eigen::Matrix<double, 30, 24> J = A * TangentScale().asDiagonal();
  Eigen::MatrixXd Jk(30, static_cast<int>(keep.size()));
  for (size_t j = 0; j < keep.size(); ++j) Jk.col(static_cast<int>(j)) = J.col(keep[j]);
  const Eigen::MatrixXd inverse = (Jk.transpose() * Jk).inverse();
  EstimateCovariance P = EstimateCovariance::Zero();
  for (size_t i = 0; i < keep.size(); ++i) {
    for (size_t j = 0; j < keep.size(); ++j) {
      if (keep[i] < 21 && keep[j] < 21) {
        P(keep[i], keep[j]) = inverse(static_cast<int>(i), static_cast<int>(j));
      }
    }
  }
  return P;
}

TEST(BatchStepsTest, CovariancesAreTheInverseInformationOfAKnownJacobian) {
  const Eigen::Matrix<double, 30, 24> A = RandomA(11);
  for (const bool calibrate : {true, false}) {
    BatchOptions options;
    options.calibrate_extrinsics = calibrate;
    Parameters params(1, 1);
    ResetToIdentity(&params);
    BatchProblem problem(options, &params);
    AddLinearCost(LinearCost{A, Eigen::Matrix<double, 30, 1>::Zero()}, &params, &problem);
    BatchSummary summary;
    const std::vector<EstimateCovariance> P =
        ComputeCovariances(options, &params, &problem, &summary);
    ASSERT_EQ(summary.covariance, BatchCovariance::kComputed);
    ASSERT_EQ(P.size(), 1u);
    std::vector<int> keep;  // held, T_IC's columns 15 … 20 leave the problem
    for (int j = 0; j < 24; ++j) {
      if (calibrate || j < 15 || j >= 21) keep.push_back(j);
    }
    const EstimateCovariance oracle = OracleCovariance(A, keep);
    EXPECT_LT((P[0] - oracle).norm(), 1e-9 * oracle.norm()) << calibrate;
    EXPECT_EQ(P[0], P[0].transpose());
    if (!calibrate) {
      EXPECT_EQ((P[0].block<6, 21>(15, 0).norm()), 0.0);
    }
    EXPECT_GE(summary.covariance_time, 0.0);
    EXPECT_TRUE(summary.warnings.empty());
  }
}

TEST(BatchStepsTest, ACovarianceOfKnownRankDeficiencyIsReportedAsNaN) {
  // No residual sees T_IC's rotation: J has three zero columns, rank 21 of 24.
  Eigen::Matrix<double, 30, 24> A = RandomA(11);
  A.middleCols<3>(18).setZero();
  Parameters params(1, 1);
  ResetToIdentity(&params);
  BatchProblem problem(BatchOptions{}, &params);
  AddLinearCost(LinearCost{A, Eigen::Matrix<double, 30, 1>::Zero()}, &params, &problem);
  BatchSummary summary;
  const std::vector<EstimateCovariance> P =
      ComputeCovariances(BatchOptions{}, &params, &problem, &summary);
  EXPECT_EQ(summary.covariance, BatchCovariance::kRankDeficient);
  ASSERT_EQ(P.size(), 1u);
  EXPECT_TRUE(P[0].array().isNaN().all());
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_TRUE(Contains(summary.warnings[0], "rank deficient"));
  EXPECT_TRUE(Contains(summary.warnings[0], "of 1 frames"));

  // Held, T_IC leaves the problem and the rest has full rank.
  BatchOptions held;
  held.calibrate_extrinsics = false;
  Parameters params2(1, 1);
  ResetToIdentity(&params2);
  BatchProblem problem2(held, &params2);
  AddLinearCost(LinearCost{A, Eigen::Matrix<double, 30, 1>::Zero()}, &params2, &problem2);
  BatchSummary summary2;
  ComputeCovariances(held, &params2, &problem2, &summary2);
  EXPECT_EQ(summary2.covariance, BatchCovariance::kComputed);

  BatchOptions skipped;
  skipped.covariance = false;
  BatchSummary summary3;
  const std::vector<EstimateCovariance> zero =
      ComputeCovariances(skipped, &params, &problem, &summary3);
  EXPECT_EQ(summary3.covariance, BatchCovariance::kSkipped);
  EXPECT_EQ(zero[0], EstimateCovariance::Zero());
  EXPECT_EQ(summary3.covariance_time, 0.0);
}

/// r = B [x; t_d], x LinearCost's 24 coordinates: t_d coupled with every other block.
struct TimeOffsetCoupling {
  Eigen::Matrix<double, 5, 25> B;

  template <typename T>
  bool operator()(const T* pose, const T* sb, const T* extrinsic, const T* point, const T* t_d,
                  T* r) const {
    Eigen::Matrix<T, 25, 1> x;
    for (int i = 0; i < 6; ++i) x[i] = pose[i];
    for (int i = 0; i < 9; ++i) x[6 + i] = sb[i];
    for (int i = 0; i < 6; ++i) x[15 + i] = extrinsic[i];
    for (int i = 0; i < 3; ++i) x[21 + i] = point[i];
    x[24] = t_d[0];
    Eigen::Map<Eigen::Matrix<T, 5, 1>>{r} = B.cast<T>() * x;
    return true;
  }
};

TEST(BatchStepsTest, TheTimeOffsetsCovarianceIsTheInverseInformationOfAKnownJacobian) {
  // The tangent Jacobian [A D 0; B diag(D, 1)] on [frame, T_IC, landmark, t_d]; its inverse
  // information on the columns kept, t_d's column placed at 21.
  const Eigen::Matrix<double, 30, 24> A = RandomA(11);
  Random rng(12);
  TimeOffsetCoupling coupling;
  for (int j = 0; j < 25; ++j) {
    for (int i = 0; i < 5; ++i) coupling.B(i, j) = rng.Gaussian();
  }
  Eigen::Matrix<double, 35, 25> J = Eigen::Matrix<double, 35, 25>::Zero();
  J.topLeftCorner<30, 24>() = A * TangentScale().asDiagonal();
  Eigen::Matrix<double, 25, 1> D;
  D << TangentScale(), 1.0;
  J.bottomRows<5>() = coupling.B * D.asDiagonal();
  for (const bool calibrate : {true, false}) {
    BatchOptions options;
    options.calibrate_extrinsics = calibrate;
    options.calibrate_time_offset = true;
    Parameters params(1, 1);
    ResetToIdentity(&params);
    *params.time_offset() = 0.0;
    BatchProblem problem(options, &params);
    ASSERT_TRUE(problem.has_time_offset());
    AddLinearCost(LinearCost{A, Eigen::Matrix<double, 30, 1>::Zero()}, &params, &problem);
    problem.problem().AddResidualBlock(
        new ceres::AutoDiffCostFunction<TimeOffsetCoupling, 5, kPoseSize, kSpeedBiasSize, kPoseSize,
                                        kLandmarkSize, kTimeOffsetSize>(
            new TimeOffsetCoupling(coupling)),
        nullptr, params.pose(0), params.sb(0), params.extrinsic(), params.point(0),
        params.time_offset());
    BatchSummary summary;
    const std::vector<EstimateCovariance> P =
        ComputeCovariances(options, &params, &problem, &summary);
    ASSERT_EQ(summary.covariance, BatchCovariance::kComputed);
    std::vector<int> keep;
    for (int j = 0; j < 25; ++j) {
      if (calibrate || j < 15 || j >= 21) keep.push_back(j);
    }
    Eigen::MatrixXd Jk(35, static_cast<int>(keep.size()));
    for (size_t j = 0; j < keep.size(); ++j) Jk.col(static_cast<int>(j)) = J.col(keep[j]);
    const Eigen::MatrixXd inverse = (Jk.transpose() * Jk).inverse();
    const auto place = [](int j) { return j == 24 ? kOffsetTimeOffset : j; };
    EstimateCovariance oracle = EstimateCovariance::Zero();
    for (size_t i = 0; i < keep.size(); ++i) {
      for (size_t j = 0; j < keep.size(); ++j) {
        if ((keep[i] < 21 || keep[i] == 24) && (keep[j] < 21 || keep[j] == 24)) {
          oracle(place(keep[i]), place(keep[j])) =
              inverse(static_cast<int>(i), static_cast<int>(j));
        }
      }
    }
    EXPECT_LT((P[0] - oracle).norm(), 1e-9 * oracle.norm()) << calibrate;
    EXPECT_GT(std::abs(P[0](kOffsetTimeOffset, kOffsetV)), 0.0);
    EXPECT_EQ(P[0], P[0].transpose());
    if (!calibrate) {
      EXPECT_EQ((P[0].block<6, 22>(15, 0).norm()), 0.0);
    }
  }
}

// ---- Step 9

TEST(BatchStepsTest, EstimatesAreTheParametersWithUnitQuaternions) {
  const std::vector<sensor::FeatureFrame> frame_list = {{0.5, {}}, {0.625, {}}};
  const std::vector<const sensor::FeatureFrame*> frames = {&frame_list[0], &frame_list[1]};
  Parameters params(2, 0);
  for (int k = 0; k < 2; ++k) {
    const double s = k + 1.0;
    double* pose = params.pose(k);
    Eigen::Map<Eigen::Vector3d>{pose} = Eigen::Vector3d(s, 2 * s, 3 * s);
    Eigen::Map<Eigen::Vector4d>{pose + 3} = Eigen::Vector4d(0, 0, 0, 2);  // not unit
    Eigen::Map<Eigen::Matrix<double, 9, 1>>{params.sb(k)}.setConstant(s);
  }
  Eigen::Map<Eigen::Vector3d>{params.extrinsic()} = Eigen::Vector3d(0.1, 0.2, 0.3);
  Eigen::Map<Eigen::Vector4d>{params.extrinsic() + 3} = Eigen::Vector4d(0, 0, 3, 0);
  *params.time_offset() = -0.003;
  std::vector<EstimateCovariance> covariances(2, EstimateCovariance::Identity());
  covariances[1] *= 2.0;
  const std::vector<EstimateSample> e =
      ExtractEstimates(frames, &params, covariances, BatchCovariance::kComputed);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[1].t, 0.625);
  EXPECT_EQ(e[1].p_WI, Eigen::Vector3d(2, 4, 6));
  EXPECT_EQ(e[1].q_WI.coeffs(), Eigen::Vector4d(0, 0, 0, 1));
  EXPECT_EQ(e[1].v_W, Eigen::Vector3d::Constant(2));
  EXPECT_EQ(e[1].b_a, Eigen::Vector3d::Constant(2));
  EXPECT_EQ(e[0].p_IC, Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(e[0].q_IC.coeffs(), Eigen::Vector4d(0, 0, 1, 0));
  EXPECT_EQ(e[0].t_d, -0.003);
  EXPECT_EQ(e[1].t_d, -0.003);
  EXPECT_EQ(e[1].covariance, covariances[1]);

  std::vector<EstimateCovariance> unknown(
      2, EstimateCovariance::Constant(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_TRUE(Contains(
      ErrorOf([&] { ExtractEstimates(frames, &params, unknown, BatchCovariance::kComputed); }),
      "non-finite estimate at t = 0.5 s"));
  EXPECT_NO_THROW(ExtractEstimates(frames, &params, unknown, BatchCovariance::kRankDeficient));
  *params.time_offset() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(Contains(
      ErrorOf([&] { ExtractEstimates(frames, &params, covariances, BatchCovariance::kComputed); }),
      "non-finite estimate at t = 0.5 s"));
  *params.time_offset() = 0.0;
  params.sb(1)[0] = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(Contains(
      ErrorOf([&] { ExtractEstimates(frames, &params, covariances, BatchCovariance::kComputed); }),
      "non-finite estimate at t = 0.625 s"));
}

}  // namespace
}  // namespace oat::estimation::batch
