#pragma once

/// The information one window adds, as an observation model gives it to the objective's two
/// methods (docs/math.md §4, §5, §13.4):
///
///     E²LOG             A_Ξ = Σ_n term_n
///     interval filter   Y_n = (P⁺_n)⁻¹ + term_n,   B_{n+1} = Φ_n⁻ᵀ Y_n Φ_n⁻¹
///
/// with, at the window start t̄_n of a flat-output trajectory,
///
///     pose model        term_n = O_nᵀ W_n O_n    (O_n the VI model's written-out O, W_n the
///                                                  method's W1 or W2_n)
///     landmark model    term_n = I_n             (the marginalised landmarks' information,
///                                                  oat/observability/landmark_information.h)
///
/// A model gives each window's term (Value) and, given the term's adjoint, adds ∂J/∂c to the
/// gradient (Adjoint); the methods see nothing else of it. A term is handed over as
/// O_nᵀ W_n O_n + I_n, each part optional: the pose model's as its factor O_n with the weight
/// W_n, whose adjoint comes back as Ō_n = ∂J/∂O_n = 2 W_n O_n T̄ (T̄ = ∂J/∂term_n), the
/// landmark model's as the dense I_n with Ī_n = T̄. The factored form is what the interval
/// filter works in (W2_n = LᵀL, so Oᵀ W2 O = (LO)ᵀ(LO) at rank 14 of 21: ImuIntervalFilter).
///
/// A term may be asked for on some tangent columns only (E²LOG of a sub-block,
/// (term)_SS = O_Sᵀ W O_S): Columns() says which the model can give.
///
///     const PoseWindowInformation pose(trajectory, starts, rig.T_IC_initial, 2, weights);
///     WindowInformation::Factor O;
///     WindowInformation::Matrix I;
///     pose.Value(trajectory.control_points(), n, columns, &O, &I);    // O_n; I empty
///     pose.Adjoint(trajectory.control_points(), n, columns, O_bar, I, &gradient);

#include <Eigen/Core>
#include <vector>

#include "oat/objective/flat_samples.h"
#include "oat/observability/imu_interval_filter.h"
#include "oat/observability/landmark_information.h"
#include "oat/sensor/calibration.h"
#include "oat/trajectory/flat_trajectory.h"

namespace oat {

class WindowInformation {
 public:
  /// O_n, m(r+1) × |columns| (no heap).
  using Factor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0,
                               ImuIntervalFilter::O::MaxRowsAtCompileTime,
                               VisualInertialModel::kTangentDimWithTimeOffset>;
  /// I_n, |columns| square.
  using Matrix = ImuIntervalFilter::Dense;
  /// An adjoint handed in, Ō_n or Ī_n, of either type or a MatrixXd.
  using Bar = Eigen::Ref<const Eigen::MatrixXd>;

  /// Caches the spline weights of `layout` at the window starts t̄_n.
  WindowInformation(const FlatTrajectory<double>& layout, std::vector<double> starts);
  virtual ~WindowInformation() = default;

  int num_windows() const { return static_cast<int>(starts_.size()); }

  /// The tangent columns (indices 0 … 20, 21 for t_d) the terms are given over, for a method that
  /// needs `needed`: `needed` itself, or more.
  virtual std::vector<int> Columns(const std::vector<int>& needed) const = 0;
  /// W_n of the factored part, m(r+1) square; 0 × 0 if the model has none.
  virtual const Eigen::MatrixXd& Weight(int n) const = 0;
  /// Window n's term at control points `c` over `columns` (from Columns()): the factor in
  /// *O (0 rows if none) and the dense part in *information (empty if none).
  virtual void Value(const Eigen::Matrix4Xd& c, int n, const std::vector<int>& columns, Factor* O,
                     Matrix* information) const = 0;
  /// Adds Σ ⟨Ō, ∂O/∂c⟩ + ⟨Ī, ∂I/∂c⟩ of window n to *gradient (4 × N), Ī symmetric; the part
  /// the model has no term for is not read.
  virtual void Adjoint(const Eigen::Matrix4Xd& c, int n, const std::vector<int>& columns,
                       const Bar& O_bar, const Bar& I_bar, Eigen::Matrix4Xd* gradient) const = 0;

 protected:
  std::vector<double> starts_;
  std::vector<SampleWeights> weights_;  // at t̄_n, derivatives 0 … 4
};

/// The paper's pose measurement (docs/math.md §1, §2): term_n = O_nᵀ W_n O_n with O_n the
/// written-out observability matrix at the flat state of t̄_n (zero nominal biases, the
/// nominal T_IC), differentiated with respect to (a, jerk, ψ, ψ̇) by FlatJets (§12.3).
/// Column 21, if asked for, is the camera–IMU time offset t_d's, ∂L^i/∂t_d = L^{i+1}
/// (VisualInertialObservabilityMatrix): the one entry of O that depends on the velocity,
/// linearly (order 0, position rows: + v), whose gradient is chained through v separately.
class PoseWindowInformation final : public WindowInformation {
 public:
  /// `weights`: W_n per window (E²LOG's W1 in each, or the filter's W2_n), 7(r+1) square.
  PoseWindowInformation(const FlatTrajectory<double>& layout, std::vector<double> starts,
                        const sensor::RigidTransform& T_IC, int order,
                        std::vector<Eigen::MatrixXd> weights);

  /// `needed`: the columns of O that (Oᵀ W O)_needed,needed reads.
  std::vector<int> Columns(const std::vector<int>& needed) const override { return needed; }
  const Eigen::MatrixXd& Weight(int n) const override { return W_[n]; }
  void Value(const Eigen::Matrix4Xd& c, int n, const std::vector<int>& columns, Factor* O,
             Matrix* information) const override;
  void Adjoint(const Eigen::Matrix4Xd& c, int n, const std::vector<int>& columns, const Bar& O_bar,
               const Bar& I_bar, Eigen::Matrix4Xd* gradient) const override;

 private:
  sensor::RigidTransform T_IC_;
  int order_;
  std::vector<Eigen::MatrixXd> W_;
};

/// The stereo landmark model (docs/math.md §13): term_n = s_n I_n, I_n of LandmarkInformation
/// at the motion of t̄_n with the window's track coefficients, s_n the share of the N
/// landmarks the window starts; differentiated with respect to (v, a, jerk, ψ, ψ̇) by jets
/// through the flatness map (§13.3). Built with a LandmarkInformation that has the time
/// offset, its terms are 22 × 22 over [δz, t_d] (§13.6).
class LandmarkWindowInformation final : public WindowInformation {
 public:
  /// Per window: `coefficients` (r+1 square, E2logCoefficients or IntervalCoefficients over
  /// the window's track) and `scale` s_n.
  LandmarkWindowInformation(const FlatTrajectory<double>& layout, std::vector<double> starts,
                            LandmarkInformation landmarks,
                            std::vector<Eigen::MatrixXd> coefficients, std::vector<double> scale);

  /// All of the landmark information's (21, or 22 with t_d): a Schur complement needs every
  /// column.
  std::vector<int> Columns(const std::vector<int>& needed) const override;
  const Eigen::MatrixXd& Weight(int) const override { return no_weight_; }
  void Value(const Eigen::Matrix4Xd& c, int n, const std::vector<int>& columns, Factor* O,
             Matrix* information) const override;
  void Adjoint(const Eigen::Matrix4Xd& c, int n, const std::vector<int>& columns, const Bar& O_bar,
               const Bar& I_bar, Eigen::Matrix4Xd* gradient) const override;

 private:
  LandmarkInformation landmarks_;
  std::vector<Eigen::MatrixXd> coefficients_;
  std::vector<double> scale_;
  Eigen::MatrixXd no_weight_;
};

}  // namespace oat
