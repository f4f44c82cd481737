#pragma once

/// The filter state shared by the MSCKF and the pose EKF (OpenVINS' State and StateHelper
/// in one place). Frames as docs/architecture.md §3: W world (z-up), I the IMU (body), C the left
/// camera; p_AB is B's origin in A, q_AB rotates B-vectors into A.
///
/// Mean:
///
///     IMU        p_WI, q_WI, v_W, b_g, b_a            at time t
///     extrinsic  p_IC, q_IC                           (only with calibrate_extrinsics)
///     clones     (p_WI, q_WI)(t_j), j = 0 … n−1       IMU poses at past camera times
///
/// Error state (right perturbations: q ⊞ δθ = q ⊗ Exp(δθ), vectors additive) and the
/// block layout of the covariance P (dim = 15 + 6 [extrinsic] + 6 n):
///
///     [ δp δθ δv δb_g δb_a | δp_IC δθ_IC | δp_0 δθ_0 | … | δp_{n−1} δθ_{n−1} ]
///       0  3  6   9   12     15    18       21 …             (with the extrinsic)
///
/// Clones are ordered oldest first. Without the extrinsic block T_IC is a fixed parameter
/// and the clones start at 15. Everything an update touches (extrinsic and clones) is thus
/// one contiguous range [15, dim).
///
/// First estimates (FEJ, Li & Mourikis 2013): each clone keeps the pose it had when it was
/// cloned, and the IMU keeps p, q, v as last propagated, before any update at its time;
/// Jacobians evaluated there keep the filter's unobservable directions (global position
/// and yaw) unobservable.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>

#include "oat/estimation/estimate.h"
#include "oat/sensor/calibration.h"

namespace oat::estimation {

inline constexpr int kImuDim = 15;
inline constexpr int kExtrinsicDim = 6;
inline constexpr int kCloneDim = 6;
/// Offsets inside the IMU error state.
inline constexpr int kImuP = 0, kImuTheta = 3, kImuV = 6, kImuBg = 9, kImuBa = 12;

using Matrix15d = Eigen::Matrix<double, kImuDim, kImuDim>;

/// The IMU-state prior (the rig's, shared with the planners; oat/sensor/calibration.h).
using sensor::PriorStdDevs;

/// The IMU pose at a camera time.
struct Clone {
  double t = 0.0;
  std::uint64_t frame = 0;  ///< index of the frame that created it
  Eigen::Vector3d p_WI = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WI = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_WI_fej = Eigen::Vector3d::Zero();  ///< first estimate (at cloning)
  Eigen::Quaterniond q_WI_fej = Eigen::Quaterniond::Identity();
};

struct State {
  /// The initial state with P_0 = diag(prior², σ_pIC² I₃, σ_qIC² I₃) (no clones).
  State(const InitialState& initial, const PriorStdDevs& prior, double prior_std_p_IC,
        double prior_std_q_IC, bool calibrate_extrinsics);

  double t = 0.0;
  ImuState imu;
  ImuState imu_fej;  ///< first estimates of p, q, v at t (biases unused)
  sensor::RigidTransform T_IC;
  std::deque<Clone> clones;
  Eigen::MatrixXd P;

  bool calibrates_extrinsics() const { return calibrate_extrinsics_; }
  int dim() const { return static_cast<int>(P.rows()); }
  /// Offset of δp_IC (15), or −1 without the extrinsic block.
  int extrinsic_offset() const { return calibrate_extrinsics_ ? kImuDim : -1; }
  /// Offset of the first clone, where the update-active range [15, dim) ends its extrinsic.
  int clones_offset() const { return kImuDim + (calibrate_extrinsics_ ? kExtrinsicDim : 0); }
  int clone_offset(int i) const { return clones_offset() + kCloneDim * i; }
  int num_clones() const { return static_cast<int>(clones.size()); }

  /// Appends a clone of the current IMU pose (stochastic cloning: the new rows and columns
  /// copy the IMU pose's, so the clone is fully correlated with it).
  void AugmentClone(std::uint64_t frame);
  /// Removes the oldest clone and its rows and columns (marginalisation).
  void MarginalizeOldestClone();
  /// x ← x ⊞ dx over the whole layout (first estimates are unchanged).
  void Correct(const Eigen::Ref<const Eigen::VectorXd>& dx);
  /// P ← (P + Pᵀ) / 2.
  void Symmetrize();
  bool IsFinite() const;

  /// The 21 × 21 marginal covariance of [IMU, T_IC] (zero T_IC blocks without the
  /// extrinsic in the state).
  EstimateCovariance MarginalCovariance() const;
  EstimateSample Estimate() const;

 private:
  bool calibrate_extrinsics_ = true;
};

}  // namespace oat::estimation
