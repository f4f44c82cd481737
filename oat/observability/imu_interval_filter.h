#pragma once

/// The interval information filter of information.h for the visual-inertial error state,
/// in information form with fixed-size matrices and the structure of the IMU error
/// dynamics (oat/model/imu_error_dynamics.h; docs/math.md §5):
///
/// - the window transition Φ_n differs from the identity only in its rows p, θ, v over the
///   IMU columns (a 9 × 15 block T_n), so Φ_n⁻¹ needs one 9 × 9 LU and congruences with
///   Φ_n touch 15 of the 21 rows;
/// - the noise G Q_c Gᵀ is diagonal with 12 non-zero entries s_k (θ, v, b_g, b_a), so the
///   noise injection P⁺ = B⁻¹ + H Φ S Φᵀ = B⁻¹ + E Eᵀ, E = √H Φ S^{1/2} (21 × 12), is a
///   rank-12 update of the information by Woodbury:
///
///       M = I₁₂ + Eᵀ B E,   (P⁺)⁻¹ = B − B E M⁻¹ Eᵀ B,
///       Y = (P⁺)⁻¹ + Oᵀ W2 O,   B_{n+1} = Φ⁻ᵀ Y Φ⁻¹.
///
/// W2 is factored once per window, W2 = Lᵀ L (pivoted LDLᵀ), so Oᵀ W2 O = (L O)ᵀ (L O). The
/// one matrix factorised per window is M, which is ≥ I and so always well conditioned;
/// neither P⁺ nor Y is inverted, and no 21 × 21 inverse is formed (the covariance-form
/// StochasticInformation of information.h inverts both; it is kept as the reference and
/// the two agree to rounding, oat/objective's tests). The adjoint, for exact gradients:
///
///     Ȳ = Φ⁻¹ B̄_{n+1} Φ⁻ᵀ,   Φ̄ = −2 B_{n+1} B̄_{n+1} Φ⁻ᵀ + √H Ē S^{1/2}ᵀ,   Ō = 2 W2 O Ȳ,
///     Ē = −2 (P⁺)⁻¹ Ȳ B E M⁻¹,   B̄_n = Gᵀ Ȳ G  with  G = (P⁺)⁻¹ B⁻¹ = I − B E M⁻¹ Eᵀ.

#include <Eigen/Core>
#include <vector>

#include "oat/observability/visual_inertial_observability.h"

namespace oat {

class ImuIntervalFilter {
 public:
  static constexpr int kN = VisualInertialModel::kTangentDim;  // 21; the state is 22 with t_d
  static constexpr int kImu = 15;                              // p, θ, v, b_g, b_a
  static constexpr int kMoving = 9;                            // p, θ, v
  static constexpr int kNoise = 12;                            // θ, v, b_g, b_a
  /// Every matrix of the recursion, sized at run time within a fixed capacity: no heap, and
  /// one instantiation of each product for the compiler (fixed sizes cost ~1 min per build).
  using Dense = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0,
                              VisualInertialModel::kOutputDim*(kMaxLieOrder + 1),
                              VisualInertialModel::kOutputDim*(kMaxLieOrder + 1)>;
  using Matrix = Dense;                                     ///< n × n information matrices
  using Transition = Eigen::Matrix<double, kMoving, kImu>;  ///< rows p, θ, v of Φ_n
  using O = VisualInertialO<double>;

  /// One window: its transition block T_n and observability matrix O_n, and optionally an
  /// information increment I_n (n × n, empty if none) added to Y with Oᵀ W2 O:
  /// Y = (P⁺)⁻¹ + Oᵀ W2 O + I_n. A window whose W2 is empty (0 × 0) has no O term (O_n with
  /// 0 rows); the landmark model (landmark_information.h) gives its information this way.
  struct Window {
    Transition T;
    O O_n;
    Dense information;
  };

  /// `prior_sigma`: the n σ of P_0 (B_0 = P_0⁻¹), n = 21, or 22 with the camera–IMU time
  /// offset t_d last (a state no IMU step moves or perturbs: its rows of Φ_n are the
  /// identity's, of G zero); `noise`: the diagonal of G Q_c Gᵀ over
  /// the IMU error state (its p entries must be 0); `window`: H [s]; `W2`: each window's
  /// interval weight, m(r+1) square (or 0 × 0: no O term). Throws Error for a non-positive σ or a
  /// negative noise.
  ImuIntervalFilter(const Eigen::VectorXd& prior_sigma, const Eigen::Matrix<double, kImu, 1>& noise,
                    double window, std::vector<Eigen::MatrixXd> W2);

  /// What Backward() needs of the forward pass, one entry per window.
  struct Step {
    Dense Psi;     ///< the structured 9 × 15 block of Φ⁻¹
    Dense E;       ///< √H Φ S^{1/2}, n × 12
    Dense BEMinv;  ///< B E M⁻¹, 21 × 12
    Dense B_plus;  ///< (P⁺)⁻¹
    Dense B_next;  ///< B_{n+1}
  };
  using Tape = std::vector<Step>;

  /// B_Ξ = B_N over `windows` (as many as W2 was given). `history`, if given, receives
  /// B_1 … B_N; `tape`, if given, what Backward() needs. Throws Error if a transition is
  /// singular or an entry is not finite.
  Matrix Information(const std::vector<Window>& windows,
                     std::vector<Eigen::MatrixXd>* history = nullptr, Tape* tape = nullptr) const;

  /// Given B̄ = ∂J/∂B_Ξ and the tape of Information() on the same windows, the gradients
  /// of J with respect to each T_n, O_n and I_n (Ī_n = Ȳ_n, symmetric).
  struct Adjoint {
    std::vector<Transition> T;
    std::vector<O> O_n;
    std::vector<Dense> information;
  };
  /// Fills *adjoint, reusing its storage (the planners call this at every iterate).
  void Backward(const std::vector<Window>& windows, const Tape& tape, const Matrix& B_bar,
                Adjoint* adjoint) const;

 private:
  int n_ = kN;  // the state's tangent dimension, 21 or 22
  Dense B0_;
  Eigen::Matrix<double, kNoise, 1> sqrt_noise_;  // √(H s_k), k = 3 … 14
  std::vector<Dense> W2_factor_;                 // L with W2 = Lᵀ L, one per window
};

}  // namespace oat
