#pragma once

/// Uniform B-splines in R^d of any order, templated on the scalar of the control points.
///
/// A spline of order k (degree k−1) has control points c_0 … c_N spaced Δt apart from t_0.
/// Segment i covers [t_0 + iΔt, t_0 + (i+1)Δt) and blends control points i … i+k−1
/// (Sommer et al., "Efficient Derivative Computation for Cumulative B-Splines on Lie
/// Groups", CVPR 2020, eq. 3, in its non-cumulative R^d form; docs/math.md §7):
///
///     y(t) = [c_i … c_{i+k−1}] M^(k) ū,   ū = (1, u, …, u^{k−1}),  u = (t − t_i)/Δt,
///
/// with the blending matrix m_{s,n} = C(k−1,n)/(k−1)! Σ_{l=s}^{k−1} (−1)^{l−s} C(k,l−s)
/// (k−1−l)^{k−1−n}. The valid range is [t_0, t_0 + (N+2−k)Δt]. The d-th time derivative
/// is a uniform B-spline of order k−d whose control points are the d-th differences
/// divided by Δt^d (Derivative()); by the convex-hull property every value of that
/// derivative lies in the hull of the k−d control points of its segment.
///
/// Example:
///
///     Eigen::Matrix<double, 2, Eigen::Dynamic> c(2, 6);
///     c << 0, 1, 2, 3, 4, 5,
///          0, 0, 1, 1, 0, 0;
///     const oat::UniformBSpline<double, 2> spline(/*order=*/4, /*t0=*/0.0, /*dt=*/0.5, c);
///     const Eigen::Vector2d velocity = spline.Evaluate(0.7, /*derivative=*/1);

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include "oat/common/error.h"

namespace oat {

/// Largest supported spline order (degree + 1).
inline constexpr int kMaxSplineOrder = 10;

/// k×k blending matrix, rows indexed by control point, columns by power of u.
using BlendingMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxSplineOrder, kMaxSplineOrder>;
/// A vector of k per-control-point weights, without heap allocation.
using BasisVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxSplineOrder, 1>;

/// M^(k) of the header comment. Throws Error unless 1 ≤ order ≤ kMaxSplineOrder.
BlendingMatrix UniformBlendingMatrix(int order);

/// The d-th time derivative at t is Σ_j weights(j) c_{first + j}: the spline's linear
/// Jacobian with respect to its control points (∂y^(d)/∂c_{first+j} = weights(j) I_d).
struct BasisWeights {
  int first = 0;
  BasisVector weights;
};

/// (n − d) × n matrix D_d with (D_d c)_i = Δ^d c_i / Δt^d, the control points of the d-th
/// derivative spline of one coordinate (for linear constraints on them).
Eigen::MatrixXd DifferenceMatrix(int num_control_points, int derivative, double dt);

/// Weights of derivatives 0 … D as columns, k × (D + 1).
using WeightMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxSplineOrder, kMaxSplineOrder + 1>;

namespace internal {
/// Weights for segment-local time u ∈ [0, 1] of the d-th derivative, 1/Δt^d included.
BasisVector SegmentWeights(const BlendingMatrix& M, double u, int derivative, double dt);
/// Column d: SegmentWeights(M, u, d, dt) for d = 0 … max_derivative (≤ kMaxSplineOrder).
WeightMatrix SegmentWeightsUpTo(const BlendingMatrix& M, double u, int max_derivative, double dt);
/// n × n Gram matrix G of the d-th derivative basis: ∫ y_a^(d) y_b^(d) dt = c_aᵀ G c_b.
Eigen::MatrixXd DerivativeGramian(const BlendingMatrix& M, int num_control_points, int derivative,
                                  double dt);
}  // namespace internal

template <typename Scalar, int Dim>
class UniformBSpline {
 public:
  static_assert(Dim >= 1, "Dim must be positive");
  using Point = Eigen::Matrix<Scalar, Dim, 1>;
  /// One column per control point.
  using ControlPoints = Eigen::Matrix<Scalar, Dim, Eigen::Dynamic>;

  /// Throws Error unless 1 ≤ order ≤ kMaxSplineOrder, t0 finite, dt > 0, at least `order`
  /// control points, and (for floating-point scalars) every control point finite.
  UniformBSpline(int order, double t0, double dt, ControlPoints control_points)
      : order_(order), t0_(t0), dt_(dt), control_points_(std::move(control_points)) {
    if (order < 1 || order > kMaxSplineOrder) {
      ThrowFieldError("order", order, "must be in [1, " + std::to_string(kMaxSplineOrder) + "]");
    }
    CheckFinite("t0", t0);
    CheckPositive("knot_spacing", dt);
    if (control_points_.cols() < order) {
      ThrowFieldError("control_points (count)", control_points_.cols(),
                      "a spline of order " + std::to_string(order) + " needs at least " +
                          std::to_string(order) + " control points");
    }
    if constexpr (std::is_floating_point_v<Scalar>) {
      for (Eigen::Index i = 0; i < control_points_.cols(); ++i) {
        if (!control_points_.col(i).allFinite()) {
          throw Error("control_points[" + std::to_string(i) + "]: must be finite numbers");
        }
      }
    }
    blending_ = UniformBlendingMatrix(order);
  }

  int order() const { return order_; }
  double t0() const { return t0_; }
  double dt() const { return dt_; }
  int num_control_points() const { return static_cast<int>(control_points_.cols()); }
  int num_segments() const { return num_control_points() - order_ + 1; }
  /// End of the valid range, t0 + (N + 2 − k)Δt.
  double t_end() const { return t0_ + num_segments() * dt_; }
  double duration() const { return num_segments() * dt_; }
  const ControlPoints& control_points() const { return control_points_; }

  /// Linear weights of the d-th derivative at t (see BasisWeights). Throws Error if t is
  /// outside [t0, t_end] (a relative tolerance of 1e-9 Δt absorbs rounding) or d < 0.
  BasisWeights Weights(double t, int derivative = 0) const {
    if (derivative < 0) ThrowFieldError("derivative", derivative, "must be >= 0");
    const auto [segment, u] = Locate(t);
    return {segment, internal::SegmentWeights(blending_, u, derivative, dt_)};
  }

  /// The d-th time derivative at t (d ≥ order gives zero).
  Point Evaluate(double t, int derivative = 0) const {
    const BasisWeights w = Weights(t, derivative);
    return Blend(w);
  }

  /// Derivatives 0 … max_derivative at t, as columns; the segment is located once.
  Eigen::Matrix<Scalar, Dim, Eigen::Dynamic> EvaluateUpTo(double t, int max_derivative) const {
    if (max_derivative < 0 || max_derivative > kMaxSplineOrder) {
      ThrowFieldError("max_derivative", max_derivative,
                      "must be in [0, " + std::to_string(kMaxSplineOrder) + "]");
    }
    const auto [segment, u] = Locate(t);
    const WeightMatrix W = internal::SegmentWeightsUpTo(blending_, u, max_derivative, dt_);
    Eigen::Matrix<Scalar, Dim, Eigen::Dynamic> out =
        Eigen::Matrix<Scalar, Dim, Eigen::Dynamic>::Zero(Dim, max_derivative + 1);
    for (int j = 0; j < order_; ++j) {
      const auto c = control_points_.col(segment + j);
      for (int d = 0; d <= max_derivative; ++d) out.col(d) += Scalar(W(j, d)) * c;
    }
    return out;
  }

  /// Dense ∂y^(d)(t)/∂x, Dim × (Dim·n), with x the control points stacked point by point
  /// (x = control_points().reshaped()).
  Eigen::Matrix<double, Dim, Eigen::Dynamic> Jacobian(double t, int derivative = 0) const {
    const BasisWeights w = Weights(t, derivative);
    Eigen::Matrix<double, Dim, Eigen::Dynamic> J =
        Eigen::Matrix<double, Dim, Eigen::Dynamic>::Zero(Dim, Dim * num_control_points());
    for (int j = 0; j < order_; ++j) {
      J.template middleCols<Dim>(Dim * (w.first + j)).diagonal().setConstant(w.weights(j));
    }
    return J;
  }

  /// The d-th derivative as a spline of order k − d over the same time range. Throws
  /// Error unless 0 ≤ d < order.
  UniformBSpline Derivative(int derivative = 1) const {
    if (derivative < 0 || derivative >= order_) {
      ThrowFieldError("derivative", derivative,
                      "must be in [0, order - 1 = " + std::to_string(order_ - 1) + "]");
    }
    ControlPoints points = control_points_;
    for (int d = 0; d < derivative; ++d) {
      const Eigen::Index n = points.cols() - 1;
      points = ((points.rightCols(n) - points.leftCols(n)) / Scalar(dt_)).eval();
    }
    return UniformBSpline(order_ - derivative, t0_, dt_, std::move(points));
  }

  /// H with ∫_{t0}^{t_end} y^(d)ᵀ W y^(d) dt = xᵀ H x exactly (x as in Jacobian()):
  /// H = G ⊗ W with G the Gram matrix of the d-th derivative basis functions.
  Eigen::MatrixXd DerivativeEnergyMatrix(int derivative,
                                         const Eigen::Matrix<double, Dim, Dim>& W) const {
    if (derivative < 0) ThrowFieldError("derivative", derivative, "must be >= 0");
    const Eigen::MatrixXd G =
        internal::DerivativeGramian(blending_, num_control_points(), derivative, dt_);
    const int n = num_control_points();
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(Dim * n, Dim * n);
    for (int i = 0; i < n; ++i) {
      for (int j = std::max(0, i - order_ + 1); j < std::min(n, i + order_); ++j) {
        H.block<Dim, Dim>(Dim * i, Dim * j) = G(i, j) * W;
      }
    }
    return H;
  }

 private:
  struct Location {
    int segment;
    double u;
  };

  Location Locate(double t) const {
    const double tolerance = 1e-9 * dt_;
    if (!(t >= t0_ - tolerance && t <= t_end() + tolerance)) {
      throw Error("spline time t = " + ToString(t) + ": outside the valid range [" + ToString(t0_) +
                  ", " + ToString(t_end()) + "]");
    }
    const double s = std::clamp((t - t0_) / dt_, 0.0, static_cast<double>(num_segments()));
    const int segment = std::min(static_cast<int>(std::floor(s)), num_segments() - 1);
    return {segment, s - segment};
  }

  Point Blend(const BasisWeights& w) const {
    Point y = Point::Zero();
    for (int j = 0; j < order_; ++j) y += Scalar(w.weights(j)) * control_points_.col(w.first + j);
    return y;
  }

  int order_;
  double t0_;
  double dt_;
  ControlPoints control_points_;
  BlendingMatrix blending_;
};

}  // namespace oat
