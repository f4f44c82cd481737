#pragma once

/// The weight matrices that turn observability matrices into information (paper §V;
/// docs/math.md §4–5). With the output Jacobian over a window approximated by its Taylor
/// series ∇h(t̄_n + τ) ≈ Σ_i O_i τ^i / i! (O_i the rows of O for Lie order i):
///
///   E²LOG, integrated over the window:   ∫₀ᴴ ∇hᵀ Λ ∇h dτ = Oᵀ W1 O,
///       W1 block (i, j) = H^{i+j+1} / ((i+j+1) i! j!) · Λ
///   Interval filter, summed over the exteroceptive measurement times τ_k in the window:
///       Σ_k ∇h(τ_k)ᵀ Λ ∇h(τ_k) = Oᵀ W2 O,   W2 block (i, j) = Σ_k τ_k^{i+j} / (i! j!) · Λ
///
/// Λ is I_m in the paper, or R⁻¹ (the inverse measurement-noise covariance) when the
/// outputs are weighted by their noise (docs/math.md §4, "beyond the paper").

#include <Eigen/Core>
#include <vector>

namespace oat {

/// The (r+1) × (r+1) coefficients H^{i+j+1} / ((i+j+1) i! j!).
Eigen::MatrixXd E2logCoefficients(int order, double window);
/// The (r+1) × (r+1) coefficients Σ_k τ_k^{i+j} / (i! j!).
Eigen::MatrixXd IntervalCoefficients(int order, const std::vector<double>& taus);
/// coefficients ⊗ Λ: block (i, j) = coefficients(i, j) · Λ.
Eigen::MatrixXd KroneckerWeight(const Eigen::MatrixXd& coefficients,
                                const Eigen::MatrixXd& output_weight);

/// Window start times t̄_n = t0 + nH for n = 0 … N−1, N = ⌊T/H⌋ (docs/math.md §3; a
/// relative tolerance of 1e-9 keeps T = NH from losing its last window to rounding).
std::vector<double> WindowStarts(double t0, double duration, double window);

/// τ = t − t̄_n for the measurement times t = t0 + k / rate (k = 0, 1, …) that fall in
/// window n, [t̄_n, t̄_n + H) with t̄_n = t0 + nH. Everything is computed relative to t0, so
/// the result does not depend on how large t0 is. Throws Error for a non-positive rate or
/// more than 1e6 measurements per window.
std::vector<double> MeasurementOffsets(double rate, int window_index, double window);
/// The same over [t̄_n, t̄_n + length) instead of the window (a landmark track that outlives
/// its window, landmark_information.h).
std::vector<double> MeasurementOffsets(double rate, int window_index, double window, double length);

}  // namespace oat
