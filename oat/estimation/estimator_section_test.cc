#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/estimation/estimator.h"

namespace oat {
namespace {

// The section's reader and writer: its field list's (oat/common/yaml_archive.h).
using estimation::ReadEstimatorOptions;
YAML::Node ToYaml(const estimation::EstimatorOptions& options, sensor::SensorMode mode) {
  return estimation::EstimatorSection(options, mode);
}

using ::testing::HasSubstr;

/// Options with every field away from its default, as `oat estimate` could be given them.
estimation::EstimatorOptions EveryFieldChanged(sensor::SensorMode mode) {
  estimation::EstimatorOptions o;
  estimation::MsckfOptions& m = o.msckf;
  m.calibrate_extrinsics = false;
  m.max_clones = 7;
  m.first_estimates_jacobians = false;
  m.pixel_noise_scale = 1.5;
  m.prior.position = 2e-3;
  m.prior.orientation = 3e-3;
  m.prior.velocity = 4e-3;
  m.prior.gyro_bias = 5e-3;
  m.prior.accel_bias = 6e-2;
  m.propagation.max_imu_gap_periods = 7.5;
  m.propagation.gap_policy = estimation::ImuGapPolicy::kError;
  m.propagation.gap_noise_inflation = 3.0;
  m.propagation.noise_scale = 1.25;
  m.update.chi2_confidence = 0.99;
  m.update.chi2_multiplier = 2.0;
  m.update.min_track_clones = 3;
  m.update.compression = estimation::UpdateCompression::kGivensQr;
  m.update.triangulation.max_iterations = 7;
  m.update.triangulation.max_condition = 2e4;
  m.update.triangulation.min_depth = 0.2;
  m.update.triangulation.max_depth = 50.0;
  m.update.triangulation.max_rms_reprojection_error = 3.0;
  // One run uses one filter: the shared fields are given once (the run's filter's).
  o.pose_ekf.calibrate_extrinsics = m.calibrate_extrinsics;
  o.pose_ekf.prior = m.prior;
  o.pose_ekf.propagation = m.propagation;
  o.pose_ekf.chi2_gate = false;  // the default is on
  o.pose_ekf.chi2_confidence = 0.9;
  o.pose_ekf.noise_scale = 2.5;
  if (mode == sensor::SensorMode::kPose) o.msckf.propagation.noise_scale = 0.5;  // unused
  return o;
}

TEST(EstimationConfigTest, EveryFieldOfEitherFilterRoundTrips) {
  for (const sensor::SensorMode mode : {sensor::SensorMode::kStereo, sensor::SensorMode::kPose}) {
    const estimation::EstimatorOptions o = EveryFieldChanged(mode);
    const std::string text = yaml::Emit(ToYaml(o, mode));
    const estimation::EstimatorOptions back =
        ReadEstimatorOptions(yaml::Parse(text, "t"), "estimator");
    EXPECT_EQ(yaml::Emit(ToYaml(back, mode)), text);
    const estimation::PoseEkfOptions& p = back.pose_ekf;
    EXPECT_FALSE(p.calibrate_extrinsics);
    EXPECT_EQ(p.prior.position, 2e-3);
    EXPECT_EQ(p.prior.accel_bias, 6e-2);
    EXPECT_EQ(p.propagation.gap_policy, estimation::ImuGapPolicy::kError);
    EXPECT_EQ(p.propagation.noise_scale, 1.25);  // the pose EKF's own, not the MSCKF's 0.5
    EXPECT_FALSE(p.chi2_gate);
    EXPECT_EQ(p.chi2_confidence, 0.9);
    EXPECT_EQ(p.noise_scale, 2.5);
    if (mode == sensor::SensorMode::kPose) continue;
    const estimation::MsckfOptions& m = back.msckf;
    EXPECT_FALSE(m.calibrate_extrinsics);
    EXPECT_EQ(m.max_clones, 7);
    EXPECT_FALSE(m.first_estimates_jacobians);
    EXPECT_EQ(m.pixel_noise_scale, 1.5);
    EXPECT_EQ(m.prior.orientation, 3e-3);
    EXPECT_EQ(m.prior.velocity, 4e-3);
    EXPECT_EQ(m.prior.gyro_bias, 5e-3);
    EXPECT_EQ(m.propagation.max_imu_gap_periods, 7.5);
    EXPECT_EQ(m.propagation.gap_noise_inflation, 3.0);
    EXPECT_EQ(m.update.chi2_confidence, 0.99);
    EXPECT_EQ(m.update.chi2_multiplier, 2.0);
    EXPECT_EQ(m.update.min_track_clones, 3);
    EXPECT_EQ(m.update.compression, estimation::UpdateCompression::kGivensQr);
    EXPECT_EQ(m.update.triangulation.max_iterations, 7);
    EXPECT_EQ(m.update.triangulation.max_condition, 2e4);
    EXPECT_EQ(m.update.triangulation.min_depth, 0.2);
    EXPECT_EQ(m.update.triangulation.max_depth, 50.0);
    EXPECT_EQ(m.update.triangulation.max_rms_reprojection_error, 3.0);
  }
}

TEST(EstimationConfigTest, ThePoseEkfTakesTheSharedFieldsFromTheEstimatorSection) {
  const estimation::EstimatorOptions o =
      ReadEstimatorOptions(yaml::Parse("{calibrate_extrinsics: false, prior: {velocity: 0.01}, "
                                       "propagation: {noise_scale: 2}, pose_ekf: {noise_scale: 3}}",
                                       "t"),
                           "estimator");
  EXPECT_FALSE(o.pose_ekf.calibrate_extrinsics);
  EXPECT_EQ(o.pose_ekf.prior.velocity, 0.01);
  EXPECT_EQ(o.pose_ekf.propagation.noise_scale, 2.0);
  EXPECT_EQ(o.pose_ekf.noise_scale, 3.0);
  EXPECT_TRUE(o.pose_ekf.chi2_gate);  // the default since issue 28
  // Without a pose_ekf section its own fields keep their defaults.
  const estimation::EstimatorOptions d =
      ReadEstimatorOptions(yaml::Parse("max_clones: 5", "t"), "estimator");
  EXPECT_EQ(d.msckf.max_clones, 5);
  EXPECT_EQ(d.pose_ekf.noise_scale, estimation::PoseEkfOptions().noise_scale);
  EXPECT_EQ(d.pose_ekf.chi2_confidence, estimation::PoseEkfOptions().chi2_confidence);
}

TEST(EstimationConfigTest, EveryBatchFieldRoundTripsAndTheSharedOnesComeFromTheSection) {
  estimation::EstimatorOptions o;
  o.estimator = estimation::EstimatorKind::kBatch;
  estimation::BatchOptions& b = o.batch;
  b.calibrate_extrinsics = false;
  b.initialisation = estimation::BatchInitialisation::kMsckf;
  b.pixel_noise_scale = 1.5;
  b.blur_aware = estimation::BlurAwareOptions{};
  b.blur_aware->enabled = true;
  b.blur_aware->max_blur = 25.0;
  b.robust_loss = estimation::RobustLoss::kCauchy;
  b.loss_scale = 2.5;
  b.linear_solver = estimation::BatchLinearSolver::kDenseSchur;
  b.max_iterations = 17;
  b.function_tolerance = 1e-9;
  b.gradient_tolerance = 1e-11;
  b.parameter_tolerance = 1e-10;
  b.threads = 2;
  b.covariance = false;
  b.prior.velocity = 4e-3;
  b.propagation.noise_scale = 1.25;
  b.triangulation.max_condition = 3e5;
  const std::string text = yaml::Emit(ToYaml(o, sensor::SensorMode::kStereo));
  estimation::EstimatorOptions back = ReadEstimatorOptions(yaml::Parse(text, "t"), "estimator");
  back.estimator = estimation::EstimatorKind::kBatch;  // the caller's choice (--estimator)
  EXPECT_EQ(yaml::Emit(ToYaml(back, sensor::SensorMode::kStereo)), text);
  EXPECT_FALSE(back.batch.calibrate_extrinsics);
  EXPECT_EQ(back.batch.initialisation, estimation::BatchInitialisation::kMsckf);
  EXPECT_EQ(back.batch.pixel_noise_scale, 1.5);
  ASSERT_TRUE(back.batch.blur_aware && back.msckf.blur_aware);
  EXPECT_TRUE(back.batch.blur_aware->enabled);
  EXPECT_EQ(back.batch.blur_aware->max_blur, 25.0);
  EXPECT_EQ(back.msckf.blur_aware->max_blur, 25.0);  // shared: the section's
  // Absent, it is absent from the record (a run without it writes as before issue 31).
  EXPECT_FALSE(
      yaml::Parse(yaml::Emit(ToYaml(estimation::EstimatorOptions{}, sensor::SensorMode::kStereo)),
                  "t")["blur_aware"]);
  EXPECT_EQ(back.batch.robust_loss, estimation::RobustLoss::kCauchy);
  EXPECT_EQ(back.batch.linear_solver, estimation::BatchLinearSolver::kDenseSchur);
  EXPECT_EQ(back.batch.max_iterations, 17);
  EXPECT_EQ(back.batch.threads, 2);
  EXPECT_FALSE(back.batch.covariance);
  EXPECT_EQ(back.batch.prior.velocity, 4e-3);
  EXPECT_EQ(back.batch.propagation.noise_scale, 1.25);
  EXPECT_EQ(back.batch.triangulation.max_condition, 3e5);
  // The shared keys are written once, in the section, not in its batch: subsection.
  const YAML::Node node = yaml::Parse(text, "t");
  EXPECT_FALSE(node["batch"]["prior"]);
  EXPECT_EQ(node["prior"]["velocity"].as<double>(), 4e-3);
  // Without a batch: subsection, the batch estimator takes the section's shared keys and
  // its own defaults (the loose triangulation included).
  const estimation::EstimatorOptions d = ReadEstimatorOptions(
      yaml::Parse("{pixel_noise_scale: 2, prior: {velocity: 0.01}}", "t"), "estimator");
  EXPECT_EQ(d.batch.pixel_noise_scale, 2.0);
  EXPECT_EQ(d.batch.prior.velocity, 0.01);
  EXPECT_EQ(d.batch.triangulation.max_condition, 1e6);
  EXPECT_EQ(d.msckf.update.triangulation.max_condition, 1e4);
}

TEST(EstimationConfigTest, BadEstimatorSectionsNameTheField) {
  const auto error = [](const std::string& text) {
    try {
      ReadEstimatorOptions(yaml::Parse(text, "t"), "cfg.yaml: estimator");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error("max_clone: 3"), HasSubstr("estimator.max_clone: unknown key"));
  EXPECT_THAT(error("pose_ekf: {gate: true}"), HasSubstr("estimator.pose_ekf.gate: unknown key"));
  EXPECT_THAT(error("pose_ekf: {chi2_confidence: 2}"),
              HasSubstr("estimator.pose_ekf.chi2_confidence = 2"));
  // A shared field belongs to the section itself: given in pose_ekf: it would be lost from
  // the record.
  EXPECT_THAT(error("pose_ekf: {calibrate_extrinsics: false}"),
              HasSubstr("estimator.pose_ekf.calibrate_extrinsics: give it in the section"));
  EXPECT_THAT(error("pose_ekf: {prior: {velocity: 1}}"),
              HasSubstr("estimator.pose_ekf.prior: give it in the section"));
  EXPECT_THAT(error("update: {compression: lu}"), HasSubstr("update.compression = 'lu'"));
  // Issue 28: a prior σ outside its plausible range is refused by name (1e-300 squared
  // underflows, and the metric reported "M(0, 0) = -nan").
  EXPECT_THAT(error("prior: {position: 1e-300}"),
              HasSubstr("prior.position = 1e-300: must be in [1e-09, 10000]"));
  EXPECT_THAT(error("prior: {orientation: 100}"),
              HasSubstr("prior.orientation = 100: must be <= pi/2 = 1.5707963267948966: an "
                        "angle's standard deviation is in radians, not degrees"));
  EXPECT_THAT(error("propagation: {gap_policy: skip}"),
              HasSubstr("propagation.gap_policy = 'skip'"));
  EXPECT_THAT(error("update: {triangulation: {min_depth: -1}}"),
              HasSubstr("update.triangulation.min_depth = -1"));
  EXPECT_THAT(error("batch: {solver: lm}"), HasSubstr("estimator.batch.solver: unknown key"));
  EXPECT_THAT(error("batch: {robust_loss: tukey}"), HasSubstr("batch.robust_loss = 'tukey'"));
  EXPECT_THAT(error("batch: {threads: 0}"), HasSubstr("estimator.batch.threads = 0"));
  EXPECT_THAT(error("batch: 5"), HasSubstr("estimator.batch"));
  EXPECT_THAT(error("batch: {prior: {velocity: 1}}"),
              HasSubstr("estimator.batch.prior: give it in the section itself"));
  // Blur-aware weighting (feature_model.h): one for both estimators, given in the section.
  EXPECT_THAT(error("blur_aware: {gain: -0.5}"),
              HasSubstr("blur_aware.gain = -0.5: must be in [0, 10]"));
  EXPECT_THAT(error("blur_aware: {max_blur: 0}"),
              HasSubstr("blur_aware.max_blur = 0: must be in (0, 10000] px"));
  EXPECT_THAT(error("blur_aware: {on: true}"), HasSubstr("estimator.blur_aware.on: unknown key"));
  EXPECT_THAT(error("batch: {blur_aware: {enabled: true}}"),
              HasSubstr("estimator.batch.blur_aware: give it in the section itself"));
}

// A batch run's shared fields are written as the batch has them: the time offset's and the
// rolling shutter's too (issue 32), so the record reads back to the run that ran.
TEST(EstimatorSectionTest, ABatchRunsTimeOffsetAndRollingShutterAreTheBatchs) {
  estimation::EstimatorOptions o;
  o.estimator = estimation::EstimatorKind::kBatch;
  o.batch.calibrate_time_offset = true;
  o.batch.rolling_shutter = true;
  const YAML::Node node = ToYaml(o, sensor::SensorMode::kStereo);
  EXPECT_TRUE(node["calibrate_time_offset"].as<bool>());
  EXPECT_TRUE(node["rolling_shutter"].as<bool>());
  const estimation::EstimatorOptions back = ReadEstimatorOptions(node, "estimator");
  EXPECT_TRUE(back.batch.CalibratesTimeOffset());
  EXPECT_TRUE(back.batch.RollingShutter());
}

}  // namespace
}  // namespace oat
