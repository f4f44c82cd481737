// The synthetic datasets of test_datasets.h, compiled once for the test and benchmark
// programs.

#include "oat/estimation/test_datasets.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/trajectory/flat_trajectory.h"

namespace oat::estimation::testing {
namespace {

/// A smooth trajectory that excites every axis: position oscillations of ±1 m (x, y) and
/// ±0.4 m (z) at 2–3.75 rad/s, a yaw oscillation of ±0.8 rad, so the vehicle tilts by up to
/// ~25° and turns at up to ~1.5 rad/s. Order 5, knots 0.4 s apart, valid on [0, duration].
FlatTrajectory<double> ExcitingTrajectory(double duration) {
  const int order = 5;
  const double spacing = 0.4;
  const int n = static_cast<int>(std::ceil(duration / spacing)) + order - 1;
  Eigen::Matrix4Xd c(4, n);
  for (int i = 0; i < n; ++i) {
    c.col(i) << std::sin(0.8 * i), std::sin(1.1 * i + 0.5), 2.0 + 0.4 * std::sin(1.5 * i),
        0.8 * std::sin(0.6 * i);
  }
  return FlatTrajectory<double>(order, 0.0, spacing, c);
}

/// Does the noise-free pixel of p_W lie in the image in front of a camera at (R_WC, p_WC)?
bool Visible(const sensor::PinholeCamera& camera, const Eigen::Matrix3d& R_WC,
             const Eigen::Vector3d& p_WC, const Eigen::Vector3d& p_W, Eigen::Vector2d* pixel) {
  const Eigen::Vector3d p_C = R_WC.transpose() * (p_W - p_WC);
  if (!(p_C.z() > 0.1)) return false;
  *pixel = camera.Project(p_C);
  return camera.Contains(*pixel);
}

}  // namespace

sensor::Dataset MakeSyntheticDataset(const SyntheticOptions& options) {
  sensor::Dataset d;
  sensor::Calibration& calib = d.calibration;
  calib.mode = options.mode;
  calib.imu_rate = options.imu_rate;
  calib.camera_rate = options.camera_rate;
  calib.T_IC_true = TrueExtrinsics();
  if (options.line_time > 0.0) calib.line_time = options.line_time;
  calib.T_IC_initial = calib.T_IC_true;
  if (options.perturb_extrinsics) {
    Random rng(DeriveSeed(options.seed, "extrinsics"));
    const Eigen::Vector3d dp = calib.prior_std_p_IC * rng.Gaussian<3>();
    const Eigen::Vector3d dq = calib.prior_std_q_IC * rng.Gaussian<3>();
    calib.T_IC_initial.p += dp;
    calib.T_IC_initial.q = (calib.T_IC_initial.q * QuaternionExp<double>(dq)).normalized();
  }
  const FlatTrajectory<double> trajectory = ExcitingTrajectory(options.duration);
  const double t_end = std::min(options.duration, trajectory.t_end());

  // IMU and ground truth.
  Random imu_rng(DeriveSeed(options.seed, "imu"));
  const double dt = 1.0 / calib.imu_rate;
  const sensor::ImuNoise& n = calib.imu_noise;
  Eigen::Vector3d b_g = options.initial_gyro_bias, b_a = options.initial_accel_bias;
  for (long i = 0;; ++i) {
    const double t = static_cast<double>(i) / calib.imu_rate;
    if (t > t_end) break;
    const FlatState<double> x = trajectory.StateAt(t);
    sensor::GroundTruthSample g;
    g.t = t;
    g.p_WI = x.p_WI;
    g.q_WI = x.q_WI;
    if (!d.ground_truth.empty() && d.ground_truth.back().q_WI.dot(g.q_WI) < 0.0)
      g.q_WI.coeffs() = -g.q_WI.coeffs();
    g.v_W = x.v_W;
    g.a_W = x.a_W;
    g.omega_I = x.omega_I;
    g.b_g = b_g;
    g.b_a = b_a;
    d.ground_truth.push_back(g);
    sensor::ImuSample s{t, x.omega_I + b_g, x.a_m + b_a};
    if (options.imu_noise) {
      s.gyro += n.gyro_noise_density / std::sqrt(dt) * imu_rng.Gaussian<3>();
      s.accel += n.accel_noise_density / std::sqrt(dt) * imu_rng.Gaussian<3>();
      b_g += n.gyro_random_walk * std::sqrt(dt) * imu_rng.Gaussian<3>();
      b_a += n.accel_random_walk * std::sqrt(dt) * imu_rng.Gaussian<3>();
    }
    d.imu.push_back(s);
  }

  // The truth at each frame: an IMU sample's, or the trajectory's between two samples (with
  // the biases of the next sample), added to the ground truth.
  // With a time offset t_d, frame k is stamped k / rate and taken at k / rate + t_d: the
  // frames are those whose true time lies in [0, t_end].
  const double t_d = options.time_offset;
  const long first_frame =
      t_d < 0.0 ? static_cast<long>(std::ceil(-t_d * calib.camera_rate - 1e-9)) : 0;
  const double t_last = t_end - calib.camera.height * options.line_time;  // the frame's first row
  const long frames =
      static_cast<long>(std::floor((t_last - t_d) * calib.camera_rate + 1e-9)) + 1 - first_frame;
  std::vector<sensor::GroundTruthSample> frame_truth;
  std::vector<sensor::GroundTruthSample> between;
  for (long k = 0; k < frames; ++k) {
    const double stamp = static_cast<double>(k + first_frame) / calib.camera_rate;
    const double sample =
        t_d == 0.0 ? static_cast<double>(k + first_frame) * calib.imu_rate / calib.camera_rate
                   : (stamp + t_d) * calib.imu_rate;
    const std::size_t i = static_cast<std::size_t>(std::llround(sample));
    if (std::abs(sample - std::round(sample)) < 1e-9 || i >= d.ground_truth.size()) {
      frame_truth.push_back(d.ground_truth[std::min(i, d.ground_truth.size() - 1)]);
      continue;
    }
    const double t = stamp + t_d;
    const FlatState<double> x = trajectory.StateAt(t);
    const sensor::GroundTruthSample& next = d.ground_truth[std::min(
        static_cast<std::size_t>(std::ceil(sample)), d.ground_truth.size() - 1)];
    sensor::GroundTruthSample g = next;
    g.t = t;
    g.p_WI = x.p_WI;
    g.q_WI = x.q_WI;
    if (g.q_WI.dot(next.q_WI) < 0.0) g.q_WI.coeffs() = -g.q_WI.coeffs();
    g.v_W = x.v_W;
    g.a_W = x.a_W;
    g.omega_I = x.omega_I;
    frame_truth.push_back(g);
    between.push_back(g);
  }
  if (!between.empty()) {
    d.ground_truth.insert(d.ground_truth.end(), between.begin(), between.end());
    std::stable_sort(d.ground_truth.begin(), d.ground_truth.end(),
                     [](const sensor::GroundTruthSample& a, const sensor::GroundTruthSample& b) {
                       return a.t < b.t;
                     });
  }
  const auto truth_at = [&](long frame_index) {
    return frame_truth[static_cast<std::size_t>(frame_index)];
  };

  if (options.mode == sensor::SensorMode::kPose) {
    Random pose_rng(DeriveSeed(options.seed, "pose"));
    for (long k = 0; k < frames; ++k) {
      const sensor::GroundTruthSample g = truth_at(k);
      sensor::PoseMeasurement z;
      z.t = t_d == 0.0 ? g.t : static_cast<double>(k + first_frame) / calib.camera_rate;
      z.p_WC = g.p_WI + g.q_WI * calib.T_IC_true.p;
      z.q_WC = (g.q_WI * calib.T_IC_true.q).normalized();
      if (options.pose_noise) {
        z.p_WC += calib.pose_position_noise * pose_rng.Gaussian<3>();
        z.q_WC = (z.q_WC * QuaternionExp<double>(Eigen::Vector3d(calib.pose_orientation_noise *
                                                                 pose_rng.Gaussian<3>())))
                     .normalized();
      }
      d.poses.push_back(z);
    }
    return d;
  }

  // Landmarks, uniform on the sphere around the flight volume's centre.
  Random map_rng(DeriveSeed(options.seed, "landmarks"));
  const Eigen::Vector3d centre(0.0, 0.0, 2.0);
  for (int i = 0; i < options.num_landmarks; ++i) {
    const Eigen::Vector3d dir = map_rng.Gaussian<3>().normalized();
    d.landmarks.push_back({static_cast<std::uint64_t>(i), centre + options.sphere_radius * dir});
  }
  // Frames: keep the visible tracks (lowest ids first), fill up with random visible ones.
  Random select_rng(DeriveSeed(options.seed, "select"));
  Random pixel_rng(DeriveSeed(options.seed, "pixel"));
  std::vector<char> tracked(d.landmarks.size(), 0);
  std::vector<Eigen::Vector2d> px0(d.landmarks.size()), px1(d.landmarks.size());
  const sensor::RigidTransform T_C0C1 = calib.T_C0C1();
  for (long k = 0; k < frames; ++k) {
    const sensor::GroundTruthSample g = truth_at(k);
    const sensor::RigidTransform T_WI{g.p_WI, g.q_WI};
    const sensor::RigidTransform T_WC0 = T_WI * calib.T_IC_true;
    const sensor::RigidTransform T_WC1 = T_WC0 * T_C0C1;
    const Eigen::Matrix3d R0 = T_WC0.q.toRotationMatrix(), R1 = T_WC1.q.toRotationMatrix();
    std::vector<std::uint64_t> kept, candidates;
    for (std::size_t i = 0; i < d.landmarks.size(); ++i) {
      const bool visible = Visible(calib.camera, R0, T_WC0.p, d.landmarks[i].p_W, &px0[i]) &&
                           Visible(calib.camera, R1, T_WC1.p, d.landmarks[i].p_W, &px1[i]);
      if (!visible) {
        tracked[i] = 0;
      } else if (tracked[i]) {
        kept.push_back(i);
      } else {
        candidates.push_back(i);
      }
    }
    const std::size_t N = static_cast<std::size_t>(options.landmarks_per_frame);
    if (kept.size() > N) {
      for (std::size_t j = N; j < kept.size(); ++j) tracked[kept[j]] = 0;
      kept.resize(N);
    }
    // Fisher–Yates on the candidates, then take what is missing.
    for (std::size_t j = candidates.size(); j > 1; --j)
      std::swap(candidates[j - 1], candidates[select_rng.UniformIndex(j)]);
    for (std::size_t j = 0; j < candidates.size() && kept.size() < N; ++j) {
      kept.push_back(candidates[j]);
      tracked[candidates[j]] = 1;
    }
    std::sort(kept.begin(), kept.end());
    sensor::FeatureFrame frame;
    frame.t = static_cast<double>(k + first_frame) / calib.camera_rate;
    if (t_d != 0.0) {
      sensor::FrameTruth truth;
      truth.t = frame.t;
      truth.t_true = g.t;
      truth.time_offset = g.t - frame.t;
      d.frame_truth.push_back(truth);
    }
    for (const std::uint64_t id : kept) {
      for (int c = 0; c < 2; ++c) {
        Eigen::Vector2d pixel = c == 0 ? px0[id] : px1[id];
        if (options.line_time > 0.0) {
          // r ← the row of the pixel at t + r t_r: a contraction by |v̇| t_r (≪ 1).
          for (int step = 0; step < 6; ++step) {
            const double row = std::clamp(pixel.y(), 0.0, double(calib.camera.height));
            const FlatState<double> x = trajectory.StateAt(g.t + row * options.line_time);
            const sensor::RigidTransform T_WC = sensor::RigidTransform{x.p_WI, x.q_WI} *
                                                calib.T_IC_true *
                                                (c == 0 ? sensor::RigidTransform{} : T_C0C1);
            pixel = calib.camera.Project(T_WC.Inverse() * d.landmarks[id].p_W);
          }
        }
        if (options.pixel_noise) pixel += calib.pixel_noise * pixel_rng.Gaussian<2>();
        frame.observations.push_back({c, id, pixel});
      }
    }
    d.frames.push_back(frame);
  }
  return d;
}

InitialState PerturbedInitialState(const sensor::Dataset& dataset, const PriorStdDevs& prior,
                                   std::uint64_t seed) {
  InitialState x = InitialStateFromGroundTruth(dataset);
  Random rng(DeriveSeed(seed, "initial_state"));
  x.imu.p_WI += prior.position * rng.Gaussian<3>();
  x.imu.q_WI =
      (x.imu.q_WI * QuaternionExp<double>(Eigen::Vector3d(prior.orientation * rng.Gaussian<3>())))
          .normalized();
  x.imu.v_W += prior.velocity * rng.Gaussian<3>();
  return x;
}

}  // namespace oat::estimation::testing
