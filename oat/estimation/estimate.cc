#include "oat/estimation/estimate.h"

#include <algorithm>
#include <cmath>

#include "oat/common/error.h"
#include "oat/common/yaml.h"

namespace oat::estimation {

sensor::GroundTruthSample InterpolateGroundTruth(
    const std::vector<sensor::GroundTruthSample>& ground_truth, double t) {
  if (ground_truth.empty()) throw Error("ground truth: no samples to interpolate");
  if (!(t >= ground_truth.front().t && t <= ground_truth.back().t)) {
    throw Error("ground truth: t = " + ToString(t) + " is outside its time range [" +
                ToString(ground_truth.front().t) + ", " + ToString(ground_truth.back().t) + "]");
  }
  // First sample with time > t; the bracket is [it − 1, it].
  const auto it =
      std::upper_bound(ground_truth.begin(), ground_truth.end(), t,
                       [](double time, const sensor::GroundTruthSample& g) { return time < g.t; });
  if (it == ground_truth.end()) return ground_truth.back();
  const sensor::GroundTruthSample& a = *(it - 1);
  const sensor::GroundTruthSample& b = *it;
  const double span = b.t - a.t;
  const double s = span > 0.0 ? (t - a.t) / span : 0.0;
  sensor::GroundTruthSample g;
  g.t = t;
  g.p_WI = a.p_WI + s * (b.p_WI - a.p_WI);
  g.q_WI = a.q_WI.slerp(s, b.q_WI).normalized();
  g.v_W = a.v_W + s * (b.v_W - a.v_W);
  g.a_W = a.a_W + s * (b.a_W - a.a_W);
  g.omega_I = a.omega_I + s * (b.omega_I - a.omega_I);
  g.b_g = a.b_g + s * (b.b_g - a.b_g);
  g.b_a = a.b_a + s * (b.b_a - a.b_a);
  return g;
}

InitialState InitialStateFromGroundTruth(const sensor::Dataset& dataset) {
  if (dataset.ground_truth.empty()) {
    throw Error(
        "initial state: the dataset has no ground truth (ground_truth.csv), so the IMU state "
        "cannot start at the truth (docs/math.md §10); give an InitialState explicitly");
  }
  const bool stereo = dataset.calibration.mode == sensor::SensorMode::kStereo;
  if (stereo ? dataset.frames.empty() : dataset.poses.empty()) {
    throw Error(std::string("initial state: the dataset has no ") +
                (stereo ? "feature frames" : "pose measurements"));
  }
  const double t0 = stereo ? dataset.frames.front().t : dataset.poses.front().t;
  const sensor::GroundTruthSample g = InterpolateGroundTruth(dataset.ground_truth, t0);
  InitialState x;
  x.t = t0;
  x.imu.p_WI = g.p_WI;
  x.imu.q_WI = g.q_WI;
  x.imu.v_W = g.v_W;
  x.T_IC = dataset.calibration.T_IC_initial;
  return x;
}

CalibratedRig Calibrate(const sensor::Calibration& rig, const EstimateSample& estimate) {
  CalibratedRig c;
  c.t = estimate.t;
  c.covariance = estimate.covariance.block<6, 6>(kOffsetPic, kOffsetPic);
  if (!estimate.p_IC.allFinite() || !estimate.q_IC.coeffs().allFinite() ||
      !c.covariance.allFinite()) {
    throw Error("calibrated rig: the estimate at t = " + ToString(estimate.t) +
                " has a non-finite T_IC or covariance");
  }
  c.sigma_p_IC = c.covariance.diagonal().head<3>().cwiseMax(0.0).cwiseSqrt();
  c.sigma_q_IC = c.covariance.diagonal().tail<3>().cwiseMax(0.0).cwiseSqrt();
  // A rig that calibrated nothing is not a calibration: T_IC held fixed (σ = 0), or no
  // measurement informed it (its σ still the prior's: no update, e.g. a rig that does not
  // fit the data).
  if (c.sigma_p_IC.maxCoeff() == 0.0 && c.sigma_q_IC.maxCoeff() == 0.0) {
    throw Error(
        "calibrated rig: T_IC was held at its guess (fixed extrinsics): nothing was "
        "calibrated");
  }
  const double tolerance = 1.0 - 1e-9;
  if ((c.sigma_p_IC.array() >= tolerance * rig.prior_std_p_IC).all() &&
      (c.sigma_q_IC.array() >= tolerance * rig.prior_std_q_IC).all()) {
    throw Error("calibrated rig: the estimate's sigma of T_IC is still its prior's (p_IC " +
                ToString(rig.prior_std_p_IC) + " m, q_IC " + ToString(rig.prior_std_q_IC) +
                " rad): no measurement informed it (did the filter update? does the rig fit "
                "the data?)");
  }
  c.rig = rig;
  c.rig.T_IC_initial = {estimate.p_IC, estimate.q_IC.normalized()};
  c.rig.T_IC_true = c.rig.T_IC_initial;
  c.rig.prior_std_p_IC = c.sigma_p_IC.maxCoeff();
  c.rig.prior_std_q_IC = c.sigma_q_IC.maxCoeff();
  // A calibrated time offset becomes the rig's, its σ the prior of the next calibration; one
  // held fixed stays the rig's own.
  const double var_td = estimate.covariance(kOffsetTimeOffset, kOffsetTimeOffset);
  if (var_td > 0.0) {
    if (!std::isfinite(estimate.t_d) || !std::isfinite(var_td)) {
      throw Error("calibrated rig: the estimate at t = " + ToString(estimate.t) +
                  " has a non-finite time offset or variance");
    }
    c.sigma_t_d = std::sqrt(var_td);
    c.rig.timeshift_cam_imu = estimate.t_d;
    c.rig.timeshift_prior_std = std::max(*c.sigma_t_d, sensor::kMinTimeOffsetStd);
  }
  return c;
}

std::string CalibratedRigText(const CalibratedRig& c, const YAML::Node& origin) {
  YAML::Node metadata;
  metadata["generator"] = "oat estimate";
  for (const auto& entry : origin) metadata[entry.first.Scalar()] = entry.second;
  metadata["t"] = yaml::Number(c.t);
  metadata["sigma_p_IC"] = yaml::VectorNode(c.sigma_p_IC);              // [m] per axis
  metadata["sigma_q_IC"] = yaml::VectorNode(c.sigma_q_IC);              // [rad] per axis
  if (c.sigma_t_d) metadata["sigma_t_d"] = yaml::Number(*c.sigma_t_d);  // [s]
  YAML::Node covariance(YAML::NodeType::Sequence);
  for (int r = 0; r < 6; ++r)
    covariance.push_back(yaml::VectorNode(c.covariance.row(r).transpose()));
  metadata["covariance_T_IC"] = covariance;  // p_IC then q_IC, SI
  return "# A rig calibrated by oat estimate (docs/file_formats.md, \"The calibrated rig\"): T_IC\n"
         "# is the estimator's final estimate (as extrinsics.initial and .true), prior_std_* its\n"
         "# largest sigma per axis; quaternions are (x, y, z, w).\n" +
         sensor::CalibrationToYaml(c.rig, metadata);
}

}  // namespace oat::estimation
