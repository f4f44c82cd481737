#pragma once

/// The estimators' camera front end: what turns a dataset's measured pixels into what the
/// MSCKF and the batch estimator use (docs/estimation.md, "Lens distortion and blur-aware
/// weighting"). Both model one ideal pinhole camera, the left one's K (PinholeCamera), for
/// both cameras of the stereo pair; FeatureModel maps each measured pixel z of camera c
/// (c = 1 uses calibration.right's intrinsics and lens when given) to
///
///     z̄ = K₀ D_c⁻¹(K_c⁻¹ z)     (sensor/distortion.h),
///
/// the ideal pixel of the left camera's K, with a noise model of its own. The measured
/// pixel's noise σ = calibration.pixel_noise · pixel_noise_scale propagates through the map
/// with J = ∂z̄/∂z = diag(fx₀, fy₀) (∂D_c/∂(x, y))⁻¹ diag(1/fx_c, 1/fy_c): the ideal pixel's
/// covariance is Σ = σ² J Jᵀ. It is anisotropic — the ratio of J's singular values reaches
/// 1.52 in EuRoC's corners and 1.20 within 240 px of the principal point (the test
/// IsotropicSigmaWouldNeglectTheLensAnisotropyOnEuRoC) — so the estimators whiten with the
/// full 2 × 2 W = (σ J)⁻¹ = σ⁻¹ diag(fx_c, fy_c) ∂D_c/∂(x, y) diag(1/fx₀, 1/fy₀)
/// (WᵀW = Σ⁻¹); σ_i = σ √|det J|, the geometric mean of Σ's principal σ's, is reported
/// beside it.
///
/// Blur-aware weighting (BlurAwareOptions, off by default): during the exposure t_e
/// (calibration.ExposureTime()) a camera rotating at ω_C smears a feature over
/// b̂ = |ż| t_e px, ż the measured pixel's velocity under the rotation alone
/// (RotationalImageVelocity through ∂D_c/∂(x, y) and K_c). The smear is a uniform blur
/// whose centroid's error grows with its length; σ² = σ_px² + (gain · b̂)², gain = 1/√12
/// by default (the σ of a uniform distribution over the smear), and an observation with
/// b̂ > max_blur px is left out. The camera's translation is left out of b̂: at the 5–7 m
/// depths of the simulated scenes its flow v/Z is about a tenth of the rotational part.
///
/// With no distortion (every lens IsIdentity and the right intrinsics the left ones within
/// kIntrinsicsTolerance) and blur-aware weighting off, z̄ = z and σ_i = σ: the estimators'
/// arithmetic is unchanged, bit for bit.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "oat/common/archive.h"
#include "oat/sensor/calibration.h"
#include "oat/sensor/measurements.h"

namespace oat::estimation {

/// Blur-aware weighting (header comment), an option of the MSCKF and of the batch
/// estimator, given once for both (as pixel_noise_scale is).
struct BlurAwareOptions {
  bool enabled = false;
  /// σ of the smear's centroid per pixel of smear length: 1/√12, a uniform smear.
  double gain = 0.28867513459481287;
  /// [px] an observation whose predicted smear is longer is left out.
  double max_blur = 40.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("enabled", &enabled);
    a->Visit("gain", &gain);
    a->Visit("max_blur", &max_blur);
  }
  /// Throws Error naming the field ("blur_aware.gain = -1: must be >= 0").
  void Validate(const std::string& prefix = "") const;
};

/// The image velocity (ẋ, ẏ) [1/s] of a static point at normalised coordinates (x, y) when
/// the camera rotates at ω_C (rad/s, in the camera frame): with ṗ_C = −ω_C × p_C,
///
///     ẋ = x y ω_x − (1 + x²) ω_y + y ω_z,    ẏ = (1 + y²) ω_x − x y ω_y − x ω_z.
Eigen::Vector2d RotationalImageVelocity(const Eigen::Vector2d& xy, const Eigen::Vector3d& omega_C);

/// The gyroscope reading at time t, linear between the samples around it (InputAt) and held
/// beyond the first and the last; `imu` in time order, not empty.
Eigen::Vector3d GyroAt(const std::vector<sensor::ImuSample>& imu, double t);

/// With the rolling shutter modelled (rolling_shutter: true), throws Error naming the field
/// unless the rig has one to model: camera.line_time > 0 (an option that would do nothing).
/// `user` names the estimator in the message.
void CheckRollingShutter(const sensor::Calibration& rig, std::string_view user);

/// One observation as the estimators use it.
struct IdealObservation {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  ///< z̄, ideal pixel of the left K [px]
  /// σ_i [px]: the whitening is 1/σ_i (isotropic) unless `whitening` is given.
  double sigma = 1.0;
  /// W [1/px] with WᵀW = Σ⁻¹ for the pixels of a distorted lens or of other intrinsics;
  /// absent where Σ = σ_i² I (the pinhole path).
  std::optional<Eigen::Matrix2d> whitening = std::nullopt;
  double blur = 0.0;  ///< b̂ [px], 0 unless blur-aware
};

class FeatureModel {
 public:
  /// pixel_sigma: σ [px] of a measured pixel per coordinate (> 0); the rig is valid.
  FeatureModel(const sensor::Calibration& rig, double pixel_sigma, const BlurAwareOptions& blur);

  bool blur_aware() const { return blur_.enabled; }
  const BlurAwareOptions& blur_options() const { return blur_; }
  /// The one camera model of the estimators: the left camera's K.
  const sensor::PinholeCamera& camera() const { return lenses_[0].camera; }

  /// The ideal observation of camera `camera`'s (0, 1) measured `pixel`, omega_C the left
  /// camera's angular velocity at the frame's time (rad/s; read only when blur-aware: the
  /// right camera has the left one's orientation). Returns false, leaving *out, for an
  /// observation left out by max_blur. Throws Error naming the pixel where it cannot be
  /// undistorted (sensor::Undistort).
  bool Ideal(int camera, const Eigen::Vector2d& pixel, const Eigen::Vector3d& omega_C,
             IdealObservation* out) const;

 private:
  struct Lens {
    sensor::PinholeCamera camera;
    sensor::Distortion distortion;
    bool pinhole = true;  ///< z̄ = z: no distortion, the left intrinsics
  };
  std::array<Lens, 2> lenses_;
  double sigma_;
  BlurAwareOptions blur_;
  double exposure_time_;
};

}  // namespace oat::estimation
