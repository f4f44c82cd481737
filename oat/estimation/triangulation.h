#pragma once

/// Triangulation of one landmark from its pixels in several calibrated views (OpenVINS'
/// FeatureInitializer), in the frame A of the first view (the anchor):
///
/// 1. Linear (midpoint) solution: with b_i the unit ray of view i in A and c_i its centre,
///    p_A minimises Σ ‖(I − b_i b_iᵀ)(p − c_i)‖², i.e. [Σ (I − b_i b_iᵀ)] p = Σ (I − b_i b_iᵀ) c_i.
///    Rejected if that 3 × 3 matrix has condition number > max_condition (no parallax).
/// 2. Gauss–Newton (Levenberg–Marquardt damped) on the inverse-depth coordinates
///    (α, β, ρ) of p_A = (α, β, 1) / ρ, minimising the pixel reprojection error over all
///    views: view i sees h_i = R_ACiᵀ ((α, β, 1) − ρ p_ACi) ∝ p_Ci, pixel π(h_i), with
///    ∂h_i/∂(α, β, ρ) = R_ACiᵀ [e₁ e₂ −p_ACi].
///
/// Rejected as well when the point ends up closer than min_depth to (or behind) any view,
/// farther than max_depth from the anchor, or with an RMS pixel error above
/// max_rms_reprojection_error.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "oat/sensor/calibration.h"

namespace oat::estimation {

struct TriangulationOptions {
  int max_iterations = 10;                  ///< Gauss–Newton iterations
  double max_condition = 1e4;               ///< of the linear system (parallax)
  double min_depth = 0.1;                   ///< [m] in every view
  double max_depth = 100.0;                 ///< [m] in the anchor view
  double max_rms_reprojection_error = 4.0;  ///< [px] after refinement

  /// Throws Error naming the field.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("max_iterations", &max_iterations);
    a->Visit("max_condition", &max_condition);
    a->Visit("min_depth", &min_depth);
    a->Visit("max_depth", &max_depth);
    a->Visit("max_rms_reprojection_error", &max_rms_reprojection_error);
  }
  void Validate(const std::string& prefix = "") const;
};

/// One view of the landmark: the camera's pose in W and the measured pixel.
struct TriangulationView {
  Eigen::Matrix3d R_WC = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_WC = Eigen::Vector3d::Zero();
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
};

enum class TriangulationStatus {
  kSuccess,
  kTooFewViews,
  kNoParallax,
  kBadDepth,
  kLargeReprojectionError,
};

struct TriangulationResult {
  TriangulationStatus status = TriangulationStatus::kTooFewViews;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  double rms_reprojection_error = 0.0;  ///< [px]
  bool ok() const { return status == TriangulationStatus::kSuccess; }
};

/// The eigenvalues of a symmetric 3 × 3 matrix, ascending (closed form, Smith 1961).
Eigen::Vector3d SymmetricEigenvalues(const Eigen::Matrix3d& A);

/// The midpoint solution alone (step 1), in W. kNoParallax if the system is ill-conditioned.
TriangulationResult TriangulateLinear(const sensor::PinholeCamera& camera,
                                      const std::vector<TriangulationView>& views,
                                      const TriangulationOptions& options);

/// Steps 1 and 2. Needs at least two views.
TriangulationResult Triangulate(const sensor::PinholeCamera& camera,
                                const std::vector<TriangulationView>& views,
                                const TriangulationOptions& options);

}  // namespace oat::estimation
