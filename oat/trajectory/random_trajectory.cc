#include "oat/trajectory/random_trajectory.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "oat/common/constants.h"
#include "oat/common/limits.h"
#include "oat/trajectory/acceleration_cost.h"

namespace oat {
namespace {

/// Uniform in [0, 1) from the top 53 bits, so the stream is the same on every platform
/// (std::uniform_real_distribution is implementation-defined).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

Eigen::Vector4d UniformBox(std::mt19937_64& rng, const Eigen::Vector4d& lo,
                           const Eigen::Vector4d& hi) {
  Eigen::Vector4d v;
  for (int i = 0; i < 4; ++i) v(i) = lo(i) + (hi(i) - lo(i)) * Uniform01(rng);
  return v;
}

}  // namespace

void RandomTrajectoryOptions::Validate() const {
  if (order < 2 || order > kMaxSplineOrder) {
    throw Error("order = " + std::to_string(order) + ": must be in [2, " +
                std::to_string(kMaxSplineOrder) + "]");
  }
  if (num_control_points < 2 * order) {
    throw Error("num_control_points = " + std::to_string(num_control_points) +
                ": must be at least 2 * order = " + std::to_string(2 * order) +
                " (k start and k end control points)");
  }
  if (!(std::isfinite(knot_spacing) && knot_spacing > 0.0)) {
    throw Error("knot_spacing = " + ToString(knot_spacing) + ": must be > 0");
  }
  if (!std::isfinite(t0)) throw Error("t0 = " + ToString(t0) + ": must be finite");
  FlatTrajectory<double>::CheckLayout(t0, knot_spacing, num_control_points, order);
  for (int i = 0; i < 4; ++i) {
    const std::string axis = std::string("[") + FlatAxisName(i) + "]";
    if (!std::isfinite(start(i))) {
      throw Error("start" + axis + " = " + ToString(start(i)) + ": must be finite");
    }
    if (!(std::isfinite(end_min(i)) && std::isfinite(end_max(i)) && end_min(i) <= end_max(i))) {
      throw Error("end_min" + axis + " = " + ToString(end_min(i)) + ", end_max" + axis + " = " +
                  ToString(end_max(i)) + ": must be finite with end_min <= end_max");
    }
    if (!(std::isfinite(excursion(i)) && excursion(i) >= 0.0)) {
      throw Error("excursion" + axis + " = " + ToString(excursion(i)) + ": must be >= 0");
    }
    // Every control point lies within the start, the end box and the excursion about them:
    // bounded here, an absurd value is blamed on its option, not on a control point.
    const double bound = i == kYaw ? limits::kMaxYaw : limits::kMaxPosition;
    const std::string within =
        ToString(bound) + (i == kYaw ? " rad" : " m") + " (docs/file_formats.md, \"Limits\")";
    for (const auto& [name, value] :
         {std::pair{"start", start(i)}, {"end_min", end_min(i)}, {"end_max", end_max(i)}}) {
      if (!(std::abs(value) <= bound)) {
        throw Error(name + axis + " = " + ToString(value) + ": must be within ±" + within);
      }
    }
    const double reach = std::max({std::abs(start(i)), std::abs(end_min(i)), std::abs(end_max(i))});
    if (!(reach + excursion(i) <= bound)) {
      throw Error("excursion" + axis + " = " + ToString(excursion(i)) +
                  ": the free control points would reach " + ToString(reach + excursion(i)) +
                  "; start, end and excursion must stay within ±" + within);
    }
  }
  if (!(shrink > 0.0 && shrink < 1.0)) {
    throw Error("shrink = " + ToString(shrink) + ": must be in (0, 1)");
  }
  if (max_attempts < 1 || max_attempts > kMaxRandomAttempts) {
    throw Error("max_attempts = " + std::to_string(max_attempts) + ": must be in [1, " +
                std::to_string(kMaxRandomAttempts) + "]");
  }
  try {
    limits.Validate();
  } catch (const Error& e) {
    throw Error(std::string("limits.") + e.what());
  }
  if (limits.a_max(kZ) >= kGravity) {
    throw Error("limits.a_max[z] = " + ToString(limits.a_max(kZ)) +
                ": must be below g = 9.81 m/s², or the vehicle could be asked "
                "to fall freely (zero thrust)");
  }
}

RandomTrajectory GenerateRandomTrajectory(const RandomTrajectoryOptions& options) {
  try {
    options.Validate();
  } catch (const Error& e) {
    throw Error(std::string("random trajectory: ") + e.what());
  }
  std::mt19937_64 rng(options.seed);
  const int n = options.num_control_points;
  const int k = options.order;
  // Free control points are k … n − k − 1; the smoothstep runs from the last start point
  // (index k − 1) to the first end point (index n − k).
  const int span = n - 2 * k + 1;
  const auto make = [&](const Eigen::Vector4d& end, const Eigen::Matrix4Xd& noise, double scale) {
    Eigen::Matrix4Xd c(4, n);
    for (int i = 0; i < n; ++i) {
      if (i < k) {
        c.col(i) = options.start;
      } else if (i >= n - k) {
        c.col(i) = end;
      } else {
        const double s = static_cast<double>(i - (k - 1)) / span;
        const double blend = s * s * (3.0 - 2.0 * s);
        c.col(i) = options.start + blend * (end - options.start) +
                   scale * options.excursion.cwiseProduct(noise.col(i - k));
      }
    }
    return FlatTrajectory<double>(k, options.t0, options.knot_spacing, c);
  };
  const auto feasible = [&](const FlatTrajectory<double>& trajectory, const Eigen::Vector4d& end) {
    return CheckMotionConstraints(trajectory, options.limits, options.start, end).Satisfied();
  };

  const int num_free = n - 2 * k;
  for (int end_attempt = 0; end_attempt < options.max_attempts; ++end_attempt) {
    const Eigen::Vector4d end = UniformBox(rng, options.end_min, options.end_max);
    if (!feasible(make(end, Eigen::Matrix4Xd::Zero(4, num_free), 0.0), end)) continue;
    double scale = 1.0;
    for (int draw = 1; draw <= options.max_attempts; ++draw, scale *= options.shrink) {
      Eigen::Matrix4Xd noise(4, num_free);
      for (int i = 0; i < noise.size(); ++i) noise.data()[i] = 2.0 * Uniform01(rng) - 1.0;
      FlatTrajectory<double> trajectory = make(end, noise, scale);
      if (feasible(trajectory, end)) {
        return {std::move(trajectory), options.start, end, draw, scale};
      }
    }
    // Unreachable in practice (the perturbation shrinks towards the feasible base path),
    // but keep the base path rather than fail.
    return {make(end, Eigen::Matrix4Xd::Zero(4, num_free), 0.0), options.start, end,
            options.max_attempts, 0.0};
  }
  throw Error(
      "random trajectory: no end in the box end_min = " + ToString(options.end_min.transpose()) +
      ", end_max = " + ToString(options.end_max.transpose()) +
      " is reachable from start = " + ToString(options.start.transpose()) +
      " within limits.v_max = " + ToString(options.limits.v_max.transpose()) +
      " and limits.a_max = " + ToString(options.limits.a_max.transpose()) + " using " +
      std::to_string(n) + " control points " + ToString(options.knot_spacing) +
      " s apart; raise the limits, add control points or shrink the box");
}

void CostMatchedOptions::Validate() const {
  if (!(std::isfinite(target_cost) && target_cost > 0.0)) {
    ThrowFieldError("target_cost", target_cost, "must be finite and > 0 [m²/s⁴]");
  }
  if (!(tolerance > 0.0 && tolerance < 1.0)) {
    ThrowFieldError("tolerance", tolerance, "must be in (0, 1)");
  }
  if (burn_in < 0 || burn_in > 100000000) {
    ThrowFieldError("burn_in", burn_in, "must be in [0, 1e8]");
  }
  if (max_approach_steps < 1 || max_approach_steps > 100000000) {
    ThrowFieldError("max_approach_steps", max_approach_steps, "must be in [1, 1e8]");
  }
}

namespace internal {
namespace {
/// The largest violation of the limits accepted in the sampler's start [m, m/s, m/s²].
constexpr double kStartTolerance = 1e-6;
}  // namespace

ShellHitAndRun::ShellHitAndRun(const MotionPolytope& polytope, Eigen::MatrixXd D, Eigen::MatrixXd F,
                               Eigen::VectorXd x, std::uint64_t seed)
    : polytope_(polytope), D_(std::move(D)), F_(std::move(F)), x_(std::move(x)), rng_(seed) {
  Refresh();
}

void ShellHitAndRun::Refresh() {
  Ax_ = polytope_.A * x_;
  Dx_ = D_ * x_;
  steps_since_refresh_ = 0;
}

void ShellHitAndRun::Step(double lower, double upper) {
  const Eigen::Index n = x_.size();
  z_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) z_(i) = rng_.Gaussian();
  d_.noalias() = F_ * z_;
  // The chord of the linear constraints: t with lo ≤ v + t w ≤ hi for every bound and row.
  double t_min = -std::numeric_limits<double>::infinity();
  double t_max = std::numeric_limits<double>::infinity();
  const auto cut = [&](double v, double w, double lo, double hi) {
    if (w == 0.0) return;
    double a = (lo - v) / w, b = (hi - v) / w;
    if (a > b) std::swap(a, b);
    t_min = std::max(t_min, std::min(a, 0.0));  // 0: the current point, feasible up to rounding
    t_max = std::min(t_max, std::max(b, 0.0));
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    cut(x_(i), d_(i), polytope_.x_lower(i), polytope_.x_upper(i));
  }
  Ad_ = polytope_.A * d_;
  for (Eigen::Index r = 0; r < Ad_.size(); ++r) {
    cut(Ax_(r), Ad_(r), polytope_.g_lower(r), polytope_.g_upper(r));
  }
  // The shell: J(t) = α t² + β t + γ within [L, U].
  Dd_ = D_ * d_;
  const double alpha = Dd_.squaredNorm(), beta = 2.0 * Dx_.dot(Dd_), gamma = Dx_.squaredNorm();
  // Roots of α t² + β t + (γ − c), sorted; false when there are none.
  // For the upper bound γ ≤ c, so disc ≥ β² ≥ 0 but for rounding: `at_least_tangent` keeps a
  // (rounded) negative disc as the tangent point t = −β / 2α instead of dropping the bound.
  const auto roots = [&](double c, double* r1, double* r2, bool at_least_tangent = false) {
    double disc = beta * beta - 4.0 * alpha * (gamma - c);
    if (at_least_tangent) disc = std::max(disc, 0.0);
    if (!(alpha > 0.0) || disc < 0.0 || (disc == 0.0 && !at_least_tangent)) return false;
    const double q = -0.5 * (beta + std::copysign(std::sqrt(disc), beta));
    *r1 = q / alpha;
    *r2 = q != 0.0 ? (gamma - c) / q : -*r1;
    if (*r1 > *r2) std::swap(*r1, *r2);
    return true;
  };
  double r1 = 0.0, r2 = 0.0;
  if (roots(upper, &r1, &r2, /*at_least_tangent=*/true)) {
    t_min = std::max(t_min, std::min(r1, 0.0));
    t_max = std::min(t_max, std::max(r2, 0.0));
  }
  if (!(std::isfinite(t_min) && std::isfinite(t_max))) {
    throw Error("cost-matched sampler: the feasible set is unbounded along a direction");
  }
  // Cut out (s1, s2), where J < L, leaving up to two pieces [t_min, a] and [b, t_max].
  double a = t_max, b = t_max;
  double s1 = 0.0, s2 = 0.0;
  if (roots(lower, &s1, &s2) && s2 > t_min && s1 < t_max) {
    a = std::max(t_min, std::min(s1, t_max));
    b = std::min(t_max, std::max(s2, t_min));
  }
  const double first = a - t_min, second = t_max - b;
  if (!(first + second > 0.0)) return;  // a degenerate chord: stay
  const double u = rng_.Uniform01() * (first + second);
  const double t = u < first ? t_min + u : b + (u - first);
  x_ += t * d_;
  Ax_ += t * Ad_;
  Dx_ += t * Dd_;
  if (++steps_since_refresh_ == 256) Refresh();  // against drift of the running products
}

Eigen::MatrixXd PolytopeDirectionFactor(const MotionPolytope& polytope) {
  const Eigen::Index n = polytope.x_lower.size();
  std::vector<bool> fixed(static_cast<size_t>(n), false);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double w = polytope.x_upper(i) - polytope.x_lower(i);
    if (w == 0.0) fixed[static_cast<size_t>(i)] = true;
    if (std::isfinite(w) && w > 0.0) M(i, i) += 1.0 / (w * w);
  }
  const Eigen::MatrixXd A = polytope.A;
  for (Eigen::Index r = 0; r < A.rows(); ++r) {
    const double w = polytope.g_upper(r) - polytope.g_lower(r);
    if (std::isfinite(w) && w > 0.0)
      M.selfadjointView<Eigen::Lower>().rankUpdate(A.row(r).transpose(), 1.0 / (w * w));
  }
  M.triangularView<Eigen::StrictlyUpper>() = M.transpose();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (fixed[static_cast<size_t>(i)]) {
      M.row(i).setZero();
      M.col(i).setZero();
      M(i, i) = 1.0;
    }
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(M);
  if (llt.info() != Eigen::Success) throw Error("cost-matched sampler: the polytope is unbounded");
  Eigen::MatrixXd F = llt.solve(Eigen::MatrixXd::Identity(n, n)).llt().matrixL();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (fixed[static_cast<size_t>(i)]) F.row(i).setZero();
  }
  return F;
}

}  // namespace internal

CostMatchedTrajectory SampleCostMatchedTrajectory(const FlatTrajectory<double>& from,
                                                  const FlatTrajectory<double>& interior,
                                                  const Eigen::Vector4d& y_start,
                                                  const Eigen::Vector4d& y_end,
                                                  const MotionLimits& limits,
                                                  const CostMatchedOptions& options) {
  try {
    options.Validate();
    limits.Validate();
  } catch (const Error& e) {
    throw Error(std::string("cost-matched sampler: ") + e.what());
  }
  const int n = from.num_control_points(), k = from.order();
  const MotionPolytope polytope =
      BuildMotionPolytope(k, n, from.knot_spacing(), limits, y_start, y_end, /*fix_yaw=*/false);
  if (interior.num_control_points() != n || interior.order() != k) {
    throw Error("cost-matched sampler: the interior trajectory has another layout");
  }
  const Eigen::VectorXd x_from = from.control_points().reshaped();
  const Eigen::VectorXd x_in = interior.control_points().reshaped();
  const double violation = polytope.MaxViolation(x_from);
  if (!(violation <= internal::kStartTolerance)) {
    throw Error("cost-matched sampler: the start trajectory violates the limits by " +
                ToString(violation) + " (more than " + ToString(internal::kStartTolerance) + ")");
  }
  // Strictly inside every inequality; a zero-width bound (ε = 0) is an equality the chain
  // keeps (its direction component is zero), which the start meets to kStartTolerance.
  const auto strict_violation = [&](const Eigen::VectorXd& v) {
    return polytope.MaxViolation(v, /*skip_equalities=*/true);
  };
  Eigen::VectorXd x;
  for (const double lambda : {1e-3, 1e-2, 0.05, 0.2, 0.5}) {
    x = (1.0 - lambda) * x_from + lambda * x_in;
    if (strict_violation(x) < 0.0) break;
    x.resize(0);
  }
  if (x.size() == 0) {
    throw Error(
        "cost-matched sampler: no start strictly inside the limits between the "
        "trajectory and the interior one (their margin " +
        ToString(-strict_violation(x_in)) + ")");
  }
  internal::ShellHitAndRun chain(polytope, KnotAccelerationMatrix(from),
                                 internal::PolytopeDirectionFactor(polytope), std::move(x),
                                 options.seed);
  const double lower = (1.0 - options.tolerance) * options.target_cost;
  const double upper = (1.0 + options.tolerance) * options.target_cost;
  const double envelope = KnotAccelerationEnvelope(from, limits);
  if (lower > envelope) {
    throw Error("cost-matched sampler: the target J_knot " + ToString(options.target_cost) +
                " m²/s⁴ (less " + ToString(100.0 * options.tolerance) +
                " %) exceeds the largest cost the limits allow, the envelope " +
                ToString(envelope) + " m²/s⁴");
  }
  CostMatchedTrajectory result{from, 0.0, 0};
  // Closeness in ratio: a huge target makes every absolute difference the same number.
  const auto distance = [&](double cost) { return std::abs(std::log(cost / options.target_cost)); };
  double best = chain.cost();  // the closest cost to the shell met on the way
  while (chain.cost() < lower || chain.cost() > upper) {
    if (result.approach_steps == options.max_approach_steps) {
      throw Error(
          "cost-matched sampler: no trajectory with J_knot within " +
          ToString(100.0 * options.tolerance) + " % of " + ToString(options.target_cost) +
          " m²/s⁴ reached in max_approach_steps = " + std::to_string(options.max_approach_steps) +
          " steps (closest " + ToString(best) + ", start " + ToString(KnotAccelerationCost(from)) +
          ", envelope " + ToString(envelope) + "); the target may be beyond what the limits allow");
    }
    // Climb within {J ≥ J(x)}, or descend within {J ≤ J(x)}, never leaving the other bound.
    const double J = chain.cost();
    if (J < lower) {
      chain.Step(J, upper);
    } else {
      chain.Step(lower, J);
    }
    if (distance(chain.cost()) < distance(best)) best = chain.cost();
    ++result.approach_steps;
  }
  for (int i = 0; i < options.burn_in; ++i) chain.Step(lower, upper);
  result.trajectory =
      FlatTrajectory<double>(k, from.t0(), from.knot_spacing(), chain.x().reshaped(4, n));
  result.cost = KnotAccelerationCost(result.trajectory);
  return result;
}

}  // namespace oat
