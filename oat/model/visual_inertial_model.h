#pragma once

/// The paper's visual-inertial model with the IMU-camera extrinsics in the state
/// (Grebe et al. §III-B; docs/math.md §1).
///
///     z = [p_WI, q_WI, v_W, b_g, b_a, p_IC, q_IC]   (23 coordinates, 21 tangent)
///     u = [ω_m, a_m]                                 (gyroscope, accelerometer)
///     ṗ = v,  q̇ = ½ q ⊗ (0, ω_m − b_g),  v̇ = R(q)(a_m − b_a) + g_W,  the rest constant
///     h(z) = [p + R(q) p_IC;  q ⊗ q_IC]              (7 outputs; quaternion as x, y, z, w)
///
/// With the input held constant (as in the Lie derivatives, docs/math.md §2) the flow is
/// R(t) = R Exp(ω̂ t), so with Ŵ = [ω̂]×, ω̂ = ω_m − b_g, â = a_m − b_a and w = (0, ω̂/2):
///
///     L⁰ = [p + R p_IC;  q ⊗ q_IC]
///     L¹ = [v + R Ŵ p_IC;  q ⊗ w ⊗ q_IC]
///     L² = [R â + g_W + R Ŵ² p_IC;  q ⊗ w² ⊗ q_IC]
///     L^i = [R Ŵ^{i−2} â + R Ŵ^i p_IC;  q ⊗ w^i ⊗ q_IC]   (i ≥ 3)
///
/// which LieDerivatives() evaluates directly; the generic Taylor-mode computation of
/// observability/lie_derivatives.h is the independent check.
///
/// Error state (right perturbations, δz = [δp, δθ, δv, δb_g, δb_a, δp_IC, δθ_IC]) with the
/// noise w = [n_g, n_a, n_bg, n_ba]: the IMU's error-state dynamics of imu_error_dynamics.h
/// (δṗ = δv, δθ̇ = −Ŵ δθ − δb_g − n_g, δv̇ = −R [â]× δθ − R δb_a − R n_a, δḃ_g = n_bg,
/// δḃ_a = n_ba), the extrinsics constant.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "oat/common/constants.h"
#include "oat/common/so3.h"
#include "oat/model/imu_error_dynamics.h"
#include "oat/model/manifold.h"
#include "oat/model/system_model.h"

namespace oat {

struct VisualInertialModel {
  static constexpr int kStateDim = 23;
  static constexpr int kTangentDim = 21;
  static constexpr int kInputDim = 6;
  static constexpr int kOutputDim = 7;
  static constexpr int kNoiseDim = 12;

  // State offsets.
  static constexpr int kP = 0, kQ = 3, kV = 7, kBg = 10, kBa = 13, kPic = 16, kQic = 19;
  // Tangent offsets.
  static constexpr int kDp = 0, kDq = 3, kDv = 6, kDbg = 9, kDba = 12, kDpic = 15, kDqic = 18;

  static constexpr std::array<StateBlock, 7> kBlocks{
      EuclideanBlock("p_WI", kP, kDp, 3),  QuaternionBlock("q_WI", kQ, kDq),
      EuclideanBlock("v_W", kV, kDv, 3),   EuclideanBlock("b_g", kBg, kDbg, 3),
      EuclideanBlock("b_a", kBa, kDba, 3), EuclideanBlock("p_IC", kPic, kDpic, 3),
      QuaternionBlock("q_IC", kQic, kDqic)};

  /// The camera–IMU time offset t_d as the planners' optional 22nd tangent dimension, after
  /// q_IC (the estimators' order, oat/estimation/estimate.h). It is no coordinate of this
  /// model's state: with ObservabilityOptions::time_offset the measurement is h(φ_{t_d}(z)),
  /// linearised at t_d = 0, whose Jacobian column is ∂L^i/∂t_d = L^{i+1} (docs/math.md §2;
  /// VisualInertialObservabilityMatrix). Coordinate 23 is nominal only (a 24-vector).
  static constexpr int kDtd = 21;
  static constexpr int kTangentDimWithTimeOffset = 22;
  static constexpr StateBlock kTimeOffsetBlock = EuclideanBlock("t_d", kStateDim, kDtd, 1);
  static constexpr std::array<StateBlock, 8> kBlocksWithTimeOffset{
      kBlocks[0], kBlocks[1], kBlocks[2], kBlocks[3],
      kBlocks[4], kBlocks[5], kBlocks[6], kTimeOffsetBlock};

  template <typename T>
  using Vec3 = Eigen::Matrix<T, 3, 1>;

  template <typename T>
  Eigen::Matrix<T, kStateDim, 1> Dynamics(const Eigen::Matrix<T, kStateDim, 1>& z,
                                          const Eigen::Matrix<T, kInputDim, 1>& u) const {
    const Eigen::Quaternion<T> q(z.template segment<4>(kQ));
    const Vec3<T> omega = u.template head<3>() - z.template segment<3>(kBg);
    const Vec3<T> accel = u.template tail<3>() - z.template segment<3>(kBa);
    Eigen::Matrix<T, kStateDim, 1> z_dot = Eigen::Matrix<T, kStateDim, 1>::Zero();
    z_dot.template segment<3>(kP) = z.template segment<3>(kV);
    const Eigen::Quaternion<T> w(T(0), T(0.5) * omega.x(), T(0.5) * omega.y(), T(0.5) * omega.z());
    z_dot.template segment<4>(kQ) = (q * w).coeffs();
    z_dot.template segment<3>(kV) = q.toRotationMatrix() * accel + GravityW().cast<T>();
    return z_dot;
  }

  template <typename T>
  Eigen::Matrix<T, kOutputDim, 1> Measurement(const Eigen::Matrix<T, kStateDim, 1>& z) const {
    const Eigen::Quaternion<T> q(z.template segment<4>(kQ));
    const Eigen::Quaternion<T> q_IC(z.template segment<4>(kQic));
    Eigen::Matrix<T, kOutputDim, 1> h;
    h.template head<3>() =
        z.template segment<3>(kP) + q.toRotationMatrix() * z.template segment<3>(kPic);
    h.template tail<4>() = (q * q_IC).coeffs();
    return h;
  }

  /// Closed-form L⁰ … L^order (header comment) as columns of *L.
  template <typename T>
  void LieDerivatives(const Eigen::Matrix<T, kStateDim, 1>& z,
                      const Eigen::Matrix<T, kInputDim, 1>& u, int order,
                      Eigen::Matrix<T, kOutputDim, kMaxLieOrder + 1>* L) const {
    const Eigen::Quaternion<T> q(z.template segment<4>(kQ));
    const Eigen::Quaternion<T> q_IC(z.template segment<4>(kQic));
    const Eigen::Matrix<T, 3, 3> R = q.toRotationMatrix();
    const Vec3<T> omega = u.template head<3>() - z.template segment<3>(kBg);
    const Vec3<T> accel = u.template tail<3>() - z.template segment<3>(kBa);
    const Eigen::Quaternion<T> w(T(0), T(0.5) * omega.x(), T(0.5) * omega.y(), T(0.5) * omega.z());
    Vec3<T> W_p = z.template segment<3>(kPic);  // Ŵ^i p_IC
    Vec3<T> W_a = accel;                        // Ŵ^{i−2} â
    Eigen::Quaternion<T> q_w = q;               // q ⊗ w^i
    for (int i = 0; i <= order; ++i) {
      Vec3<T> position = R * W_p;
      if (i == 0) position += z.template segment<3>(kP);
      if (i == 1) position += z.template segment<3>(kV);
      if (i == 2) position += GravityW().cast<T>();
      if (i >= 2) {
        position += R * W_a;
        W_a = omega.cross(W_a);
      }
      L->template block<3, 1>(0, i) = position;
      L->template block<4, 1>(3, i) = (q_w * q_IC).coeffs();
      W_p = omega.cross(W_p);
      q_w = q_w * w;
    }
  }

  /// F and G of the header comment (imu_error_dynamics.h; the extrinsic rows are zero).
  template <typename T>
  void ErrorStateJacobians(const Eigen::Matrix<T, kStateDim, 1>& z,
                           const Eigen::Matrix<T, kInputDim, 1>& u,
                           Eigen::Matrix<T, kTangentDim, kTangentDim>* F,
                           Eigen::Matrix<T, kTangentDim, kNoiseDim>* G) const {
    static_assert(ImuErrorDynamics<T>::kP == kDp && ImuErrorDynamics<T>::kTheta == kDq &&
                  ImuErrorDynamics<T>::kV == kDv && ImuErrorDynamics<T>::kBg == kDbg &&
                  ImuErrorDynamics<T>::kBa == kDba);
    const Eigen::Quaternion<T> q(z.template segment<4>(kQ));
    const ImuErrorDynamics<T> dynamics(q.toRotationMatrix(),
                                       u.template head<3>() - z.template segment<3>(kBg),
                                       u.template tail<3>() - z.template segment<3>(kBa));
    F->setZero();
    dynamics.Fill(F);
    G->setZero();
    dynamics.FillNoiseJacobian(G);
  }
};

static_assert(SystemModel<VisualInertialModel>);
static_assert(HasErrorStateJacobians<VisualInertialModel>);
static_assert(HasClosedFormLieDerivatives<VisualInertialModel>);

}  // namespace oat
