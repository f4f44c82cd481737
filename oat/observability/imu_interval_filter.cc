#include "oat/observability/imu_interval_filter.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <string>

#include "oat/common/error.h"

namespace oat {
namespace {

// Every matrix here is a Dense (run-time sizes, fixed capacity), and blocks are taken with
// run-time sizes, so each product is instantiated once (docs/building.md).
using Filter = ImuIntervalFilter;
using Dense = Filter::Dense;
constexpr int kImu = Filter::kImu, kMoving = Filter::kMoving;
constexpr int kBias = kImu - kMoving;  // 15, 9, 6

Dense Symmetrized(const Dense& M) { return 0.5 * (M + M.transpose()); }

// A structured transition: the identity but for its rows p, θ, v over the IMU columns,
// given as S (9 × 15). X Φ_S.
Dense TimesStructured(const Dense& X, const Dense& S) {
  Dense out = X;
  out.leftCols(kImu).noalias() = X.leftCols(kMoving) * S;
  out.middleCols(kMoving, kBias) += X.middleCols(kMoving, kBias);
  return out;
}
// Φ_S X.
Dense StructuredTimes(const Dense& S, const Dense& X) {
  Dense out = X;
  out.topRows(kMoving).noalias() = S * X.topRows(kImu);
  return out;
}
// Φ_Sᵀ X Φ_S for symmetric X.
Dense Congruence(const Dense& S, const Dense& X) {
  const Dense XS = TimesStructured(X, S);
  return Symmetrized(TimesStructured(XS.transpose(), S));
}

}  // namespace

ImuIntervalFilter::ImuIntervalFilter(const Eigen::VectorXd& prior_sigma,
                                     const Eigen::Matrix<double, kImu, 1>& noise, double window,
                                     std::vector<Eigen::MatrixXd> W2) {
  CheckPositive("window", window);
  for (size_t n = 0; n < W2.size(); ++n) {
    const Eigen::MatrixXd& w = W2[n];
    if (w.rows() != w.cols() || w.rows() > O::MaxRowsAtCompileTime || !w.allFinite()) {
      ThrowFieldError("W2[" + std::to_string(n) + "] (rows)", w.rows(),
                      "must be a finite square matrix of at most " +
                          std::to_string(O::MaxRowsAtCompileTime) + " rows");
    }
    // W2 = Lᵀ L from a pivoted LDLᵀ, dropping pivots below 1e-14 of the largest: W2 is a Gram
    // matrix of the measurement times, of rank (measurements per window) × m when that is
    // below m(r+1) (two camera times and 21 rows at the defaults).
    if (w.rows() == 0) {  // no O term in this window
      W2_factor_.emplace_back(0, 0);
      continue;
    }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(0.5 * (w + w.transpose()));
    const Eigen::VectorXd d = ldlt.vectorD();
    const double largest = d.cwiseAbs().maxCoeff();
    if (ldlt.info() != Eigen::Success || d.minCoeff() < -1e-12 * largest) {
      ThrowFieldError("W2[" + std::to_string(n) + "] (smallest pivot)", d.minCoeff(),
                      "must be positive semidefinite");
    }
    // W2 = Pᵀ L D Lᵀ P, so row i of the factor is √d_i (Lᵀ P)_i (P formed as a matrix:
    // a product with the transpositions on the right would apply Pᵀ).
    const Eigen::MatrixXd P =
        ldlt.transpositionsP() * Eigen::MatrixXd::Identity(w.rows(), w.rows());
    const Eigen::MatrixXd LtP = Eigen::MatrixXd(ldlt.matrixU()) * P;
    Dense L(w.rows(), w.rows());
    int rank = 0;
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      if (d(i) > 1e-14 * largest) L.row(rank++) = std::sqrt(d(i)) * LtP.row(i);
    }
    W2_factor_.emplace_back(L.topRows(rank));
  }
  if (prior_sigma.size() != kN && prior_sigma.size() != kN + 1) {
    ThrowFieldError("prior_sigma (size)", prior_sigma.size(),
                    "must be 21, or 22 with the time offset t_d");
  }
  n_ = static_cast<int>(prior_sigma.size());
  for (int i = 0; i < n_; ++i) {
    if (!(prior_sigma(i) > 0.0) || !std::isfinite(prior_sigma(i))) {
      ThrowFieldError("prior_sigma[" + std::to_string(i) + "]", prior_sigma(i),
                      "must be a finite number > 0");
    }
  }
  for (int i = 0; i < kImu; ++i) {
    if (!(noise(i) >= 0.0) || !std::isfinite(noise(i)) || (i < 3 && noise(i) != 0.0)) {
      ThrowFieldError(
          "noise[" + std::to_string(i) + "]", noise(i),
          i < 3 ? "the position rows carry no noise: must be 0" : "must be a finite number >= 0");
    }
  }
  B0_ = Dense(prior_sigma.array().square().inverse().matrix().asDiagonal());
  sqrt_noise_ = (window * noise.tail<kNoise>()).cwiseSqrt();
}

ImuIntervalFilter::Matrix ImuIntervalFilter::Information(const std::vector<Window>& windows,
                                                         std::vector<Eigen::MatrixXd>* history,
                                                         Tape* steps) const {
  if (windows.size() != W2_factor_.size()) {
    ThrowFieldError("windows (count)", windows.size(),
                    "the filter was built for " + std::to_string(W2_factor_.size()));
  }
  if (history != nullptr) history->clear();
  if (steps != nullptr) steps->resize(windows.size());
  Dense B = B0_;
  for (size_t n = 0; n < windows.size(); ++n) {
    const Window& w = windows[n];
    const Dense& L = W2_factor_[n];
    const auto fail = [n](const std::string& what) {
      throw Error("stochastic window " + std::to_string(n) + ": " + what);
    };
    if (w.O_n.rows() != L.cols()) fail("O and W2 sizes differ");
    if (!w.T.allFinite() || !w.O_n.allFinite() || !w.information.allFinite()) {
      fail("non-finite entries (NaN or inf)");
    }
    const bool has_information = w.information.size() > 0;
    if (has_information && (w.information.rows() != n_ || w.information.cols() != n_)) {
      fail("the information increment must be " + std::to_string(n_) + " x " + std::to_string(n_));
    }
    if (w.O_n.rows() > 0 && w.O_n.cols() != n_) fail("O must have one column per state");
    const Dense T = w.T;
    // E = √H Φ S^{1/2}: column j is √(H s_k) Φ[:, k], k = 3 + j; its rows p, θ, v come from
    // T, its rows b_g, b_a are the diagonal √(H s_k) (k ≥ 9), its extrinsic rows zero.
    Dense E = Dense::Zero(n_, kNoise);
    for (int j = 0; j < kNoise; ++j) {
      E.col(j).head(kMoving) = sqrt_noise_(j) * T.col(3 + j);
      if (3 + j >= kMoving) E(3 + j, j) = sqrt_noise_(j);
    }
    Dense BE(n_, kNoise);
    BE.noalias() = B.leftCols(kImu) * E.topRows(kImu);
    Dense M(kNoise, kNoise);
    M.noalias() = E.topRows(kImu).transpose() * BE.topRows(kImu);
    M.diagonal().array() += 1.0;
    const Eigen::LLT<Dense> llt(M);
    if (llt.info() != Eigen::Success) {
      fail("the noise update is not positive definite (check the prior)");
    }
    // (P⁺)⁻¹ = B − Zᵀ Z with Z = C⁻¹ (B E)ᵀ, M = C Cᵀ: forward substitution on the rows.
    const Dense& C = llt.matrixLLT();  // lower triangle
    Dense Z = BE.transpose();
    for (int i = 0; i < kNoise; ++i) {
      for (int k = 0; k < i; ++k) Z.row(i) -= C(i, k) * Z.row(k);
      Z.row(i) /= C(i, i);
    }
    Dense B_plus = B;
    B_plus.noalias() -= Z.transpose() * Z;
    B_plus = Symmetrized(B_plus);
    const Dense LO = L * Dense(w.O_n);  // Oᵀ W2 O = (L O)ᵀ (L O)
    Dense Y = B_plus;
    Y.noalias() += LO.transpose() * LO;
    if (has_information) Y += Symmetrized(w.information);
    // Φ⁻¹'s block: [A⁻¹, −A⁻¹ T_b] with A = T's p, θ, v columns, T_b its bias columns.
    const Eigen::PartialPivLU<Dense> lu(T.leftCols(kMoving));
    if (!(std::abs(lu.determinant()) > 0.0)) fail("transition Φ is singular");
    Dense Psi(kMoving, kImu);
    Psi.leftCols(kMoving) = lu.inverse();
    Psi.rightCols(kBias).noalias() = -Psi.leftCols(kMoving) * T.rightCols(kBias);
    B = Congruence(Psi, Y);
    if (history != nullptr) history->push_back(B);
    if (steps != nullptr) {
      Step& s = (*steps)[n];
      s.Psi = Psi;
      s.E = E;
      // B E M⁻¹ = (C⁻ᵀ Z)ᵀ: back substitution on the rows of Z.
      for (int i = kNoise; i-- > 0;) {
        for (int k = i + 1; k < kNoise; ++k) Z.row(i) -= C(k, i) * Z.row(k);
        Z.row(i) /= C(i, i);
      }
      s.BEMinv = Z.transpose();
      s.B_plus = B_plus;
      s.B_next = B;
    }
  }
  return B;
}

void ImuIntervalFilter::Backward(const std::vector<Window>& windows, const Tape& steps,
                                 const Matrix& B_bar_in, Adjoint* out) const {
  const size_t N = windows.size();
  if (steps.size() != N) {
    ThrowFieldError("tape (count)", steps.size(), "must have one step per window");
  }
  Adjoint& adjoint = *out;
  adjoint.T.resize(N);
  adjoint.O_n.resize(N);
  adjoint.information.resize(N);
  Dense B_bar = Symmetrized(B_bar_in);  // ∂J/∂B_{n+1}
  for (size_t i = N; i-- > 0;) {
    const Window& w = windows[i];
    const Step& s = steps[i];
    // B_{n+1} = Ψᵀ Y Ψ, Ψ = Φ⁻¹:  Ȳ = Ψ B̄ Ψᵀ,  Φ̄ = −2 B_{n+1} B̄ Ψᵀ (rows p, θ, v).
    const Dense PsiB = StructuredTimes(s.Psi, B_bar);
    const Dense Y_bar = Symmetrized(StructuredTimes(s.Psi, PsiB.transpose()));
    Dense X(kMoving, n_);
    X.noalias() = s.B_next.topRows(kMoving) * B_bar;
    Dense T_bar(kMoving, kImu);
    T_bar.leftCols(kMoving).noalias() = -2.0 * X.leftCols(kImu) * s.Psi.transpose();
    T_bar.rightCols(kBias) = -2.0 * X.middleCols(kMoving, kBias);
    // Y = (P⁺)⁻¹ + Oᵀ W2 O.
    const Dense& L = W2_factor_[i];
    const Dense LOY = L * (Dense(w.O_n) * Y_bar);
    adjoint.O_n[i] = 2.0 * L.transpose() * LOY;
    adjoint.information[i] = w.information.size() > 0 ? Y_bar : Dense(0, 0);
    // (P⁺)⁻¹ = (B⁻¹ + E Eᵀ)⁻¹ with K = B E M⁻¹ and V = Ȳ K:  Ē = −2 (P⁺)⁻¹ V, and
    // B̄_n = Gᵀ Ȳ G with G = I − K Eᵀ, i.e. Ȳ − E Vᵀ − V Eᵀ + E (Kᵀ V) Eᵀ. Only Ē's rows p,
    // θ, v reach Φ̄, and E's rows beyond the IMU's 15 are zero.
    const Dense V = Y_bar * s.BEMinv;
    const Dense E_bar = -2.0 * s.B_plus.topRows(kMoving) * V;
    for (int j = 0; j < kNoise; ++j) T_bar.col(3 + j) += sqrt_noise_(j) * E_bar.col(j);
    adjoint.T[i] = T_bar;
    const Dense E = s.E.topRows(kImu);
    const Dense EVt = E * V.transpose();
    const Dense EKtV = E * (s.BEMinv.transpose() * V);
    B_bar = Y_bar;
    B_bar.topRows(kImu) -= EVt;
    B_bar.leftCols(kImu) -= EVt.transpose();
    B_bar.topLeftCorner(kImu, kImu).noalias() += EKtV * E.transpose();
    B_bar = Symmetrized(B_bar);
  }
}

}  // namespace oat
