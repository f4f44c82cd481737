#include "oat/estimation/feature_model.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "oat/common/error.h"
#include "oat/estimation/propagator.h"
#include "oat/sensor/distortion.h"

namespace oat::estimation {

void CheckRollingShutter(const sensor::Calibration& rig, std::string_view user) {
  if (!(rig.LineTime() > 0.0)) {
    throw Error("rolling_shutter = true: camera.line_time = " + ToString(rig.LineTime()) +
                " s (a global shutter), so " + std::string(user) +
                " has no rolling shutter to model; give the rig's line time or turn "
                "rolling_shutter off");
  }
}

void BlurAwareOptions::Validate(const std::string& prefix) const {
  // The simulator's own bounds (sim::BlurOptions): beyond, the value is in the wrong unit,
  // and a gain of 1e308 would whiten every blurred pixel to nothing, silently.
  const std::string gain_field = JoinFieldPath(prefix, "gain");
  if (!(gain >= 0.0 && gain <= 10.0)) ThrowFieldError(gain_field, gain, "must be in [0, 10]");
  const std::string blur_field = JoinFieldPath(prefix, "max_blur");
  if (!(max_blur > 0.0 && max_blur <= 1e4)) {
    ThrowFieldError(blur_field, max_blur, "must be in (0, 10000] px");
  }
}

Eigen::Vector2d RotationalImageVelocity(const Eigen::Vector2d& xy, const Eigen::Vector3d& omega_C) {
  const double x = xy.x(), y = xy.y();
  const double wx = omega_C.x(), wy = omega_C.y(), wz = omega_C.z();
  return {x * y * wx - (1.0 + x * x) * wy + y * wz, (1.0 + y * y) * wx - x * y * wy - x * wz};
}

Eigen::Vector3d GyroAt(const std::vector<sensor::ImuSample>& imu, double t) {
  const auto after =
      std::upper_bound(imu.begin(), imu.end(), t,
                       [](double time, const sensor::ImuSample& s) { return time < s.t; });
  if (after == imu.begin()) return imu.front().gyro;
  if (after == imu.end()) return imu.back().gyro;
  return InputAt(*(after - 1), *after, t).gyro;
}

FeatureModel::FeatureModel(const sensor::Calibration& rig, double pixel_sigma,
                           const BlurAwareOptions& blur)
    : sigma_(pixel_sigma), blur_(Validated(blur)), exposure_time_(rig.ExposureTime()) {
  CheckPositive("pixel noise σ", pixel_sigma);
  if (blur_.enabled && !(exposure_time_ > 0.0)) {
    // An option that would do nothing: every predicted smear would be 0.
    throw Error(
        "blur_aware.enabled = true, but the rig's camera.exposure_time is 0: no feature has a "
        "smear to weight (give the rig its exposure time, or turn blur_aware off)");
  }
  lenses_[0].camera = rig.camera;
  lenses_[0].distortion = rig.distortion.value_or(sensor::Distortion{});
  lenses_[1].camera = rig.RightIntrinsics();
  lenses_[1].distortion = rig.right ? rig.right->distortion : lenses_[0].distortion;
  for (Lens& lens : lenses_) {
    lens.pinhole = lens.distortion.IsIdentity() && sensor::SameIntrinsics(lens.camera, rig.camera);
  }
}

bool FeatureModel::Ideal(int camera, const Eigen::Vector2d& pixel, const Eigen::Vector3d& omega_C,
                         IdealObservation* out) const {
  const Lens& lens = lenses_[camera == 0 ? 0 : 1];
  if (lens.pinhole && !blur_.enabled) {  // today's arithmetic: the pixel and σ as measured
    out->pixel = pixel;
    out->sigma = sigma_;
    out->whitening.reset();
    out->blur = 0.0;
    return true;
  }
  const sensor::PinholeCamera& K0 = lenses_[0].camera;
  const sensor::PinholeCamera& Kc = lens.camera;
  // The undistorted normalised point, ∂D/∂(x, y) there, and the ideal pixel.
  Eigen::Vector2d ideal = pixel;
  Eigen::Matrix2d J_D = Eigen::Matrix2d::Identity();
  double spread = 1.0;  // √|det ∂z̄/∂z|
  Eigen::Vector2d xy;
  if (lens.pinhole) {
    xy = K0.Unproject(pixel).head<2>();
  } else {
    xy = sensor::UnprojectDistorted(Kc, lens.distortion, pixel).head<2>();
    sensor::Distort(lens.distortion, xy, &J_D);
    ideal = {K0.fx * xy.x() + K0.cx, K0.fy * xy.y() + K0.cy};
    // det J = (fx₀ fy₀) / (fx_c fy_c det ∂D/∂(x, y)).
    spread = std::sqrt(std::abs((K0.fx * K0.fy) / (Kc.fx * Kc.fy * J_D.determinant())));
  }
  double sigma = sigma_;
  double blur = 0.0;
  if (blur_.enabled) {
    const Eigen::Vector2d velocity =
        Eigen::Vector2d(Kc.fx, Kc.fy).asDiagonal() * (J_D * RotationalImageVelocity(xy, omega_C));
    blur = velocity.norm() * exposure_time_;
    if (blur > blur_.max_blur) return false;
    const double smear = blur_.gain * blur;
    sigma = std::sqrt(sigma_ * sigma_ + smear * smear);
  }
  out->pixel = ideal;
  out->sigma = sigma * spread;
  out->blur = blur;
  if (lens.pinhole) {
    out->whitening.reset();
  } else {
    // W = (σ J)⁻¹, J⁻¹ = ∂z/∂z̄ = diag(fx_c, fy_c) ∂D/∂(x, y) diag(1/fx₀, 1/fy₀).
    out->whitening = (1.0 / sigma) * Eigen::Vector2d(Kc.fx, Kc.fy).asDiagonal() * J_D *
                     Eigen::Vector2d(1.0 / K0.fx, 1.0 / K0.fy).asDiagonal();
  }
  return true;
}

}  // namespace oat::estimation
