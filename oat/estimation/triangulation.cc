#include "oat/estimation/triangulation.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "oat/common/error.h"

namespace oat::estimation {
namespace {

/// A view relative to the anchor: p_Ci = R_ACiᵀ (p_A − p_ACi).
struct RelativeView {
  Eigen::Matrix3d R_CA;  ///< R_ACiᵀ
  Eigen::Vector3d p_AC;
  Eigen::Vector2d pixel;
};

std::vector<RelativeView> RelativeViews(const std::vector<TriangulationView>& views) {
  const Eigen::Matrix3d R_AW = views.front().R_WC.transpose();
  const Eigen::Vector3d p_WA = views.front().p_WC;
  std::vector<RelativeView> out;
  out.reserve(views.size());
  for (const TriangulationView& v : views) {
    out.push_back({(R_AW * v.R_WC).transpose(), R_AW * (v.p_WC - p_WA), v.pixel});
  }
  return out;
}

/// Σ squared pixel errors and the Gauss–Newton normal equations at (α, β, ρ).
double Linearize(const sensor::PinholeCamera& camera, const std::vector<RelativeView>& views,
                 const Eigen::Vector3d& abr, Eigen::Matrix3d* JtJ, Eigen::Vector3d* Jtr) {
  if (JtJ != nullptr) JtJ->setZero();
  if (Jtr != nullptr) Jtr->setZero();
  double cost = 0.0;
  const Eigen::Vector3d m(abr.x(), abr.y(), 1.0);
  for (const RelativeView& v : views) {
    const Eigen::Vector3d h = v.R_CA * (m - abr.z() * v.p_AC);
    if (!(h.z() > 0.0)) return std::numeric_limits<double>::infinity();
    const double iz = 1.0 / h.z();
    const Eigen::Vector2d r = v.pixel - Eigen::Vector2d(camera.fx * h.x() * iz + camera.cx,
                                                        camera.fy * h.y() * iz + camera.cy);
    cost += r.squaredNorm();
    if (JtJ == nullptr) continue;
    Eigen::Matrix<double, 2, 3> dpi_dh;
    dpi_dh << camera.fx * iz, 0.0, -camera.fx * h.x() * iz * iz, 0.0, camera.fy * iz,
        -camera.fy * h.y() * iz * iz;
    Eigen::Matrix3d dh;
    dh.col(0) = v.R_CA.col(0);
    dh.col(1) = v.R_CA.col(1);
    dh.col(2) = -v.R_CA * v.p_AC;
    const Eigen::Matrix<double, 2, 3> J = dpi_dh * dh;  // ∂π/∂(α, β, ρ); residual = z − π
    *JtJ += J.transpose() * J;
    *Jtr += J.transpose() * r;
  }
  return cost;
}

}  // namespace

Eigen::Vector3d SymmetricEigenvalues(const Eigen::Matrix3d& A) {
  // Smith (1961): the eigenvalues of A = q I + p B are q + 2p cos(φ + 2πk/3) with
  // cos 3φ = det(B) / 2.
  const double p1 = A(0, 1) * A(0, 1) + A(0, 2) * A(0, 2) + A(1, 2) * A(1, 2);
  const double q = A.trace() / 3.0;
  if (p1 == 0.0) {
    Eigen::Vector3d d = A.diagonal();
    std::sort(d.data(), d.data() + 3);
    return d;
  }
  const double p2 = (A(0, 0) - q) * (A(0, 0) - q) + (A(1, 1) - q) * (A(1, 1) - q) +
                    (A(2, 2) - q) * (A(2, 2) - q) + 2.0 * p1;
  const double p = std::sqrt(p2 / 6.0);
  const Eigen::Matrix3d B = (A - q * Eigen::Matrix3d::Identity()) / p;
  const double half_det = std::clamp(B.determinant() / 2.0, -1.0, 1.0);
  const double phi = std::acos(half_det) / 3.0;
  const double largest = q + 2.0 * p * std::cos(phi);
  const double smallest = q + 2.0 * p * std::cos(phi + 2.0 * std::numbers::pi / 3.0);
  return {smallest, 3.0 * q - largest - smallest, largest};
}

void TriangulationOptions::Validate(const std::string& prefix) const {
  const auto field = [&](std::string_view name) { return JoinFieldPath(prefix, name); };
  if (max_iterations < 0) ThrowFieldError(field("max_iterations"), max_iterations, "must be >= 0");
  if (!(max_condition > 1.0)) ThrowFieldError(field("max_condition"), max_condition, "must be > 1");
  CheckPositive(field("min_depth"), min_depth);
  if (!(max_depth > min_depth))
    ThrowFieldError(field("max_depth"), max_depth, "must be > min_depth");
  CheckPositive(field("max_rms_reprojection_error"), max_rms_reprojection_error);
}

TriangulationResult TriangulateLinear(const sensor::PinholeCamera& camera,
                                      const std::vector<TriangulationView>& views,
                                      const TriangulationOptions& options) {
  TriangulationResult result;
  if (views.size() < 2) return result;
  const std::vector<RelativeView> rel = RelativeViews(views);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const RelativeView& v : rel) {
    const Eigen::Vector3d ray = (v.R_CA.transpose() * camera.Unproject(v.pixel)).normalized();
    const Eigen::Matrix3d N = Eigen::Matrix3d::Identity() - ray * ray.transpose();
    A += N;
    b += N * v.p_AC;
  }
  const Eigen::Vector3d lambda = SymmetricEigenvalues(A);  // ascending
  if (!(lambda(0) > 0.0) || lambda(2) / lambda(0) > options.max_condition) {
    result.status = TriangulationStatus::kNoParallax;
    return result;
  }
  const Eigen::Vector3d p_A = A.ldlt().solve(b);
  result.p_W = views.front().R_WC * p_A + views.front().p_WC;
  result.status = TriangulationStatus::kSuccess;
  return result;
}

TriangulationResult Triangulate(const sensor::PinholeCamera& camera,
                                const std::vector<TriangulationView>& views,
                                const TriangulationOptions& options) {
  TriangulationResult result = TriangulateLinear(camera, views, options);
  if (!result.ok()) return result;
  const std::vector<RelativeView> rel = RelativeViews(views);
  const Eigen::Vector3d p_A0 = views.front().R_WC.transpose() * (result.p_W - views.front().p_WC);
  if (!(p_A0.z() > options.min_depth)) {
    result.status = TriangulationStatus::kBadDepth;
    return result;
  }
  Eigen::Vector3d abr(p_A0.x() / p_A0.z(), p_A0.y() / p_A0.z(), 1.0 / p_A0.z());
  Eigen::Matrix3d JtJ;
  Eigen::Vector3d Jtr;
  double cost = Linearize(camera, rel, abr, &JtJ, &Jtr);
  double lambda = 1e-6;
  for (int iteration = 0; iteration < options.max_iterations && std::isfinite(cost); ++iteration) {
    Eigen::Matrix3d damped = JtJ;
    damped.diagonal() *= 1.0 + lambda;
    const Eigen::Vector3d step = damped.ldlt().solve(Jtr);
    const Eigen::Vector3d candidate = abr + step;
    const double new_cost = Linearize(camera, rel, candidate, nullptr, nullptr);
    if (new_cost < cost) {
      abr = candidate;
      const double old_cost = cost;
      cost = Linearize(camera, rel, abr, &JtJ, &Jtr);
      lambda = std::max(lambda / 10.0, 1e-10);
      if (old_cost - cost < 1e-12 * (1.0 + old_cost) || step.norm() < 1e-12 * abr.norm()) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e6) break;
    }
  }
  result.rms_reprojection_error = std::sqrt(cost / (2.0 * static_cast<double>(views.size())));
  const Eigen::Vector3d p_A = Eigen::Vector3d(abr.x(), abr.y(), 1.0) / abr.z();
  result.p_W = views.front().R_WC * p_A + views.front().p_WC;
  if (!(abr.z() > 0.0) || !(p_A.z() <= options.max_depth) || !std::isfinite(cost)) {
    result.status = TriangulationStatus::kBadDepth;
    return result;
  }
  for (const RelativeView& v : rel) {
    if (!((v.R_CA * (p_A - v.p_AC)).z() > options.min_depth)) {
      result.status = TriangulationStatus::kBadDepth;
      return result;
    }
  }
  if (result.rms_reprojection_error > options.max_rms_reprojection_error) {
    result.status = TriangulationStatus::kLargeReprojectionError;
  }
  return result;
}

}  // namespace oat::estimation
