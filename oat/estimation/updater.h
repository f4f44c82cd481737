#pragma once

/// The MSCKF feature update (Mourikis & Roumeliotis 2007; OpenVINS' UpdaterMSCKF), as a
/// chain of named steps that MsckfUpdater::Update runs and that are tested one by one
/// (docs/estimation.md, "Update"). For each feature track (its pixels in the clones of the
/// window, from both cameras):
///
/// 0. FindTrackSpan: the clones the track's observations fall in; a track spanning fewer
///    than min_track_clones is not used.
/// 1. Triangulate p_W from the current clone and extrinsic estimates (triangulation.h).
/// 2. FeatureJacobian: stack, per observation j (clone i, camera c), the whitened
///    reprojection residual r_j = W_j (z_j − π(p_Cj)), W_j = 1/σ_j or the 2 × 2 whitening
///    of a distorted lens's pixel (feature_model.h), with the Jacobians of
///    ProjectPoint, evaluated at the clones' first estimates with FEJ:
///    r ≈ H_x δx + H_f δp_W + n,  n ~ N(0, I). Camera c's pose is T_WC = T_WI · T_IC · T_C0C1^c
///    with T_C0C1 = ((baseline, 0, 0), I).
/// 3. ProjectedChi2 and Chi2Gate, the Mahalanobis gate: accept iff
///    r_oᵀ (H_o P H_oᵀ + I)⁻¹ r_o ≤ chi2_multiplier · χ²_{chi2_confidence}(2n − 3), for the
///    projected system of step 4. It is evaluated before the projection, from the
///    block-sparse H_x (each row pair touches one clone and the extrinsic): with
///    S = H_x P H_xᵀ + I and u = H_fᵀ S⁻¹ r,
///    r_oᵀ (H_o P H_oᵀ + I)⁻¹ r_o = rᵀ S⁻¹ r − uᵀ (H_fᵀ S⁻¹ H_f)⁻¹ u, since
///    Q₂ (Q₂ᵀ S Q₂)⁻¹ Q₂ᵀ = S⁻¹ − S⁻¹ H_f (H_fᵀ S⁻¹ H_f)⁻¹ H_fᵀ S⁻¹ for Q₂ spanning the left
///    null space of H_f — a quarter of the cost of forming the dense H_o P H_oᵀ.
/// 4. NullspaceProjectTransposed: project onto the left null space of H_f in place with
///    Givens rotations (Qᵀ H_f = [R; 0]): rows 3 … 2n−1 of Qᵀ [H_x r] are
///    r_o = H_o δx + n_o, still with unit noise, independent of δp_W.
/// 5. Compress the accepted features' (H_o, r_o), stacked over the update-active range
///    [15, dim) (extrinsic, t_d and clones), to the information they carry, J = H_oᵀH_o and
///    g = H_oᵀr_o (= RᵀR and Rᵀr̃ for the R factor of the stack's QR):
///    - kNormalEquations (default), AccumulateNormalEquations: J and g feature by feature,
///      never forming the stack, from H_oᵀH_o = H_xᵀH_x − (Q₁ᵀH_x)ᵀ(Q₁ᵀH_x) (Qᵀ is
///      orthogonal), where H_xᵀH_x is block-sparse and Q₁ᵀH_x are the top 3 rotated rows
///      of step 4;
///    - kGivensQr, AccumulateGivensQr then QrInformation: every projected row appended to
///      a running upper-triangular R (the classic MSCKF QR compression, by Givens
///      rotations), then J = RᵀR, g = Rᵀr̃.
///    Both give the same update to rounding (tested). A pixel does not depend on t_d
///    directly: t_d enters through the clones, each the pose at its frame's stamp + t̂_d
///    with t_d's Jacobian in its covariance (State::AugmentClone), so t_d's column of H_o
///    is zero and the update corrects it through its correlation with the clones.
/// 6. InformationEkfUpdate: one EKF update, in information form relative to the prior,
///    so that the squared conditioning of J is never factorised.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "oat/estimation/state.h"
#include "oat/estimation/triangulation.h"
#include "oat/sensor/calibration.h"

namespace oat::estimation {

enum class UpdateCompression {
  kNormalEquations,  ///< default, the cheapest
  kGivensQr,         ///< the classic MSCKF QR compression, row by row (slower; a reference)
};

}  // namespace oat::estimation

template <>
struct oat::EnumNames<oat::estimation::UpdateCompression> {
  static constexpr std::array<std::pair<estimation::UpdateCompression, std::string_view>, 2>
      kValues{{{estimation::UpdateCompression::kNormalEquations, "normal_equations"},
               {estimation::UpdateCompression::kGivensQr, "givens_qr"}}};
};

namespace oat::estimation {

struct UpdaterOptions {
  /// The gate's probability: a correct feature is rejected with 1 − this.
  double chi2_confidence = 0.95;
  /// Factor on the gate's threshold (1 = the exact χ² quantile).
  double chi2_multiplier = 1.0;
  /// Fewest distinct clones a track must span to be used (two: a single clone's stereo
  /// pair constrains only the known baseline).
  int min_track_clones = 2;
  UpdateCompression compression = UpdateCompression::kNormalEquations;
  TriangulationOptions triangulation;

  /// Throws Error naming the field.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("chi2_confidence", &chi2_confidence);
    a->Visit("chi2_multiplier", &chi2_multiplier);
    a->Visit("min_track_clones", &min_track_clones);
    a->Visit("compression", &compression);
    a->Visit("triangulation", &triangulation);
  }
  void Validate(const std::string& prefix = "") const;
};

/// One pixel of a track: the frame (= clone) it was seen in, by which camera, the ideal
/// pixel of the left camera's K (feature_model.h) and its whitening: W (WᵀW = Σ⁻¹) when
/// given, else 1/σ_i [1/px].
struct TrackObservation {
  std::uint64_t frame = 0;
  int camera = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double inverse_sigma = 1.0;
  std::optional<Eigen::Matrix2d> whitening = std::nullopt;
  /// [s] δ = r t_r, the time of the pixel's row r after the frame's first (rolling_shutter;
  /// 0: taken at the clone's time).
  double row_time = 0.0;
};

struct FeatureTrack {
  std::uint64_t id = 0;
  std::vector<TrackObservation> observations;  ///< in frame order
};

/// Jacobians of the pixel π(p_C) with respect to the clone (δp_WI, δθ_WI), the extrinsic
/// (δp_IC, δθ_IC) and the point p_W.
struct ReprojectionJacobians {
  Eigen::Matrix<double, 2, 6> clone;
  Eigen::Matrix<double, 2, 6> extrinsic;
  Eigen::Matrix<double, 2, 3> point;
};

/// The pixel of p_W in camera `camera` (0 left, 1 right) of the IMU pose (p_WI, R_WI):
///
///     p_I = R_WIᵀ (p_W − p_WI),  p_C0 = R_ICᵀ (p_I − p_IC),  p_C1 = p_C0 − (b, 0, 0),
///     ∂π/∂p_W = Π R_ICᵀ R_WIᵀ,  ∂π/∂p_WI = −Π R_ICᵀ R_WIᵀ,  ∂π/∂δθ_WI = Π R_ICᵀ [p_I]×,
///     ∂π/∂p_IC = −Π R_ICᵀ,  ∂π/∂δθ_IC = Π [p_C0]×,
///
/// Π = ∂π/∂p_C = [fx/z 0 −fx x/z²; 0 fy/z −fy y/z²]. Returns false (and leaves the outputs)
/// if the point is not in front of the camera.
bool ProjectPoint(const sensor::PinholeCamera& camera, double baseline, int camera_index,
                  const Eigen::Vector3d& p_WI, const Eigen::Matrix3d& R_WI,
                  const Eigen::Vector3d& p_IC, const Eigen::Matrix3d& R_IC,
                  const Eigen::Vector3d& p_W, Eigen::Vector2d* pixel,
                  ReprojectionJacobians* jacobians = nullptr);

/// In place, rotates the rows of [H_f | H_x | r] by Givens rotations until H_f is upper
/// triangular (Qᵀ H_f = [R; 0]); rows H_f.cols() … of H_x and r are then the left-nullspace
/// projection. H_f has at most 3 columns.
void NullspaceProject(Eigen::Ref<Eigen::MatrixXd> H_f, Eigen::Ref<Eigen::MatrixXd> H_x,
                      Eigen::Ref<Eigen::VectorXd> r);
/// The same on the transposed system A = [H_f H_x r]ᵀ (its first `feature_columns` rows are
/// H_fᵀ), rotating columns — contiguous in memory, which is what the updater uses.
void NullspaceProjectTransposed(Eigen::Ref<Eigen::MatrixXd> A, int feature_columns = 3);

/// The EKF update for z = H δx_a + n, n ~ N(0, I), on the state columns
/// [offset, offset + H.cols()): K = P_:a Hᵀ (H P_aa Hᵀ + I)⁻¹, x ← x ⊞ K r,
/// P ← P − K H P_a: (the symmetric form), computed as InformationEkfUpdate(HᵀH, Hᵀr).
/// Returns false and leaves the state untouched if the result is not finite or has a
/// negative variance (or P_aa is not positive definite).
bool WhitenedEkfUpdate(const Eigen::MatrixXd& H, const Eigen::VectorXd& r, int offset,
                       State* state);

/// The Mahalanobis distance rᵀ (H P_aa Hᵀ + I)⁻¹ r of a whitened residual on the state
/// columns [offset, offset + H.cols()) (infinity if that matrix is not positive definite).
double WhitenedChi2(const Eigen::MatrixXd& H, const Eigen::VectorXd& r, int offset,
                    const State& state);

/// The same update from the normal equations J = HᵀH, g = Hᵀr of the (whitened) stacked
/// measurement on the columns [offset, offset + J.cols()). With P_aa = L Lᵀ (Cholesky),
/// J̃ = Lᵀ J L and C = I + J̃ = L_C L_Cᵀ (eigenvalues ≥ 1, so well conditioned whatever J's
/// rank), B = P_:a L⁻ᵀ, E = L_C⁻¹ Bᵀ:
///
///     δx = B C⁻¹ Lᵀ g,    P⁺ = P − B (I − C⁻¹) Bᵀ = P − B Bᵀ + Eᵀ E,
///
/// algebraically equal to K = P_:a Hᵀ (H P_aa Hᵀ + I)⁻¹, δx = K r, P⁺ = P − K H P_a:.
/// Returns false and leaves the state untouched as WhitenedEkfUpdate does.
bool InformationEkfUpdate(const Eigen::MatrixXd& J, const Eigen::VectorXd& g, int offset,
                          State* state);

/// Appends one row (its columns in `row`, overwritten) with right-hand side `residual` to
/// the QR factor held transposed in R_t (lower triangle = Rᵀ) and r_t, by Givens rotations:
/// afterwards RᵀR and Rᵀr_t have gained rowᵀrow and rowᵀresidual.
void GivensQrAppend(Eigen::Ref<Eigen::VectorXd> row, double residual, Eigen::MatrixXd* R_t,
                    Eigen::VectorXd* r_t);

/// Where a track's observations fall in the window: the clone (index in state.clones) of
/// each observation, −1 for one outside the window; the span [first, last] of the clones
/// seen; how many observations are inside and how many distinct clones they touch.
struct TrackSpan {
  std::vector<int> clone_of;
  int first = 0;
  int last = -1;
  int observations = 0;
  int distinct_clones = 0;
};

/// Step 0: the TrackSpan of `track` in the window of `state` (observations in frame order).
void FindTrackSpan(const FeatureTrack& track, const State& state, TrackSpan* span);

/// The state's poses for one update, as the feature Jacobians use them: per clone the pose at
/// the current estimate (residuals, triangulation) and at the linearisation point (the
/// first estimate with FEJ, else the current one), and the extrinsic. Rotation matrices
/// are computed once per update since every observation of every feature uses them.
///
/// A rolling shutter's row taken δ after clone j's time (TrackObservation::row_time) sees
/// the clone's pose moved by the clone's v̂_W and ω̂_I (Clone, at cloning; constants):
///
///     p = p_j + v̂_W δ,   R = R_j Exp(ω̂_I δ),
///
/// and since R_j Exp(δθ) Exp(ω̂_I δ) = R Exp(Exp(−ω̂_I δ) δθ), an observation's Jacobian in
/// the clone's (δp, δθ) is the one at the moved pose with its δθ columns times Exp(−ω̂_I δ)
/// (FeatureJacobian; the same shift of the first estimates with FEJ). Neglected: ½ a δ²
/// and ½ ω̇ δ² (at 14 ms, 1.4 mm at 14 m/s² and 5e-4 rad at 5 rad/s²).
struct WindowPoses {
  WindowPoses(const State& state, bool first_estimates_jacobians);

  /// Clone j's pose (current, or at the linearisation point) moved by δ [s], as above.
  void Shifted(int j, double delta, bool linearisation, Eigen::Vector3d* p,
               Eigen::Matrix3d* R) const;

  int extrinsic_dim = 0;    ///< 6 with T_IC in the state, else 0
  int time_offset_dim = 0;  ///< 1 with t_d in the state, else 0
  Eigen::Vector3d p_IC;
  Eigen::Matrix3d R_IC;
  std::vector<Eigen::Vector3d> p_WI, p_WI_lin;
  std::vector<Eigen::Matrix3d> R_WI, R_WI_lin;
  std::vector<Eigen::Vector3d> v_W, omega_I;  ///< Clone::v_W, Clone::omega_I
};

/// The camera model of the feature Jacobians: the left camera and the stereo baseline (each
/// observation carries its own whitening, TrackObservation::inverse_sigma).
struct FeatureCameraModel {
  sensor::PinholeCamera camera;
  double baseline = 0.0;
};

/// One observation's rows of a feature's system: its clone (index in the span), its two
/// 2 × 6 blocks of H_x and its whitened residual (unprojected).
struct ObservationBlocks {
  int clone = 0;
  Eigen::Matrix<double, 2, 6> H_clone;
  Eigen::Matrix<double, 2, 6> H_extrinsic;
  Eigen::Vector2d r;
};

/// One feature's whitened, linearised system r = H_x δx + H_f δp_W + n, n ~ N(0, I) (step
/// 2), over its local columns [extrinsic (extrinsic_dim) | clones first_clone …
/// first_clone + num_clones − 1] (t_d's column, zero, is left out of them and skipped when
/// they are placed in the active range). It is stored transposed, A = [H_f H_x r]ᵀ (3 + cols() + 1
/// rows, one column per measurement row), so that the Givens rotations of step 4 act on
/// contiguous memory; after NullspaceProjectTransposed(A), columns 3 … of rows 3 … hold H_oᵀ
/// and r_oᵀ. The blocks keep each observation's unprojected rows for the block-sparse gate
/// (step 3) and normal equations (step 5).
struct FeatureSystem {
  int extrinsic_dim = 0;
  int time_offset_dim = 0;  ///< t_d's column in the active range, between extrinsic and clones
  int first_clone = 0;
  int num_clones = 0;
  Eigen::MatrixXd A;
  std::vector<ObservationBlocks> blocks;

  int cols() const { return extrinsic_dim + kCloneDim * num_clones; }
  int rows() const { return static_cast<int>(A.cols()); }
  /// Rows of the projected system, 2n − 3.
  int dof() const { return rows() - 3; }
  /// The column in the update-active range [15, dim) (offset 15 removed) of the span's
  /// first clone.
  int active_offset() const { return extrinsic_dim + time_offset_dim + kCloneDim * first_clone; }
};

/// Step 2: the FeatureSystem of `track` (its span found by FindTrackSpan) at the point p_W:
/// residuals at the current poses, Jacobians at the linearisation poses. Returns false, and
/// leaves `system` empty (no rows, no blocks), if p_W is not in front of a camera at either
/// pose or a residual is not finite.
bool FeatureJacobian(const FeatureCameraModel& model, const WindowPoses& poses,
                     const FeatureTrack& track, const TrackSpan& span, const Eigen::Vector3d& p_W,
                     FeatureSystem* system);

/// Step 3's statistic r_oᵀ (H_o P H_oᵀ + I)⁻¹ r_o of an unprojected FeatureSystem, from its
/// blocks (header comment), P the state's covariance on the system's columns. Infinity if
/// H_x P H_xᵀ + I is not positive definite.
double ProjectedChi2(const FeatureSystem& feature, const State& state);

/// Step 3's gate: accepts a statistic of dof degrees of freedom iff it is at most
/// multiplier · χ²_confidence(dof) (chi_squared.h; the quantiles are cached by dof). Not a
/// number is rejected.
class Chi2Gate {
 public:
  Chi2Gate(double confidence, double multiplier);

  double Threshold(int dof);
  bool Accepts(double chi2, int dof) { return chi2 <= Threshold(dof); }

 private:
  double confidence_;
  double multiplier_;
  std::vector<double> thresholds_;
};

/// Step 5, kNormalEquations: adds H_oᵀH_o and H_oᵀr_o of a projected FeatureSystem to J and
/// g (the update-active columns [15, dim), offset 15 removed), from the observation blocks
/// and the top three rotated rows (header comment).
void AccumulateNormalEquations(const FeatureSystem& projected, Eigen::MatrixXd* J,
                               Eigen::VectorXd* g);

/// Step 5, kGivensQr: appends each row of a projected FeatureSystem, placed in the
/// update-active columns, to the QR factor held transposed in R_t and r_t (GivensQrAppend).
void AccumulateGivensQr(const FeatureSystem& projected, Eigen::MatrixXd* R_t, Eigen::VectorXd* r_t);

/// J = RᵀR and g = Rᵀr_t of the QR factor held transposed in R_t (its lower triangle).
void QrInformation(const Eigen::MatrixXd& R_t, const Eigen::VectorXd& r_t, Eigen::MatrixXd* J,
                   Eigen::VectorXd* g);

/// What one update did.
struct UpdateStats {
  long features_used = 0;
  long rejected_chi2 = 0;
  long rejected_triangulation = 0;
  long rejected_too_short = 0;
  long rows = 0;                    ///< stacked rows before compression
  bool applied = false;             ///< an EKF update was made
  bool rejected_nonfinite = false;  ///< the EKF update was refused (see WhitenedEkfUpdate)
};

class MsckfUpdater {
 public:
  /// Each observation brings its σ_j (TrackObservation::inverse_sigma).
  MsckfUpdater(const sensor::Calibration& calibration, const UpdaterOptions& options,
               bool first_estimates_jacobians);

  /// Updates `state` with the tracks, whose frames must be clones of the state: steps 0–6
  /// of the header comment for each track, then one EKF update.
  UpdateStats Update(const std::vector<const FeatureTrack*>& tracks, State* state);

 private:
  UpdaterOptions options_;
  bool fej_;
  FeatureCameraModel model_;
  Chi2Gate gate_;
  // Workspaces, reused between features and updates.
  TrackSpan span_;
  std::vector<TriangulationView> views_;
  FeatureSystem system_;
  Eigen::MatrixXd J_, R_t_;
  Eigen::VectorXd g_, r_t_;
};

}  // namespace oat::estimation
