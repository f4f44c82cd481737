#include "oat/experiment/experiment_file.h"

#include <gtest/gtest.h>

#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"

namespace oat {
namespace {

// The section's reader and writer: its field list's (oat/common/yaml_archive.h).
using experiment::ReadExperimentOptions;

experiment::ExperimentOptions Read(const std::string& text) {
  return ReadExperimentOptions(yaml::Parse(text, "cfg"), "cfg");
}

// A landmark-model planner flown at one level plans for that level's landmark count, and its
// depth range is the simulated camera's, unless the configuration gives them.
TEST(ExperimentConfigTest, LandmarkPlannersFollowTheirLevelAndTheSimulatedCamera) {
  const experiment::ExperimentOptions o = Read(R"(
experiment: {trials: 1, landmarks: [4, 40]}
simulation: {min_depth: 3, max_depth: 9}
methods:
  - {name: random, planner: none}
  - name: lm4
    planner: {method: stochastic}
    landmarks: [4]
    observability: {model: landmarks}
  - name: lm_fixed
    planner: {method: stochastic}
    landmarks: [40]
    observability: {model: landmarks, landmarks: {per_frame: 7, max_depth: 8}}
  - name: lm_all
    planner: {method: deterministic}
    observability: {model: landmarks}
)");
  ASSERT_EQ(o.methods.size(), 4u);
  const LandmarkModelOptions& lm4 = o.methods[1].planner.observability.landmarks;
  EXPECT_EQ(o.methods[1].planner.observability.model, ObservationModel::kLandmarks);
  EXPECT_EQ(lm4.per_frame, 4);
  EXPECT_EQ(lm4.min_depth, 3.0);
  EXPECT_EQ(lm4.max_depth, 9.0);
  const LandmarkModelOptions& fixed = o.methods[2].planner.observability.landmarks;
  EXPECT_EQ(fixed.per_frame, 7);
  EXPECT_EQ(fixed.min_depth, 3.0);
  EXPECT_EQ(fixed.max_depth, 8.0);
  // At every level: the default N.
  EXPECT_EQ(o.methods[3].planner.observability.landmarks.per_frame,
            LandmarkModelOptions{}.per_frame);
  EXPECT_EQ(o.observability.landmarks.min_depth, 3.0);
}

// Issue 30: a study takes the rig file's section, rig:, for the simulated sensors, the true
// T_IC and the prior; it is the simulation's rig (and so every planner's), and the same study
// as the older spelling under simulation:, so the resolved configuration is that one's.
TEST(ExperimentConfigTest, TheRigSectionIsTheSimulatedRig) {
  const std::string rig =
      "  imu: {rate: 200}\n"
      "  camera: {rate: 30}\n"
      "  extrinsics: {true: {p_IC: [0.05, 0, 0]}, prior_std_p_IC: 0.02}\n";
  const std::string methods =
      "methods:\n  - {name: random, planner: none}\n"
      "  - {name: det, planner: {method: deterministic}}\n";
  const experiment::ExperimentOptions o = Read(
      "experiment: {trials: 1}\nsimulation: {landmarks_per_frame: 30}\nrig:\n" + rig + methods);
  EXPECT_EQ(o.simulation.calibration.imu_rate, 200.0);
  EXPECT_EQ(o.simulation.calibration.camera_rate, 30.0);
  EXPECT_EQ(o.simulation.calibration.T_IC_true.p.x(), 0.05);
  EXPECT_EQ(o.simulation.calibration.prior_std_p_IC, 0.02);
  EXPECT_EQ(o.simulation.camera.landmarks_per_frame, 30);
  const experiment::ExperimentOptions old =
      Read("experiment: {trials: 1}\nsimulation:\n  landmarks_per_frame: 30\n" + rig + methods);
  EXPECT_EQ(yaml::Emit(experiment::ResolvedConfiguration(o)),
            yaml::Emit(experiment::ResolvedConfiguration(old)));
  try {
    Read("simulation: {camera: {rate: 20}}\nrig: {imu: {rate: 200}}\n");
    ADD_FAILURE() << "a rig given twice was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cfg.rig: the rig is given twice, here and as "
                                         "cfg.simulation.camera; give it once"),
              std::string::npos)
        << e.what();
  }
}

TEST(ExperimentConfigTest, TheBatchSectionDefaultsToTheEstimatorsSharedFields) {
  const experiment::ExperimentOptions o = Read(R"(
experiment: {trials: 1, estimators: [msckf, batch]}
estimator: {prior: {velocity: 0.02}, pixel_noise_scale: 1.5}
batch: {robust_loss: huber, initialisation: msckf}
)");
  EXPECT_TRUE(o.RunsBatch());
  EXPECT_EQ(o.batch.prior.velocity, 0.02);
  EXPECT_EQ(o.batch.pixel_noise_scale, 1.5);
  EXPECT_EQ(o.batch.robust_loss, estimation::RobustLoss::kHuber);
  EXPECT_EQ(o.batch.initialisation, estimation::BatchInitialisation::kMsckf);
  EXPECT_FALSE(Read("experiment: {trials: 1}").RunsBatch());
  const auto error = [](const std::string& text) {
    try {
      Read(text);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("batch: {max_iteration: 3}").find("batch.max_iteration: unknown key"),
            std::string::npos)
      << error("batch: {max_iteration: 3}");
  EXPECT_NE(error("batch: {max_iterations: 3}").find("does not list batch"), std::string::npos)
      << error("batch: {max_iterations: 3}");
  EXPECT_NE(error("experiment: {estimators: [ekf]}").find("experiment.estimators[0] = 'ekf'"),
            std::string::npos)
      << error("experiment: {estimators: [ekf]}");
  EXPECT_NE(error("experiment: {estimators: [batch]}").find("must be [msckf] or [msckf, batch]"),
            std::string::npos);
}

TEST(ExperimentConfigTest, BadLandmarkOptionsNameTheField) {
  try {
    Read(R"(
methods:
  - name: lm
    planner: {method: stochastic}
    observability: {model: landmarks, landmarks: {grid: 9}}
)");
    FAIL() << "accepted grid 9";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("landmarks.grid = 9"), std::string::npos) << e.what();
  }
  try {
    Read("observability: {model: camera}\n");
    FAIL() << "accepted model camera";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("model"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace oat
