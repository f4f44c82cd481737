#pragma once

/// The visual-inertial error-state dynamics: the one definition of the continuous-time
/// Jacobians F and G that the observability model, the planners' stochastic objective and
/// the filters' propagator all use (docs/math.md §5, §10).
///
/// Over the IMU error state δx = [δp, δθ, δv, δb_g, δb_a] (right perturbations,
/// q ⊞ δθ = q ⊗ Exp(δθ)) with the noise w = [n_g, n_a, n_bg, n_ba], at the attitude R = R_WI
/// and the bias-corrected input ω̂ = ω_m − b_g, â = a_m − b_a:
///
///     δṗ = δv
///     δθ̇ = −[ω̂]× δθ − δb_g − n_g
///     δv̇ = −R [â]× δθ − R δb_a − R n_a
///     δḃ_g = n_bg,  δḃ_a = n_ba
///
/// so F has five non-zero 3 × 3 blocks, F_pv = I, F_θθ = −[ω̂]×, F_θbg = −I, F_vθ = −R [â]×
/// and F_vba = −R, and G has four, G_θ,ng = −I, G_v,na = −R, G_bg,nbg = I, G_ba,nba = I. The
/// extrinsics are constant: their rows of F and G are zero. With isotropic noise densities
/// Q_c = diag(σ_g² I, σ_a² I, σ_bg² I, σ_ba² I), G Q_c Gᵀ = diag(0, σ_g² I, σ_a² I, σ_bg² I,
/// σ_ba² I) does not depend on the attitude (R Rᵀ = I).
///
/// Templated on the scalar so that jets pass through it (the planners differentiate F with
/// respect to the trajectory).
///
///     const oat::ImuErrorDynamics<double> F(R_WI, omega_hat, accel_hat);
///     const Eigen::Matrix<double, 15, 15> dense = F.Dense();

#include <Eigen/Core>

#include "oat/common/so3.h"
#include "oat/sensor/calibration.h"

namespace oat {

template <typename T>
class ImuErrorDynamics {
 public:
  static constexpr int kDim = 15;       ///< the IMU error state
  static constexpr int kNoiseDim = 12;  ///< [n_g, n_a, n_bg, n_ba]
  /// Offsets of the blocks of the IMU error state.
  static constexpr int kP = 0, kTheta = 3, kV = 6, kBg = 9, kBa = 12;
  /// Rows p, θ, v: the only rows of F that are not zero.
  static constexpr int kMovingRows = 9;

  using Mat3 = Eigen::Matrix<T, 3, 3>;
  using Vec3 = Eigen::Matrix<T, 3, 1>;

  ImuErrorDynamics(const Mat3& R_WI, const Vec3& omega_hat, const Vec3& accel_hat)
      : R_(R_WI), W_(Skew<T>(omega_hat)), M_(R_WI * Skew<T>(accel_hat)) {}

  /// The blocks of F that depend on the state and input; F_pv = I and F_θbg = −I are
  /// constant.
  Mat3 F_theta_theta() const { return -W_; }
  Mat3 F_v_theta() const { return -M_; }
  Mat3 F_v_ba() const { return -R_; }
  /// W = [ω̂]× and M = R [â]×, of which F_θθ = −W and F_vθ = −M.
  const Mat3& W() const { return W_; }
  const Mat3& M() const { return M_; }
  const Mat3& R() const { return R_; }

  /// F (15 × 15).
  Eigen::Matrix<T, kDim, kDim> Dense() const {
    Eigen::Matrix<T, kDim, kDim> F = Eigen::Matrix<T, kDim, kDim>::Zero();
    Fill(&F);
    return F;
  }

  /// Writes F into the top-left 15 × 15 block of `F`, whose other entries are left alone.
  template <typename Derived>
  void Fill(Eigen::MatrixBase<Derived>* F) const {
    const Mat3 I = Mat3::Identity();
    F->template block<3, 3>(kP, kV) = I;
    F->template block<3, 3>(kTheta, kTheta) = -W_;
    F->template block<3, 3>(kTheta, kBg) = -I;
    F->template block<3, 3>(kV, kTheta) = -M_;
    F->template block<3, 3>(kV, kBa) = -R_;
  }

  /// Writes G into the top-left 15 × 12 block of `G`, whose other entries are left alone.
  template <typename Derived>
  void FillNoiseJacobian(Eigen::MatrixBase<Derived>* G) const {
    const Mat3 I = Mat3::Identity();
    G->template block<3, 3>(kTheta, 0) = -I;
    G->template block<3, 3>(kV, 3) = -R_;
    G->template block<3, 3>(kBg, 6) = I;
    G->template block<3, 3>(kBa, 9) = I;
  }

  /// One Euler step of a transition product, Φ ← (I + Δt F) Φ, stored as the rows p, θ, v of
  /// Φ over the IMU columns (9 × 15). Rows b_g and b_a of Φ stay those of the identity
  /// because F's are zero, so they are implied, and the extrinsic columns of Φ are those of
  /// the identity because F's are zero. So are Φ's p columns (F has no p column), which the
  /// step therefore leaves alone: Φ must be such a product (the identity, or steps from it).
  void EulerStep(T dt, Eigen::Matrix<T, kMovingRows, kDim>* Phi) const {
    // In such a product the p columns are those of the identity (F has no p column), and the
    // θ rows vanish in the v and b_a columns (F_θv = F_θba = 0), where the θ and v rows
    // therefore do not change: only the θ and b_g columns need the 3 × 3 products.
    for (int c = 3; c < kDim; ++c) {
      Phi->template block<3, 1>(kP, c) += dt * Phi->template block<3, 1>(kV, c);
    }
    for (const int c : {3, 4, 5, kBg, kBg + 1, kBg + 2}) {
      const Vec3 theta = Phi->template block<3, 1>(kTheta, c);
      Phi->template block<3, 1>(kTheta, c) -= dt * (W_ * theta);
      Phi->template block<3, 1>(kV, c) -= dt * (M_ * theta);
    }
    Phi->template block<3, 3>(kTheta, kBg) -= dt * Mat3::Identity();
    Phi->template block<3, 3>(kV, kBa) -= dt * R_;
  }

  /// The adjoint of EulerStep on the moving rows: Λ ← (I + Δt F)ᵀ Λ restricted to the rows
  /// p, θ, v of Λ (the rows b_g, b_a of Λ are never read by the callers). F_θθᵀ = W because
  /// W is skew.
  template <int Cols>
  void EulerStepTranspose(T dt, Eigen::Matrix<T, kMovingRows, Cols>* Lambda) const {
    const Eigen::Matrix<T, 3, Cols> L_p = Lambda->template middleRows<3>(kP);
    const Eigen::Matrix<T, 3, Cols> L_theta = Lambda->template middleRows<3>(kTheta);
    const Eigen::Matrix<T, 3, Cols> L_v = Lambda->template middleRows<3>(kV);
    // Coefficient-based products: at these sizes Eigen would otherwise pick its blocked GEMM.
    Lambda->template middleRows<3>(kTheta) +=
        dt * (W_.lazyProduct(L_theta) - M_.transpose().lazyProduct(L_v));
    Lambda->template middleRows<3>(kV) += dt * L_p;
  }

  /// ⟨Ā, F⟩ over F's varying blocks, Σ ⟨Ā_θθ, F_θθ⟩ + ⟨Ā_vθ, F_vθ⟩ + ⟨Ā_vba, F_vba⟩: with T
  /// a jet, its derivative is that of ⟨Ā, F⟩ for a constant Ā (the constant blocks of F
  /// contribute nothing).
  T InnerProductWithVaryingBlocks(const Eigen::Matrix3d& A_theta_theta,
                                  const Eigen::Matrix3d& A_v_theta,
                                  const Eigen::Matrix3d& A_v_ba) const {
    T sum(0.0);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        sum = sum - A_theta_theta(r, c) * W_(r, c) - A_v_theta(r, c) * M_(r, c) -
              A_v_ba(r, c) * R_(r, c);
      }
    }
    return sum;
  }

 private:
  Mat3 R_;
  Mat3 W_;
  Mat3 M_;
};

/// The diagonal of G Q_c Gᵀ over the IMU error state (15), from the rig's IMU noise
/// densities, each scaled by `scale`² (the filter's noise_scale; 1 for the planners).
inline Eigen::Matrix<double, 15, 1> ImuNoiseIntensity(const sensor::ImuNoise& noise,
                                                      double scale = 1.0) {
  const double s2 = scale * scale;
  Eigen::Matrix<double, 15, 1> q = Eigen::Matrix<double, 15, 1>::Zero();
  q.segment<3>(ImuErrorDynamics<double>::kTheta)
      .setConstant(s2 * noise.gyro_noise_density * noise.gyro_noise_density);
  q.segment<3>(ImuErrorDynamics<double>::kV)
      .setConstant(s2 * noise.accel_noise_density * noise.accel_noise_density);
  q.segment<3>(ImuErrorDynamics<double>::kBg)
      .setConstant(s2 * noise.gyro_random_walk * noise.gyro_random_walk);
  q.segment<3>(ImuErrorDynamics<double>::kBa)
      .setConstant(s2 * noise.accel_random_walk * noise.accel_random_walk);
  return q;
}

}  // namespace oat
