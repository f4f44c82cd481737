#include "oat/estimation/evaluation.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/format.h"
#include "oat/common/so3.h"

namespace oat::estimation {
std::string EvaluationSummary::BriefReport() const {
  char line[400];
  std::snprintf(line, sizeof(line),
                "%d estimates: RMS position error %.4g m, RMS orientation error %.4g rad; final "
                "p_IC error %.4g m, q_IC error %.4g rad; sum of squared p_IC errors %.4g m^2; "
                "mean NEES pose %.3g, T_IC %.3g",
                samples, rms_position_error, rms_orientation_error, final_p_IC_error_norm,
                final_q_IC_error, sum_squared_p_IC_error, mean_nees_pose, mean_nees_extrinsics);
  std::string out = line;
  if (std::isfinite(mean_nees_t_d)) {
    std::snprintf(line, sizeof(line), "; final t_d error %.4g ms, mean NEES t_d %.3g",
                  1e3 * final_t_d_error, mean_nees_t_d);
    out += line;
  }
  return out;
}

Eigen::Matrix<double, 6, 1> PoseTangentError(const Eigen::Vector3d& p_estimate,
                                             const Eigen::Quaterniond& q_estimate,
                                             const Eigen::Vector3d& p_true,
                                             const Eigen::Quaterniond& q_true) {
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = p_true - p_estimate;
  d.tail<3>() = QuaternionLog<double>(q_estimate.conjugate() * q_true);
  return d;
}

bool Nees(const Eigen::Matrix<double, 6, 1>& error, const Eigen::Matrix<double, 6, 6>& covariance,
          double* nees) {
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(covariance);
  if (llt.info() != Eigen::Success) return false;
  *nees = llt.matrixL().solve(error).squaredNorm();
  return std::isfinite(*nees);
}

double TrueTimeOffset(const std::vector<sensor::FrameTruth>& frame_truth, double t) {
  if (frame_truth.empty()) return 0.0;
  if (t <= frame_truth.front().t_true) return frame_truth.front().time_offset;
  if (t >= frame_truth.back().t_true) return frame_truth.back().time_offset;
  const auto after =
      std::upper_bound(frame_truth.begin(), frame_truth.end(), t,
                       [](double time, const sensor::FrameTruth& f) { return time < f.t_true; });
  const sensor::FrameTruth& b = *after;
  const sensor::FrameTruth& a = *(after - 1);
  const double span = b.t_true - a.t_true;
  if (!(span > 0.0)) return b.time_offset;
  const double s = (t - a.t_true) / span;
  return a.time_offset + s * (b.time_offset - a.time_offset);
}

Evaluation EvaluateEstimates(const std::vector<EstimateSample>& estimates,
                             const std::vector<sensor::GroundTruthSample>& ground_truth,
                             const sensor::RigidTransform& T_IC_true,
                             const std::vector<sensor::FrameTruth>& frame_truth) {
  Evaluation out;
  out.samples.reserve(estimates.size());
  EvaluationSummary& s = out.summary;
  double sum_p2 = 0.0, sum_q2 = 0.0, sum_nees_pose = 0.0, sum_nees_ic = 0.0, sum_nees_td = 0.0;
  int count_pose = 0, count_ic = 0, count_td = 0;
  for (const EstimateSample& e : estimates) {
    const sensor::GroundTruthSample g = InterpolateGroundTruth(ground_truth, e.t);
    ErrorSample x;
    x.t = e.t;
    x.position_error = e.p_WI - g.p_WI;
    x.orientation_error = RotationAngle(g.q_WI, e.q_WI);
    x.velocity_error = e.v_W - g.v_W;
    x.p_IC_error = e.p_IC - T_IC_true.p;
    x.p_IC_error_norm = x.p_IC_error.norm();
    x.q_IC_error = RotationAngle(T_IC_true.q, e.q_IC);
    const Eigen::Matrix<double, 6, 1> d_pose = PoseTangentError(e.p_WI, e.q_WI, g.p_WI, g.q_WI);
    Eigen::Matrix<double, 6, 6> P_pose;
    P_pose << e.covariance.block<3, 3>(kOffsetP, kOffsetP),
        e.covariance.block<3, 3>(kOffsetP, kOffsetTheta),
        e.covariance.block<3, 3>(kOffsetTheta, kOffsetP),
        e.covariance.block<3, 3>(kOffsetTheta, kOffsetTheta);
    // A covariance that is not known (NaN: the batch's rank-deficient case) has no NEES.
    const bool known = e.covariance.allFinite();
    if (!known) {
      x.nees_pose = std::numeric_limits<double>::quiet_NaN();
    } else if (!Nees(d_pose, P_pose, &x.nees_pose)) {
      throw Error("evaluation at t = " + ToString(e.t) +
                  ": the pose covariance is not positive definite");
    }
    const Eigen::Matrix<double, 6, 1> d_ic =
        PoseTangentError(e.p_IC, e.q_IC, T_IC_true.p, T_IC_true.q);
    x.has_nees_extrinsics =
        known && Nees(d_ic, e.covariance.block<6, 6>(kOffsetPic, kOffsetPic), &x.nees_extrinsics);
    if (!x.has_nees_extrinsics) x.nees_extrinsics = 0.0;
    x.t_d_error = e.t_d - TrueTimeOffset(frame_truth, e.t);
    const double var_td = e.covariance(kOffsetTimeOffset, kOffsetTimeOffset);
    x.has_nees_t_d = known && var_td > 0.0;
    x.nees_t_d = x.has_nees_t_d ? x.t_d_error * x.t_d_error / var_td : 0.0;
    if (x.has_nees_t_d) {
      sum_nees_td += x.nees_t_d;
      ++count_td;
    }
    sum_p2 += x.position_error.squaredNorm();
    sum_q2 += x.orientation_error * x.orientation_error;
    if (known) {
      sum_nees_pose += x.nees_pose;
      ++count_pose;
    }
    if (x.has_nees_extrinsics) {
      sum_nees_ic += x.nees_extrinsics;
      ++count_ic;
    }
    s.sum_squared_p_IC_error += x.p_IC_error.squaredNorm();
    out.samples.push_back(x);
  }
  s.samples = static_cast<int>(out.samples.size());
  if (s.samples > 0) {
    const ErrorSample& last = out.samples.back();
    s.rms_position_error = std::sqrt(sum_p2 / s.samples);
    s.rms_orientation_error = std::sqrt(sum_q2 / s.samples);
    s.final_position_error = last.position_error.norm();
    s.final_p_IC_error = last.p_IC_error;
    s.final_p_IC_error_norm = last.p_IC_error_norm;
    s.final_q_IC_error = last.q_IC_error;
    s.mean_nees_pose =
        count_pose > 0 ? sum_nees_pose / count_pose : std::numeric_limits<double>::quiet_NaN();
    s.mean_nees_extrinsics = count_ic > 0 ? sum_nees_ic / count_ic : 0.0;
    s.final_t_d_error = last.t_d_error;
    s.mean_nees_t_d =
        count_td > 0 ? sum_nees_td / count_td : std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

Evaluation EvaluateEstimates(const std::vector<EstimateSample>& estimates,
                             const sensor::Dataset& dataset) {
  if (dataset.ground_truth.empty()) {
    throw Error("evaluation: the dataset has no ground truth (ground_truth.csv)");
  }
  return EvaluateEstimates(estimates, dataset.ground_truth, dataset.calibration.T_IC_true,
                           dataset.frame_truth);
}

std::string ErrorsToCsv(const Evaluation& evaluation) {
  std::string out =
      "t,ex,ey,ez,e_theta,evx,evy,evz,epicx,epicy,epicz,epic,e_theta_ic,nees_pose,nees_ic,etd,"
      "nees_td\n";
  for (const ErrorSample& x : evaluation.samples) {
    AppendShortest(&out, x.t);
    for (const double v :
         {x.position_error.x(), x.position_error.y(), x.position_error.z(), x.orientation_error,
          x.velocity_error.x(), x.velocity_error.y(), x.velocity_error.z(), x.p_IC_error.x(),
          x.p_IC_error.y(), x.p_IC_error.z(), x.p_IC_error_norm, x.q_IC_error}) {
      out.push_back(',');
      AppendShortest(&out, v);
    }
    out.push_back(',');
    if (std::isfinite(x.nees_pose)) AppendShortest(&out, x.nees_pose);
    out.push_back(',');
    if (x.has_nees_extrinsics) AppendShortest(&out, x.nees_extrinsics);
    out.push_back(',');
    AppendShortest(&out, x.t_d_error);
    out.push_back(',');
    if (x.has_nees_t_d) AppendShortest(&out, x.nees_t_d);
    out.push_back('\n');
  }
  return out;
}

void WriteErrors(const std::string& path, const Evaluation& evaluation) {
  WriteFileAtomically(path, ErrorsToCsv(evaluation));
}

}  // namespace oat::estimation
