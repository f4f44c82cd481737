#pragma once

/// The information a stereo camera's landmarks carry about the visual-inertial error state
/// over one window, with the landmarks unknown and marginalised (docs/math.md §13).
///
/// Per window n and landmark j, O_j is the observability matrix of StereoLandmarkModel
/// (oat/model/stereo_landmark_model.h): the Lie derivatives of the four pixel coordinates,
/// orders 0 … r, differentiated with respect to the 24 tangent directions [δz (21), δℓ (3)].
/// With the window's weight W = coefficients ⊗ Λ (weights.h; Λ = I₄ / σ_px²) and a prior
/// σ_ℓ on each landmark, the landmark's joint information and its marginal on δz are
///
///     𝒥_j = O_jᵀ W O_j + diag(0₂₁, σ_ℓ⁻² I₃),
///     Ĩ_j = 𝒥_zz − 𝒥_zℓ 𝒥_ℓℓ⁻¹ 𝒥_ℓz                       (Schur complement)
///     I_n = Σ_j w_j Ĩ_j,  Σ_j w_j = N (landmarks per frame).
///
/// Which landmarks: not fixed positions but the distribution the simulated camera spawns
/// from (oat/sim/stereo_camera.h): a pixel uniform over the image and a depth uniform in
/// [min_depth, max_depth], in the left camera at the window start (and tracked for
/// track_length, below). The expectation
/// N E[Ĩ] over that distribution is taken by a tensor Gauss–Legendre rule with `grid`
/// nodes per axis (u, v, depth): M = grid³ representative landmarks of weight
/// N w_u w_v w_d / 8 (the weights on [−1, 1] sum to 2 per axis). Each landmark is seen over
/// its track (the coefficients' camera times) and marginalised at its end, so I_n does not
/// depend on the vehicle's position or on any other track: the interval-filter
/// approximation of SLAM inference (Frey et al., arXiv 1908.03790), which tracks no
/// landmark's uncertainty. Because the landmarks are placed relative to the camera, I_n
/// depends on the motion only through R_WI, v_W, ω̂ and â at the track's start.
///
/// O_j is written out: forward-mode jets over the 24 tangent directions through the Taylor
/// coefficients of the pixels (the landmark's position in the IMU frame,
/// d^(k) = Σ_m C(k, m) (−Ŵ)^{k−m} e^(m) with e^(0) = R_WIᵀ(ℓ − p), e^(1) = −R_WIᵀ v,
/// e^(2) = −â − R_WIᵀ g, e^(m) = −Ŵ^{m−2} â, then the camera frame and the perspective
/// division term by term); the tests hold it to the generic Taylor-mode computation on
/// StereoLandmarkModel. Gradients: Ō_j = 2 w_j W O_j Eᵀ Ī E with E = [I₂₁, −𝒥_zℓ 𝒥_ℓℓ⁻¹]
/// (the envelope identity of the Schur complement, as in metrics.h), contracted with O_j's
/// derivatives with respect to the motion by jets over the flat outputs.
///
/// The camera–IMU time offset t_d (LandmarkInformation's `time_offset`; docs/math.md §13.6):
/// a frame stamped t is taken at IMU time t + t_d, so the pixels are h(φ_{t+t_d}(z)) and,
/// at the nominal t_d = 0, ∂L^i/∂t_d = L^{i+1} = (∂L^i/∂δ) f: O gains the column
///
///     O_td = O_{p,θ,v} f,   f = [v_W; ω̂; R_WI â + g]   (the flow's tangent at the window start)
///
/// between δz and δℓ (O is then 4(r+1) × 25 over [δz, t_d, δℓ]), and I_n is 22 × 22: no
/// further Taylor order. O = A [B_z, B f, B_ℓ], so the adjoint passes B̄'s t_d column b̄ on
/// to B and f by hand (B̄_{p,θ,v} += b̄ fᵀ, f̄ = B_{p,θ,v}ᵀ b̄) and f̄ to the motion's jets once
/// per window: the jets are those of the model without t_d. In every
/// window [δz, t_d] = [−f, 1] is a null vector of I_n: within one window a time shift of the
/// images is a shift of the unknown state along its flow; t_d is learnt across windows, from
/// the change of f (E²LOG's sum) or through the IMU's propagation (the interval filter).

#include <Eigen/Core>
#include <array>
#include <vector>

#include "oat/common/archive.h"
#include "oat/common/jet.h"
#include "oat/sensor/calibration.h"

namespace oat {

/// The landmark distribution the camera sees, and how finely it is sampled.
struct LandmarkModelOptions {
  /// N: landmarks observed per frame (the simulator's camera.landmarks_per_frame).
  int per_frame = 400;
  /// The depth range [m] in which the simulator spawns landmarks (camera.min_depth, max_depth).
  double min_depth = 5.0;
  double max_depth = 7.0;
  /// Gauss–Legendre nodes per axis (u, v, depth): grid³ representative landmarks.
  int grid = 2;
  /// σ of each landmark's prior position [m]: broad, so that the landmark is learnt from
  /// the images.
  double prior_std = 100.0;
  /// L [s]: how long a landmark is tracked. Each window n starts a share of the N
  /// landmarks (H / L of them for E²LOG; for the interval filter, the window's camera frames
  /// over a track's, so that N landmarks are observed per frame on average), each seen at
  /// the camera times of [t̄_n, t̄_n + L) (up to the trajectory's end) and marginalised
  /// then; 0: L = H, each landmark lives one window. The default, 0.4 s, is the track length
  /// at which the prediction matches the MSCKF's σ (docs/decisions.md).
  double track_length = 0.4;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("per_frame", &per_frame, InRange{1, 100000});  // limits::kMaxLandmarksPerFrame
    a->Visit("min_depth", &min_depth, Positive());
    a->Visit("max_depth", &max_depth, Positive());
    a->Visit("grid", &grid, InRange{1, 5});
    a->Visit("prior_std", &prior_std, Positive());
    a->Visit("track_length", &track_length, InRange{0.0, 100.0});
  }
  /// Throws Error naming the first invalid field (also max_depth < min_depth).
  void Validate() const;
};

/// The motion at a window start that the landmark information depends on.
template <typename T>
struct LandmarkWindowState {
  Eigen::Matrix<T, 3, 3> R_WI;
  Eigen::Matrix<T, 3, 1> v_W;
  Eigen::Matrix<T, 3, 1> omega;  ///< ω̂ = ω_m − b_g (body)
  Eigen::Matrix<T, 3, 1> accel;  ///< â = a_m − b_a (specific force, body)
};

/// Jets over the flat outputs that shape a window start's motion: v, a, jerk, ψ, ψ̇ (the
/// landmark information does not depend on the position; oat/objective seeds them).
inline constexpr int kLandmarkJetSize = 11;
using LandmarkJet = Jet<double, kLandmarkJetSize>;

/// O of StereoLandmarkModel, 4(r+1) × 24, rows i·4 + output, for a landmark at `p_C` in the
/// left camera at the window start (so ℓ = p_WI + R_WI (R_IC p_C + p_IC)), nominal extrinsics
/// T_IC and zero nominal biases. T is double or LandmarkJet. Throws Error for an order outside
/// [0, 4] or a landmark not in front of the camera.
template <typename T>
Eigen::Matrix<T, Eigen::Dynamic, 24> LandmarkObservabilityMatrix(
    const LandmarkWindowState<T>& x, const Eigen::Vector3d& p_C, const sensor::RigidTransform& T_IC,
    const sensor::PinholeCamera& camera, double baseline, int order);

/// f = [v_W; ω̂; R_WI â + g]: the tangent of the constant-input flow at the window start in
/// the directions (δp, δθ, δv) (the biases, extrinsics and landmark do not move).
Eigen::Matrix<double, 9, 1> LandmarkFlowTangent(const LandmarkWindowState<double>& x);

/// O with the time offset t_d, 4(r+1) × 25 over [δz (21), t_d, δℓ (3)]: LandmarkObservability-
/// Matrix with the column O_{p,θ,v} f (the pixels' Lie derivatives L¹ … L^{r+1}) inserted at 21.
template <typename T>
Eigen::Matrix<T, Eigen::Dynamic, 25> LandmarkObservabilityMatrixWithTimeOffset(
    const LandmarkWindowState<T>& x, const Eigen::Vector3d& p_C, const sensor::RigidTransform& T_IC,
    const sensor::PinholeCamera& camera, double baseline, int order);

/// The representative landmarks: positions in the left camera and weights summing to N.
struct LandmarkSet {
  std::vector<Eigen::Vector3d> p_C;
  std::vector<double> weight;
};
/// The grid³ Gauss–Legendre landmarks of the options over the camera's image.
LandmarkSet RepresentativeLandmarks(const sensor::PinholeCamera& camera,
                                    const LandmarkModelOptions& options);

class LandmarkInformation {
 public:
  /// From the rig: camera intrinsics, baseline and pixel noise (> 0), and the nominal
  /// extrinsics T_IC_initial. Throws Error naming the field for an invalid one. The model
  /// plans with the pinhole approximation: both cameras with the left one's K, no lens
  /// distortion (a rig's distortion and right intrinsics are accepted and not modelled;
  /// docs/observability.md). With `time_offset`, the information is over [δz, t_d] (22,
  /// t_d last); without (the default), over δz (21), exactly as before t_d.
  LandmarkInformation(const sensor::Calibration& rig, const LandmarkModelOptions& options,
                      int order, bool time_offset = false);
  /// Replaces the landmarks (for the tests' exact N-landmark sums): each with weight 1 by
  /// default.
  void SetLandmarks(LandmarkSet landmarks);

  /// I_n (state_dim() square) for the window's coefficients ((r+1) square:
  /// E2logCoefficients or IntervalCoefficients of weights.h).
  Eigen::MatrixXd Window(const LandmarkWindowState<double>& x,
                         const Eigen::MatrixXd& coefficients) const;
  /// Σ_p ⟨Ī, ∂I_n/∂x_p⟩ for the variables the jets of `x` carry, Ī symmetric state_dim()
  /// square (Error otherwise).
  std::array<double, kLandmarkJetSize> Adjoint(const LandmarkWindowState<LandmarkJet>& x,
                                               const Eigen::MatrixXd& coefficients,
                                               const Eigen::MatrixXd& I_bar) const;

  const LandmarkSet& landmarks() const { return landmarks_; }
  int order() const { return order_; }
  bool time_offset() const { return time_offset_; }
  /// 21, or 22 with the time offset.
  int state_dim() const { return time_offset_ ? 22 : 21; }

 private:
  sensor::PinholeCamera camera_;
  double baseline_ = 0.0;
  double pixel_information_ = 0.0;  // 1 / σ_px²
  double prior_information_ = 0.0;  // 1 / σ_ℓ²
  sensor::RigidTransform T_IC_;
  int order_ = 2;
  bool time_offset_ = false;
  LandmarkSet landmarks_;

  template <int kStateDim>
  Eigen::MatrixXd WindowOf(const LandmarkWindowState<double>& x,
                           const Eigen::MatrixXd& coefficients) const;
  template <int kStateDim>
  std::array<double, kLandmarkJetSize> AdjointOf(const LandmarkWindowState<LandmarkJet>& x,
                                                 const Eigen::MatrixXd& coefficients,
                                                 const Eigen::MatrixXd& I_bar) const;
};

}  // namespace oat
