#pragma once

/// The flat outputs of a trajectory at fixed sample times (window starts, IMU steps) from
/// cached spline weights, seeded as forward-mode jets, and the chain of a gradient over them
/// back to the control points (docs/math.md §12.1). The spline is linear in its control
/// points, y^(d)_a(t) = Σ_j w_j^(d)(t) c_{a, i+j}, so a gradient g over the flat-output
/// derivatives at t adds Σ_d g_(d,a) w_j^(d)(t) to ∂J/∂c_{a, i+j}: the jets stay as small as
/// the flat outputs they carry, whatever the spline's order.
///
///     const SampleWeights s = WeightsAt(trajectory.spline(), t, 4);   // once per layout
///     const FlatState<FlatJet> x = FlatnessMap(SeededAttitudeOutputs(FlatOutputs(c, s, t)),
///                                              AngularAcceleration::kSkip);
///     …                                                                // d = ∂J/∂(a, jerk, ψ, ψ̇)
///     ChainAttitudeToControlPoints(d, s, 1.0, &gradient);

#include <Eigen/Core>
#include <array>

#include "oat/common/jet.h"
#include "oat/trajectory/flat_trajectory.h"

namespace oat {

/// Derivatives with respect to the flat outputs that shape the state and input at one time:
/// p (0–2), v (3–5), a (6–8), jerk (9–11), ψ (12), ψ̇ (13).
inline constexpr int kFlatParams = 14;
using LocalJet = Jet<double, kFlatParams>;
/// Derivatives with respect to the flat outputs that shape R, ω and the specific force (the
/// VI model's observability matrix and F): a (0–2), jerk (3–5), ψ, ψ̇.
using FlatJet = Jet<double, 8>;

/// Cached spline weights of one sample time: derivative d of axis a is
/// Σ_j W(j, d) c(a, first + j).
struct SampleWeights {
  int first = 0;
  WeightMatrix W;
};

/// The weights of derivatives 0 … max_d at t.
inline SampleWeights WeightsAt(const FlatTrajectory<double>::Spline& spline, double t, int max_d) {
  const BasisWeights w0 = spline.Weights(t, 0);
  SampleWeights s;
  s.first = w0.first;
  s.W.resize(spline.order(), max_d + 1);
  for (int d = 0; d <= max_d; ++d) s.W.col(d) = spline.Weights(t, d).weights;
  return s;
}

/// Flat outputs as doubles from cached weights.
inline FlatOutputDerivatives<double> FlatOutputs(const Eigen::Matrix4Xd& c, const SampleWeights& s,
                                                 double t) {
  const int k = static_cast<int>(s.W.rows());
  const int num_d = static_cast<int>(s.W.cols());
  double d[4][5] = {};  // [axis][derivative], no heap
  for (int j = 0; j < k; ++j) {
    const auto point = c.col(s.first + j);
    for (int order = 0; order < num_d && order < 5; ++order) {
      const double w = s.W(j, order);
      for (int a = 0; a < 4; ++a) d[a][order] += w * point(a);
    }
  }
  FlatOutputDerivatives<double> y;
  y.t = t;
  y.p = Eigen::Vector3d(d[0][0], d[1][0], d[2][0]);
  y.v = Eigen::Vector3d(d[0][1], d[1][1], d[2][1]);
  y.a = Eigen::Vector3d(d[0][2], d[1][2], d[2][2]);
  y.j = Eigen::Vector3d(d[0][3], d[1][3], d[2][3]);
  y.s = Eigen::Vector3d(d[0][4], d[1][4], d[2][4]);
  y.yaw = d[kYaw][0];
  y.yaw_rate = d[kYaw][1];
  y.yaw_acceleration = d[kYaw][2];
  return y;
}

/// Only a, jerk, ψ and ψ̇ (what FlatAttitude reads; the rest zero) from cached weights with
/// derivatives 0 … 3: 40 products instead of FlatOutputs' 80, at every IMU step.
inline FlatOutputDerivatives<double> AttitudeOutputs(const Eigen::Matrix4Xd& c,
                                                     const SampleWeights& s, double t) {
  const int k = static_cast<int>(s.W.rows());
  double a[3] = {}, j[3] = {}, yaw = 0.0, yaw_rate = 0.0;
  for (int i = 0; i < k; ++i) {
    const double* point = c.col(s.first + i).data();
    const double w2 = s.W(i, 2), w3 = s.W(i, 3);
    for (int axis = 0; axis < 3; ++axis) {
      a[axis] += w2 * point[axis];
      j[axis] += w3 * point[axis];
    }
    yaw += s.W(i, 0) * point[kYaw];
    yaw_rate += s.W(i, 1) * point[kYaw];
  }
  FlatOutputDerivatives<double> y;
  y.t = t;
  y.a = Eigen::Vector3d(a[0], a[1], a[2]);
  y.j = Eigen::Vector3d(j[0], j[1], j[2]);
  y.yaw = yaw;
  y.yaw_rate = yaw_rate;
  return y;
}

/// `y` with p, v, a, jerk, ψ, ψ̇ seeded as the 14 LocalJet variables.
inline FlatOutputDerivatives<LocalJet> SeededFlatOutputs(const FlatOutputDerivatives<double>& y) {
  FlatOutputDerivatives<LocalJet> r;
  r.t = y.t;
  for (int a = 0; a < 3; ++a) {
    r.p(a) = LocalJet::Variable(y.p(a), a, kFlatParams);
    r.v(a) = LocalJet::Variable(y.v(a), 3 + a, kFlatParams);
    r.a(a) = LocalJet::Variable(y.a(a), 6 + a, kFlatParams);
    r.j(a) = LocalJet::Variable(y.j(a), 9 + a, kFlatParams);
    r.s(a) = y.s(a);
  }
  r.yaw = LocalJet::Variable(y.yaw, 12, kFlatParams);
  r.yaw_rate = LocalJet::Variable(y.yaw_rate, 13, kFlatParams);
  r.yaw_acceleration = y.yaw_acceleration;
  return r;
}

/// Adds scale · Σ_p g_p ∂y_p/∂c to `gradient`, for g over the 14 LocalJet variables.
inline void ChainToControlPoints(const std::array<double, kFlatParams>& g, const SampleWeights& s,
                                 double scale, Eigen::Matrix4Xd* gradient) {
  const int k = static_cast<int>(s.W.rows());
  for (int j = 0; j < k; ++j) {
    const int point = s.first + j;
    for (int a = 0; a < 3; ++a) {
      double sum = 0.0;
      for (int d = 0; d < 4 && d < s.W.cols(); ++d) sum += g[3 * d + a] * s.W(j, d);
      (*gradient)(a, point) += scale * sum;
    }
    (*gradient)(kYaw, point) += scale * (g[12] * s.W(j, 0) + g[13] * s.W(j, 1));
  }
}

/// `y` with a, jerk, ψ, ψ̇ seeded as the 8 FlatJet variables.
inline FlatOutputDerivatives<FlatJet> SeededAttitudeOutputs(
    const FlatOutputDerivatives<double>& y) {
  FlatOutputDerivatives<FlatJet> r;
  r.t = y.t;
  for (int a = 0; a < 3; ++a) {
    r.p(a) = y.p(a);
    r.v(a) = y.v(a);
    r.s(a) = y.s(a);
    r.a(a) = FlatJet::Variable(y.a(a), a, 8);
    r.j(a) = FlatJet::Variable(y.j(a), 3 + a, 8);
  }
  r.yaw = FlatJet::Variable(y.yaw, 6, 8);
  r.yaw_rate = FlatJet::Variable(y.yaw_rate, 7, 8);
  r.yaw_acceleration = y.yaw_acceleration;
  return r;
}

/// Adds scale · Σ_p d_p ∂y_p/∂c for d over the 8 FlatJet variables (a, jerk: spline
/// derivatives 2 and 3 of x, y, z; ψ, ψ̇: derivatives 0 and 1 of the yaw).
inline void ChainAttitudeToControlPoints(const std::array<double, 8>& d, const SampleWeights& s,
                                         double scale, Eigen::Matrix4Xd* gradient) {
  const int k = static_cast<int>(s.W.rows());
  for (int j = 0; j < k; ++j) {
    const int point = s.first + j;
    const double w0 = s.W(j, 0), w1 = s.W(j, 1), w2 = s.W(j, 2), w3 = s.W(j, 3);
    for (int a = 0; a < 3; ++a) (*gradient)(a, point) += scale * (d[a] * w2 + d[3 + a] * w3);
    (*gradient)(kYaw, point) += scale * (d[6] * w0 + d[7] * w1);
  }
}

}  // namespace oat
