#pragma once

/// SO(3) and unit-quaternion helpers (docs/architecture.md §3). Quaternions are Hamilton (Eigen); a
/// perturbation is local (right): q ⊞ δθ = q ⊗ Exp(δθ). Everything is templated on the
/// scalar so that automatic differentiation passes through.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace oat {

/// [v]×, the matrix with [v]× w = v × w.
template <typename T>
Eigen::Matrix<T, 3, 3> Skew(const Eigen::Matrix<T, 3, 1>& v) {
  Eigen::Matrix<T, 3, 3> S;
  S << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
  return S;
}

/// Exp: so(3) -> S³, the unit quaternion of the rotation by angle ‖θ‖ about θ/‖θ‖.
/// Uses the Taylor series below ‖θ‖² = 1e-16 so that it is smooth (and differentiable)
/// at zero.
template <typename T>
Eigen::Quaternion<T> QuaternionExp(const Eigen::Matrix<T, 3, 1>& theta) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T angle_sq = theta.squaredNorm();
  T real, imag_factor;
  if (angle_sq < T(1e-16)) {
    real = T(1) - angle_sq / T(8);
    imag_factor = T(0.5) - angle_sq / T(48);
  } else {
    const T angle = sqrt(angle_sq);
    real = cos(angle / T(2));
    imag_factor = sin(angle / T(2)) / angle;
  }
  return Eigen::Quaternion<T>(real, imag_factor * theta.x(), imag_factor * theta.y(),
                              imag_factor * theta.z());
}

/// Log: S³ -> so(3), the rotation vector of q, with angle in [0, π].
template <typename T>
Eigen::Matrix<T, 3, 1> QuaternionLog(const Eigen::Quaternion<T>& q_in) {
  using std::atan2;
  using std::sqrt;
  // q and -q are the same rotation; pick w >= 0 so the angle is at most π.
  const Eigen::Quaternion<T> q = q_in.w() < T(0) ? Eigen::Quaternion<T>(-q_in.coeffs()) : q_in;
  const T imag_sq = q.vec().squaredNorm();
  if (imag_sq < T(1e-16)) return T(2) * q.vec() / q.w();
  const T imag = sqrt(imag_sq);
  return T(2) * atan2(imag, q.w()) / imag * q.vec();
}

/// The right Jacobian of SO(3), J_r(φ): Exp(φ + δ) ≈ Exp(φ) Exp(J_r(φ) δ) for small δ,
///
///     J_r(φ) = I − (1 − cos θ)/θ² [φ]× + (θ − sin θ)/θ³ [φ]×²,   θ = ‖φ‖,
///
/// by its Taylor series I − ½ [φ]× + ⅙ [φ]×² below θ² = 1e-10.
template <typename T>
Eigen::Matrix<T, 3, 3> RightJacobian(const Eigen::Matrix<T, 3, 1>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T angle_sq = phi.squaredNorm();
  const Eigen::Matrix<T, 3, 3> S = Skew(phi);
  T a, b;
  if (angle_sq < T(1e-10)) {
    a = T(0.5) - angle_sq / T(24);
    b = T(1) / T(6) - angle_sq / T(120);
  } else {
    const T angle = sqrt(angle_sq);
    a = (T(1) - cos(angle)) / angle_sq;
    b = (angle - sin(angle)) / (angle_sq * angle);
  }
  return Eigen::Matrix<T, 3, 3>::Identity() - a * S + b * S * S;
}

/// Angle in [0, π] of the rotation between a and b.
template <typename T>
T RotationAngle(const Eigen::Quaternion<T>& a, const Eigen::Quaternion<T>& b) {
  return QuaternionLog<T>(a.conjugate() * b).norm();
}

}  // namespace oat
