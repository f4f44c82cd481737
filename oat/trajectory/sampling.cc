#include "oat/trajectory/sampling.h"

#include <cmath>

#include "oat/common/format.h"

namespace oat {

std::vector<TrajectorySample> SampleTrajectory(const FlatTrajectory<double>& trajectory,
                                               double rate_hz) {
  if (!(std::isfinite(rate_hz) && rate_hz > 0.0)) ThrowFieldError("rate", rate_hz, "must be > 0");
  const double period = 1.0 / rate_hz;
  const double intervals = std::floor(trajectory.duration() * rate_hz + 1e-9);
  limits::CheckWorkSize("rate", ToString(rate_hz), intervals + 1,
                        "samples over " + ToString(trajectory.duration()) + " s",
                        limits::kMaxTrajectorySamples, limits::kBytesPerSample);
  const auto count = static_cast<long>(intervals) + 1;
  std::vector<double> times(static_cast<size_t>(count));
  for (long i = 0; i < count; ++i) {
    times[static_cast<size_t>(i)] = std::min(trajectory.t0() + i * period, trajectory.t_end());
  }
  return SampleTrajectoryAt(trajectory, times);
}

std::vector<TrajectorySample> SampleTrajectoryAt(const FlatTrajectory<double>& trajectory,
                                                 const std::vector<double>& times) {
  limits::CheckWorkSize("times", std::to_string(times.size()) + " times",
                        static_cast<double>(times.size()), "samples", limits::kMaxTrajectorySamples,
                        limits::kBytesPerSample);
  std::vector<TrajectorySample> samples;
  samples.reserve(times.size());
  for (size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    if (!(t >= trajectory.t0() && t <= trajectory.t_end())) {
      ThrowFieldError("times[" + std::to_string(i) + "]", t,
                      "must be in the trajectory's [t0, t_end] = [" + ToString(trajectory.t0()) +
                          ", " + ToString(trajectory.t_end()) + "] s");
    }
    TrajectorySample sample{t, trajectory.StateAt(t)};
    if (!samples.empty() && samples.back().state.q_WI.dot(sample.state.q_WI) < 0.0) {
      sample.state.q_WI.coeffs() *= -1.0;
    }
    samples.push_back(std::move(sample));
  }
  return samples;
}

std::string SamplesToCsv(const std::vector<TrajectorySample>& samples) {
  std::string out =
      "t,px,py,pz,qx,qy,qz,qw,vx,vy,vz,ax,ay,az,wx,wy,wz,alphax,alphay,alphaz,amx,amy,amz,"
      "thrust\n";
  for (const TrajectorySample& s : samples) {
    const FlatState<double>& x = s.state;
    AppendShortestRow(
        &out,
        {s.t,           x.p_WI.x(),    x.p_WI.y(),    x.p_WI.z(),    x.q_WI.x(),    x.q_WI.y(),
         x.q_WI.z(),    x.q_WI.w(),    x.v_W.x(),     x.v_W.y(),     x.v_W.z(),     x.a_W.x(),
         x.a_W.y(),     x.a_W.z(),     x.omega_I.x(), x.omega_I.y(), x.omega_I.z(), x.alpha_I.x(),
         x.alpha_I.y(), x.alpha_I.z(), x.a_m.x(),     x.a_m.y(),     x.a_m.z(),     x.thrust},
        ',');
  }
  return out;
}

std::string SamplesToTum(const std::vector<TrajectorySample>& samples) {
  std::string out = "# t px py pz qx qy qz qw\n";
  for (const TrajectorySample& s : samples) {
    const FlatState<double>& x = s.state;
    AppendShortestRow(
        &out,
        {s.t, x.p_WI.x(), x.p_WI.y(), x.p_WI.z(), x.q_WI.x(), x.q_WI.y(), x.q_WI.z(), x.q_WI.w()},
        ' ');
  }
  return out;
}

}  // namespace oat
