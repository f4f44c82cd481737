#pragma once

/// The visual-inertial model as the camera really measures it: the stereo pixel projections
/// of one landmark whose position is a state (docs/math.md §13).
///
///     z = [p_WI, q_WI, v_W, b_g, b_a, p_IC, q_IC, ℓ_W]   (26 coordinates, 24 tangent)
///     u = [ω_m, a_m]
///     the IMU dynamics of visual_inertial_model.h, ℓ̇ = 0
///     c = R_ICᵀ (R_WIᵀ (ℓ − p_WI) − p_IC)               (the landmark in the left camera)
///     h(z) = [fx c_x/c_z + cx,  fy c_y/c_z + cy,        (left pixel)
///             fx (c_x − b)/c_z + cx,  fy c_y/c_z + cy]  (right pixel, baseline b along x)
///
/// Each image coordinate carries its own pixel noise, so the right camera's v repeats the
/// left's as a separate measurement, as in the simulator and the MSCKF. Global position and
/// yaw are unobservable: O of this model has the null vectors (δp, δℓ) = (t, t) and the
/// rotation about gravity (docs/math.md §13). This generic form is the reference: the Lie
/// derivatives come from the Taylor-mode machinery of observability/lie_derivatives.h; the
/// planners use the written-out landmark information of
/// observability/landmark_information.h, which the tests hold to it.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "oat/model/manifold.h"
#include "oat/model/system_model.h"
#include "oat/model/visual_inertial_model.h"
#include "oat/sensor/calibration.h"

namespace oat {

struct StereoLandmarkModel {
  static constexpr int kStateDim = 26;
  static constexpr int kTangentDim = 24;
  static constexpr int kInputDim = 6;
  static constexpr int kOutputDim = 4;
  static constexpr int kNoiseDim = 12;
  static constexpr int kLandmark = 23;   // state offset of ℓ_W
  static constexpr int kDLandmark = 21;  // tangent offset of δℓ

  static constexpr std::array<StateBlock, 8> kBlocks{
      EuclideanBlock("p_WI", 0, 0, 3),  QuaternionBlock("q_WI", 3, 3),
      EuclideanBlock("v_W", 7, 6, 3),   EuclideanBlock("b_g", 10, 9, 3),
      EuclideanBlock("b_a", 13, 12, 3), EuclideanBlock("p_IC", 16, 15, 3),
      QuaternionBlock("q_IC", 19, 18),  EuclideanBlock("landmark", kLandmark, kDLandmark, 3)};

  sensor::PinholeCamera camera;
  double baseline = 0.11;

  template <typename T>
  Eigen::Matrix<T, kStateDim, 1> Dynamics(const Eigen::Matrix<T, kStateDim, 1>& z,
                                          const Eigen::Matrix<T, kInputDim, 1>& u) const {
    Eigen::Matrix<T, kStateDim, 1> z_dot = Eigen::Matrix<T, kStateDim, 1>::Constant(T(0.0));
    z_dot.template head<23>() = VisualInertialModel{}.Dynamics<T>(z.template head<23>(), u);
    return z_dot;
  }

  template <typename T>
  Eigen::Matrix<T, kOutputDim, 1> Measurement(const Eigen::Matrix<T, kStateDim, 1>& z) const {
    const Eigen::Quaternion<T> q(z.template segment<4>(3));
    const Eigen::Quaternion<T> q_IC(z.template segment<4>(19));
    const Eigen::Matrix<T, 3, 1> y = q.toRotationMatrix().transpose() *
                                     (z.template segment<3>(kLandmark) - z.template head<3>());
    const Eigen::Matrix<T, 3, 1> c =
        q_IC.toRotationMatrix().transpose() * (y - z.template segment<3>(16));
    Eigen::Matrix<T, kOutputDim, 1> h;
    h(0) = T(camera.fx) * c(0) / c(2) + T(camera.cx);
    h(1) = T(camera.fy) * c(1) / c(2) + T(camera.cy);
    h(2) = T(camera.fx) * (c(0) - T(baseline)) / c(2) + T(camera.cx);
    h(3) = h(1);
    return h;
  }
};

static_assert(SystemModel<StereoLandmarkModel>);

}  // namespace oat
