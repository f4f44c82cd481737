#pragma once

/// Lie derivatives and the observability matrix of the paper's visual-inertial model
/// (oat/model/visual_inertial_model.h) for double states, compiled once, in the library.
///
/// These are the costliest templates OAT has to compile: ObservabilityMatrix carries a Jet
/// per tangent direction through the Taylor-mode Lie derivatives of every order 0 … 4.
/// Including this header instead of instantiating them again saves 10–20 s of compile time
/// in each translation unit that uses them (docs/building.md); the results are the same.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "oat/common/so3.h"
#include "oat/model/visual_inertial_model.h"
#include "oat/observability/lie_derivatives.h"
#include "oat/observability/observability_matrix.h"

namespace oat {

extern template void LieDerivatives<VisualInertialModel, double>(
    const VisualInertialModel& model, const Eigen::Matrix<double, 23, 1>& z,
    const Eigen::Matrix<double, 6, 1>& u, int order, LieMethod method,
    LieMatrix<VisualInertialModel, double>* L);

extern template Eigen::MatrixXd ObservabilityMatrix<VisualInertialModel, double>(
    const VisualInertialModel& model, const Eigen::Matrix<double, 23, 1>& z,
    const Eigen::Matrix<double, 6, 1>& u, int order, const std::vector<int>& columns,
    LieMethod method);

/// The observability matrix of the visual-inertial model in closed form: the Jacobian of
/// the closed-form Lie derivatives of visual_inertial_model.h with respect to the right
/// perturbations of manifold.h, written out (docs/math.md §2). With Ŵ = [ω̂]×, the unit
/// pure quaternions e_k, w = (0, ω̂/2), X_i = Ŵ^i p_IC + [i ≥ 2] Ŵ^{i−2} â and
/// D_i(x) = ∂(Ŵ^i x)/∂ω̂ = −[Ŵ^{i−1} x]× + Ŵ D_{i−1}(x), D_0 = 0, the rows of order i are
///
///     position  ∂/∂δp = [i = 0] I,  ∂/∂δθ = −R [X_i]×,  ∂/∂δv = [i = 1] I,
///               ∂/∂δb_g = −R (D_i(p_IC) + [i ≥ 2] D_{i−2}(â)),
///               ∂/∂δb_a = −[i ≥ 2] R Ŵ^{i−2},  ∂/∂δp_IC = R Ŵ^i,  ∂/∂δθ_IC = 0;
///     attitude  ∂/∂δθ_k = q ⊗ ½e_k ⊗ w^i ⊗ q_IC,  ∂/∂δb_g,k = −q ⊗ ∂(w^i)/∂ω̂_k ⊗ q_IC,
///               ∂/∂δθ_IC,k = q ⊗ w^i ⊗ q_IC ⊗ ½e_k,  the rest 0,
///
/// with ∂(w^i)/∂ω̂_k = ∂(w^{i−1})/∂ω̂_k ⊗ w + w^{i−1} ⊗ ½e_k. It equals ObservabilityMatrix()
/// (forward-mode jets through the Lie derivatives) to rounding, at a fraction of the cost,
/// and its scalar T may be a Jet carrying derivatives with respect to the inputs: this is
/// what the planners' gradients use (oat/objective). Rows are i·7 + output, as there.
/// `blocks` selects the tangent blocks to fill (bit b for the block at tangent offset 3b:
/// p_WI, θ_WI, v_W, b_g, b_a, p_IC, θ_IC); the others are left zero and cost nothing.
///
/// Bit 7 (kTimeOffsetBit) adds a 22nd column, the camera–IMU time offset t_d: with a frame
/// stamped t taken at IMU time t + t_d, the measurement is h(φ_{t_d}(z)), linearised at the
/// nominal t_d = 0, so the order-i rows of its column are ∂L^i/∂t_d = L^{i+1}:
///
///     position  R Ŵ^{i+1} p_IC + [i = 0] v + [i = 1] (g_W + R â) + [i ≥ 2] R Ŵ^{i−1} â,
///     attitude  q ⊗ w^{i+1} ⊗ q_IC,
///
/// (∂h/∂t_d = L¹ = (v + R Ŵ p_IC, q ⊗ w ⊗ q_IC), the camera's velocity). It needs the
/// velocity `v_W`, the one quantity the other columns do not; without the bit O has 21
/// columns and is computed exactly as before.
template <typename T>
using VisualInertialO = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, 0,
                                      VisualInertialModel::kOutputDim*(kMaxLieOrder + 1),
                                      VisualInertialModel::kTangentDimWithTimeOffset>;
/// The `blocks` bit of the t_d column.
inline constexpr unsigned kTimeOffsetBit = 1u << 7;

template <typename T>
VisualInertialO<T> VisualInertialObservabilityMatrix(
    const Eigen::Matrix<T, 3, 3>& R, const Eigen::Quaternion<T>& q,
    const Eigen::Matrix<T, 3, 1>& omega_hat, const Eigen::Matrix<T, 3, 1>& accel_hat,
    const Eigen::Vector3d& p_IC, const Eigen::Quaterniond& q_IC, int order, unsigned blocks = 0x7F,
    const Eigen::Matrix<T, 3, 1>* v_W = nullptr) {
  using Vi = VisualInertialModel;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  using Quat = Eigen::Quaternion<T>;
  if (order < 0 || order > kMaxLieOrder) {
    ThrowFieldError("order", order, "Lie derivative order must be in [0, 4]");
  }
  const bool td = (blocks & kTimeOffsetBit) != 0;
  if (td && v_W == nullptr) {
    throw Error("VisualInertialObservabilityMatrix: the t_d column needs the velocity v_W");
  }
  const auto pure = [](const Vec3& v) { return Quat(T(0), v(0), v(1), v(2)); };
  // p ⊗ ½e_k = ½ (−p_k, p_w e_k + p_vec × e_k): a signed permutation, no products.
  const auto times_half_unit = [](const Quat& p, int k) {
    const T h(0.5);
    switch (k) {
      case 0:
        return Quat(-h * p.x(), h * p.w(), h * p.z(), -h * p.y());
      case 1:
        return Quat(-h * p.y(), -h * p.z(), h * p.w(), h * p.x());
      default:
        return Quat(-h * p.z(), h * p.y(), -h * p.x(), h * p.w());
    }
  };
  const Quat qc(T(q_IC.w()), T(q_IC.x()), T(q_IC.y()), T(q_IC.z()));
  const Vec3 pc = p_IC.cast<T>();
  const Mat3 W = Skew<T>(omega_hat);
  const Quat w = pure(T(0.5) * omega_hat);

  VisualInertialO<T> O(Vi::kOutputDim * (order + 1),
                       td ? Vi::kTangentDimWithTimeOffset : Vi::kTangentDim);
  O.setConstant(T(0.0));
  // Running quantities of order i.
  Vec3 Wp = pc;                       // Ŵ^i p_IC
  Mat3 D_p = Mat3::Constant(T(0));    // D_i(p_IC)
  Vec3 Wa = accel_hat;                // Ŵ^{i−2} â (from i = 2)
  Mat3 D_a = Mat3::Constant(T(0));    // D_{i−2}(â)
  Mat3 W_a_power = Mat3::Identity();  // Ŵ^{i−2} (from i = 2)
  Mat3 W_p_power = Mat3::Identity();  // Ŵ^i
  Quat w_i(T(1), T(0), T(0), T(0));   // w^i
  std::array<Quat, 3> dw_i;           // ∂(w^i)/∂ω̂_k
  for (int k = 0; k < 3; ++k) dw_i[k] = Quat(T(0), T(0), T(0), T(0));
  const auto wanted = [blocks](int tangent_offset) {
    return ((blocks >> (tangent_offset / 3)) & 1u) != 0;
  };
  const bool theta = wanted(Vi::kDq), bg = wanted(Vi::kDbg), ba = wanted(Vi::kDba);
  const bool pic = wanted(Vi::kDpic), qic = wanted(Vi::kDqic);
  for (int i = 0; i <= order; ++i) {
    const int row = i * Vi::kOutputDim;
    // Position rows.
    if (i == 0 && wanted(Vi::kDp)) O.template block<3, 3>(row, Vi::kDp).setIdentity();
    if (i == 1 && wanted(Vi::kDv)) O.template block<3, 3>(row, Vi::kDv).setIdentity();
    if (i >= 2 && ba) O.template block<3, 3>(row, Vi::kDba) = -(R * W_a_power);
    if (theta) {
      const Vec3 X = i >= 2 ? Vec3(Wp + Wa) : Wp;
      O.template block<3, 3>(row, Vi::kDq) = -(R * Skew<T>(X));
    }
    if (bg) {
      const Mat3 D = i >= 2 ? Mat3(D_p + D_a) : D_p;
      O.template block<3, 3>(row, Vi::kDbg) = -(R * D);
    }
    if (pic) O.template block<3, 3>(row, Vi::kDpic) = R * W_p_power;
    // Attitude rows.
    if (theta || qic) {
      const Quat tail = w_i * qc;  // w^i ⊗ q_IC
      const Quat full = q * tail;  // q ⊗ w^i ⊗ q_IC
      for (int k = 0; k < 3; ++k) {
        if (theta) {
          O.template block<4, 1>(row + 3, Vi::kDq + k) = (times_half_unit(q, k) * tail).coeffs();
        }
        if (qic) O.template block<4, 1>(row + 3, Vi::kDqic + k) = times_half_unit(full, k).coeffs();
      }
    }
    if (bg) {
      for (int k = 0; k < 3; ++k) {
        O.template block<4, 1>(row + 3, Vi::kDbg + k) = -(q * dw_i[k] * qc).coeffs();
      }
    }
    if (td) {  // L^{i+1}, from the running quantities of order i
      Vec3 position = R * omega_hat.cross(Wp);
      if (i == 0) position += *v_W;
      if (i == 1) position += R * Wa + GravityW().cast<T>();
      if (i >= 2) position += R * omega_hat.cross(Wa);
      O.template block<3, 1>(row, Vi::kDtd) = position;
      O.template block<4, 1>(row + 3, Vi::kDtd) = (q * (w_i * w) * qc).coeffs();
    }
    if (i == order) break;
    // Advance to order i + 1.
    if (i >= 2) {
      if (bg) D_a = -Skew<T>(Wa) + W * D_a;
      Wa = omega_hat.cross(Wa);
      if (ba) W_a_power = W * W_a_power;
    }
    if (bg) D_p = -Skew<T>(Wp) + W * D_p;
    Wp = omega_hat.cross(Wp);
    if (pic) W_p_power = W * W_p_power;
    if (bg) {
      for (int k = 0; k < 3; ++k) {
        dw_i[k] =
            Quat(Eigen::Matrix<T, 4, 1>((dw_i[k] * w).coeffs() + times_half_unit(w_i, k).coeffs()));
      }
    }
    w_i = w_i * w;
  }
  return O;
}

}  // namespace oat
