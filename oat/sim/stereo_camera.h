#pragma once

/// A simulated stereo camera with landmark management (docs/math.md §9, the paper's §VI-A
/// after OpenVINS' simulator): every frame observes exactly N = landmarks_per_frame
/// landmarks in both cameras, spawning new landmarks when too few of the tracked ones
/// remain visible.
///
/// Geometry. The left camera's pose is T_WC0 = T_WI · T_IC (T_IC the calibration's true
/// extrinsic), the right one's T_WC1 = T_WC0 · T_C0C1 (Calibration::T_C0C1, the baseline
/// along x of C0). A landmark p_W, at p_Cj = T_WCj⁻¹ p_W in camera j, is *visible* when, in
/// both cameras, z_Cj ≥ min_visible_depth and the noise-free projection π(p_Cj) lies in the
/// image, [0, width) × [0, height).
///
/// Landmark management, per frame:
///   1. Only the landmarks observed in the previous frame (the tracks) are tested; each
///      one still visible is kept, the others are retired for good. A retired landmark is
///      never tested again, even if it re-enters the view — like a feature tracker that
///      has lost a track — so the cost of a frame is O(N), however many landmarks a long
///      flight has spawned. Tracks are contiguous from their spawn frame, so the lowest ids
///      are the longest tracks; at most N tracks exist, so every visible one is kept.
///   2. If fewer than N were kept, new landmarks are spawned until there are N: a pixel
///      uniform in [0, width) × [0, height) of the left image and a depth d uniform in
///      [min_depth, max_depth] along C0's optical axis, p_C0 = d · (π⁻¹(pixel), 1),
///      p_W = T_WC0 p_C0. A draw that is not visible (in practice: outside the right image)
///      is redrawn; after max_spawn_attempts draws for one landmark Observe throws Error.
///      New landmarks get the next persistent id (0, 1, 2, ...; id = index in landmarks()).
///   3. Each of the N landmarks yields one observation per camera, pixel = π(p_Cj) + σ n,
///      n ~ N(0, I₂), σ = the calibration's pixel_noise. Observations are ordered by
///      landmark id, camera 0 before camera 1. A noisy pixel may fall slightly outside the
///      image; it is kept as it is (a real detector would report it at the border), and the
///      estimator must cope.
///
/// Spawning and pixel noise draw from separate streams, DeriveSeed(seed, "camera/spawn")
/// and DeriveSeed(seed, "camera/pixel"), so the landmark map does not depend on σ.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "oat/common/random.h"
#include "oat/sensor/calibration.h"
#include "oat/sensor/measurements.h"

namespace oat::sim {

struct StereoCameraOptions {
  /// N: landmarks observed in every frame, by each camera (4, 40 or 400 in the paper).
  int landmarks_per_frame = 400;
  /// Range of the depth (z in C0) at which a new landmark is spawned [m] (the paper's
  /// [5, 7] m).
  double min_depth = 5.0;
  double max_depth = 7.0;
  /// Near plane [m]: a landmark closer than this in either camera (or behind it) is not
  /// visible. At most min_depth, so that a spawned landmark is in front of the camera.
  double min_visible_depth = 0.1;
  /// Draws per spawned landmark before Observe gives up (a draw fails only if it is not
  /// visible in the right camera, about 1 % of draws for the default rig).
  int max_spawn_attempts = 1000;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("landmarks_per_frame", &landmarks_per_frame);
    a->Visit("min_depth", &min_depth);
    a->Visit("max_depth", &max_depth);
    a->Visit("min_visible_depth", &min_visible_depth);
    a->Visit("max_spawn_attempts", &max_spawn_attempts);
  }
  /// Throws Error naming the first invalid field and its value
  /// ("landmarks_per_frame = 0: must be >= 1").
  void Validate() const;
};

class StereoCameraSimulator {
 public:
  /// Uses calibration.camera (both cameras' intrinsics), .baseline, .pixel_noise and
  /// .T_IC_true. Throws Error if the calibration or the options are invalid.
  StereoCameraSimulator(const sensor::Calibration& calibration, const StereoCameraOptions& options,
                        std::uint64_t seed);

  /// The frame at time t of the vehicle at (p_WI, q_WI) (q_WI is normalised first):
  /// exactly 2N observations, by the management steps above. Throws Error if a landmark
  /// cannot be spawned within max_spawn_attempts draws.
  sensor::FeatureFrame Observe(double t, const Eigen::Vector3d& p_WI,
                               const Eigen::Quaterniond& q_WI);

  /// Every landmark ever spawned (ground truth), in id order: landmarks()[id].id == id.
  const std::vector<sensor::Landmark>& landmarks() const { return landmarks_; }
  /// The ids observed in the most recent frame, ascending.
  const std::vector<std::uint64_t>& tracked_ids() const { return tracked_; }
  const StereoCameraOptions& options() const { return options_; }

 private:
  /// Whether a point at p_C in a camera's frame is visible in that camera.
  bool VisibleIn(const Eigen::Vector3d& p_C) const;

  sensor::PinholeCamera camera_;
  sensor::RigidTransform T_IC_;
  sensor::RigidTransform T_C0C1_;
  double pixel_noise_;
  StereoCameraOptions options_;
  Random spawn_rng_;
  Random pixel_rng_;
  std::vector<sensor::Landmark> landmarks_;
  std::vector<std::uint64_t> tracked_;  ///< ascending
  std::vector<std::uint64_t> kept_;     ///< scratch, reused between frames
};

}  // namespace oat::sim
