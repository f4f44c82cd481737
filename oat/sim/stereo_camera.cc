#include "oat/sim/stereo_camera.h"

#include <cmath>
#include <string>

#include "oat/common/error.h"
#include "oat/common/limits.h"

namespace oat::sim {
namespace {

/// The pose T_CW of a camera as a rotation matrix and a translation: p_C = R_CW p_W + p_CW.
struct CameraFromWorld {
  Eigen::Matrix3d R_CW;
  Eigen::Vector3d p_CW;
  Eigen::Vector3d operator*(const Eigen::Vector3d& p_W) const { return R_CW * p_W + p_CW; }
};

}  // namespace

void StereoCameraOptions::Validate() const {
  if (landmarks_per_frame < 1 || landmarks_per_frame > limits::kMaxLandmarksPerFrame) {
    ThrowFieldError("landmarks_per_frame", landmarks_per_frame,
                    "must be in [1, " + std::to_string(limits::kMaxLandmarksPerFrame) +
                        "] (docs/file_formats.md, \"Limits\")");
  }
  CheckPositive("min_depth", min_depth);
  CheckPositive("max_depth", max_depth);
  if (min_depth > max_depth) {
    ThrowFieldError("min_depth", min_depth, "must be <= max_depth = " + ToString(max_depth));
  }
  CheckPositive("min_visible_depth", min_visible_depth);
  if (min_visible_depth > min_depth) {
    ThrowFieldError("min_visible_depth", min_visible_depth,
                    "must be <= min_depth = " + ToString(min_depth) +
                        " (or spawned landmarks would be behind the near plane)");
  }
  if (max_spawn_attempts < 1) {
    ThrowFieldError("max_spawn_attempts", max_spawn_attempts, "must be >= 1");
  }
}

StereoCameraSimulator::StereoCameraSimulator(const sensor::Calibration& calibration,
                                             const StereoCameraOptions& options, std::uint64_t seed)
    : camera_(Validated(calibration).camera),
      T_IC_(calibration.T_IC_true),
      T_C0C1_(calibration.T_C0C1()),
      pixel_noise_(calibration.pixel_noise),
      options_(Validated(options)),
      spawn_rng_(DeriveSeed(seed, "camera/spawn")),
      pixel_rng_(DeriveSeed(seed, "camera/pixel")) {
  sensor::CheckModelledCameras(calibration, "the simulator");
  const auto n = static_cast<std::size_t>(options_.landmarks_per_frame);
  tracked_.reserve(n);
  kept_.reserve(n);
}

bool StereoCameraSimulator::VisibleIn(const Eigen::Vector3d& p_C) const {
  return p_C.z() >= options_.min_visible_depth && camera_.Contains(camera_.Project(p_C));
}

sensor::FeatureFrame StereoCameraSimulator::Observe(double t, const Eigen::Vector3d& p_WI,
                                                    const Eigen::Quaterniond& q_WI) {
  const sensor::RigidTransform T_WC0 = sensor::RigidTransform{p_WI, q_WI.normalized()} * T_IC_;
  const sensor::RigidTransform T_C0W = T_WC0.Inverse();
  const sensor::RigidTransform T_C1W = T_C0C1_.Inverse() * T_C0W;
  const CameraFromWorld left{T_C0W.q.toRotationMatrix(), T_C0W.p};
  const CameraFromWorld right{T_C1W.q.toRotationMatrix(), T_C1W.p};
  const auto visible = [&](const Eigen::Vector3d& p_W) {
    return VisibleIn(left * p_W) && VisibleIn(right * p_W);
  };

  // 1. Keep the tracks still visible (ascending ids stay ascending).
  kept_.clear();
  for (const std::uint64_t id : tracked_) {
    if (visible(landmarks_[id].p_W)) kept_.push_back(id);
  }
  tracked_.swap(kept_);

  // 2. Spawn up to N; new ids exceed every tracked one, so tracked_ stays ascending.
  const auto n = static_cast<std::size_t>(options_.landmarks_per_frame);
  const Eigen::Matrix3d R_WC0 = T_WC0.q.toRotationMatrix();
  while (tracked_.size() < n) {
    bool spawned = false;
    for (int attempt = 0; attempt < options_.max_spawn_attempts && !spawned; ++attempt) {
      const Eigen::Vector2d pixel(spawn_rng_.Uniform(0.0, camera_.width),
                                  spawn_rng_.Uniform(0.0, camera_.height));
      const double depth = spawn_rng_.Uniform(options_.min_depth, options_.max_depth);
      const Eigen::Vector3d p_W = R_WC0 * (depth * camera_.Unproject(pixel)) + T_WC0.p;
      if (!visible(p_W)) continue;
      const std::uint64_t id = landmarks_.size();
      landmarks_.push_back({id, p_W});
      tracked_.push_back(id);
      spawned = true;
    }
    if (!spawned) {
      throw Error("stereo camera at t = " + ToString(t) + ": no landmark visible in both " +
                  "cameras after max_spawn_attempts = " +
                  std::to_string(options_.max_spawn_attempts) + " draws (depth in [" +
                  ToString(options_.min_depth) + ", " + ToString(options_.max_depth) +
                  "] m, baseline " + ToString(T_C0C1_.p.norm()) + " m, image " +
                  std::to_string(camera_.width) + "x" + std::to_string(camera_.height) + " px)");
    }
  }

  // 3. One noisy observation per landmark and camera, by id, camera 0 before camera 1.
  sensor::FeatureFrame frame;
  frame.t = t;
  frame.observations.reserve(2 * n);
  for (const std::uint64_t id : tracked_) {
    const Eigen::Vector3d& p_W = landmarks_[id].p_W;
    for (const int camera : {0, 1}) {
      const Eigen::Vector3d p_C = camera == 0 ? left * p_W : right * p_W;
      sensor::FeatureObservation observation;
      observation.camera = camera;
      observation.landmark_id = id;
      observation.pixel = camera_.Project(p_C) + pixel_noise_ * pixel_rng_.Gaussian<2>();
      frame.observations.push_back(observation);
    }
  }
  return frame;
}

}  // namespace oat::sim
