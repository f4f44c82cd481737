#pragma once

/// The filter state shared by the MSCKF and the pose EKF (OpenVINS' State and StateHelper
/// in one place). Frames as docs/architecture.md §3: W world (z-up), I the IMU (body), C the left
/// camera; p_AB is B's origin in A, q_AB rotates B-vectors into A.
///
/// Mean:
///
///     IMU        p_WI, q_WI, v_W, b_g, b_a            at time t
///     extrinsic  p_IC, q_IC                           (only with calibrate_extrinsics)
///     time       t_d                                  (only with calibrate_time_offset)
///     clones     (p_WI, q_WI)(t_j), j = 0 … n−1       IMU poses at past camera times
///
/// t_d is the camera–IMU time offset (Kalibr's timeshift_cam_imu): a frame stamped t was
/// taken at IMU time t + t_d, and its clone is the IMU pose there (Li & Mourikis 2014).
/// Held fixed, t_d is a parameter like a fixed T_IC (the rig's value, 0 without one).
///
/// Error state (right perturbations: q ⊞ δθ = q ⊗ Exp(δθ), vectors and t_d additive) and
/// the block layout of the covariance P (dim = 15 + 6 [extrinsic] + 1 [t_d] + 6 n):
///
///     [ δp δθ δv δb_g δb_a | δp_IC δθ_IC | δt_d | δp_0 δθ_0 | … | δp_{n−1} δθ_{n−1} ]
///       0  3  6   9   12     15    18      21     22 …            (with both blocks)
///
/// Clones are ordered oldest first. A block left out shifts those after it forward: without
/// the extrinsic, t_d is at 15 and the clones at 16; without t_d, the clones start at 21
/// (15 with neither). Everything an update touches (extrinsic, t_d and clones) is thus one
/// contiguous range [15, dim).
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
inline constexpr int kTimeOffsetDim = 1;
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
  /// The velocity v̂_W and the body rate ω̂_I = gyro − b̂_g at cloning, which carry the pose
  /// to a rolling shutter's later rows (updater.h, WindowPoses): constants, not in the state.
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_I = Eigen::Vector3d::Zero();
};

/// The camera–IMU time offset t_d as a state holds it: fixed at `value`, or estimated from
/// it as a guess of σ `prior_std` (the rig's TimeOffset() and TimeOffsetPriorStd()).
struct TimeOffsetSetup {
  double value = 0.0;
  bool calibrate = false;
  double prior_std = sensor::kDefaultTimeOffsetPriorStd;
};

struct State {
  /// The initial state with P_0 = diag(prior², σ_pIC² I₃, σ_qIC² I₃, σ_td²) (no clones; the
  /// T_IC and t_d variances only for the blocks in the state). Throws Error naming the
  /// rig's field for a σ that is not positive and finite, or a t_d that is not finite or
  /// beyond ±sensor::kMaxTimeOffset.
  State(const InitialState& initial, const PriorStdDevs& prior, double prior_std_p_IC,
        double prior_std_q_IC, bool calibrate_extrinsics, const TimeOffsetSetup& time_offset = {});

  double t = 0.0;
  ImuState imu;
  ImuState imu_fej;  ///< first estimates of p, q, v at t (biases unused)
  sensor::RigidTransform T_IC;
  double t_d = 0.0;  ///< the camera–IMU time offset [s], estimated or fixed
  std::deque<Clone> clones;
  Eigen::MatrixXd P;

  bool calibrates_extrinsics() const { return calibrate_extrinsics_; }
  bool calibrates_time_offset() const { return calibrate_time_offset_; }
  int dim() const { return static_cast<int>(P.rows()); }
  /// Offset of δp_IC (15), or −1 without the extrinsic block.
  int extrinsic_offset() const { return calibrate_extrinsics_ ? kImuDim : -1; }
  /// Offset of δt_d (21, or 15 without the extrinsic), or −1 without the t_d block.
  int time_offset_offset() const {
    return calibrate_time_offset_ ? kImuDim + (calibrate_extrinsics_ ? kExtrinsicDim : 0) : -1;
  }
  /// Offset of the first clone, after the extrinsic and t_d blocks of the update-active
  /// range [15, dim).
  int clones_offset() const {
    return kImuDim + (calibrate_extrinsics_ ? kExtrinsicDim : 0) +
           (calibrate_time_offset_ ? kTimeOffsetDim : 0);
  }
  int clone_offset(int i) const { return clones_offset() + kCloneDim * i; }
  int num_clones() const { return static_cast<int>(clones.size()); }

  /// Appends a clone of the current IMU pose (stochastic cloning: the new rows and columns
  /// copy the IMU pose's, so the clone is fully correlated with it). With t_d in the state
  /// the clone stands for the pose at the frame's true time t + t_d, while the mean is the
  /// pose at t + t̂_d (the state's time), so its error is δ_clone = δ_pose + J δt_d with
  ///
  ///     J = [ ∂p/∂t_d ; ∂θ/∂t_d ] = [ v_W ; ω_I ],   ω_I = gyro − b̂_g at t (body frame,
  ///                                                  the right perturbation's),
  ///
  /// (Li & Mourikis 2014; OpenVINS' StateHelper::augment_clone): the clone's rows are
  /// P_c· = P_pose· + J P_td·, and P_cc = P_pose,pose + J P_td,pose + P_pose,td Jᵀ + J σ_td² Jᵀ.
  /// J is evaluated once, at cloning, at the propagated estimates, which are also the first
  /// estimates (a frame's propagation precedes any update at its time), so FEJ leaves it as
  /// is. Without t_d in the state `omega_I` only goes into the clone (Clone::omega_I).
  void AugmentClone(std::uint64_t frame, const Eigen::Vector3d& omega_I = Eigen::Vector3d::Zero());
  /// Removes the oldest clone and its rows and columns (marginalisation).
  void MarginalizeOldestClone();
  /// x ← x ⊞ dx over the whole layout (first estimates are unchanged).
  void Correct(const Eigen::Ref<const Eigen::VectorXd>& dx);
  /// P ← (P + Pᵀ) / 2.
  void Symmetrize();
  bool IsFinite() const;

  /// The 22 × 22 marginal covariance of [IMU, T_IC, t_d] in estimate.h's order (zero T_IC or
  /// t_d rows and columns for a block not in the state).
  EstimateCovariance MarginalCovariance() const;
  /// The estimate at the state's time t: the IMU time of the last frame's capture (its
  /// stamp + t̂_d), which is where the ground truth is to be compared.
  EstimateSample Estimate() const;

 private:
  bool calibrate_extrinsics_ = true;
  bool calibrate_time_offset_ = false;
};

}  // namespace oat::estimation
