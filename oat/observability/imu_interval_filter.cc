#include "oat/observability/imu_interval_filter.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <string>

#include "oat/common/error.h"

namespace oat {
namespace {

using Filter = ImuIntervalFilter;
using Matrix = Filter::Matrix;
using Transition = Filter::Transition;
using Tall = Eigen::Matrix<double, Filter::kN, Filter::kNoise>;  // 21 × 12
using O = Filter::O;

Matrix Symmetrized(const Matrix& M) { return 0.5 * (M + M.transpose()); }

// A structured transition S: the identity but for its rows p, θ, v over the IMU columns.
// X S.
Matrix TimesStructured(const Matrix& X, const Transition& S) {
  Matrix out = X;
  out.leftCols<Filter::kImu>().noalias() = X.leftCols<Filter::kMoving>() * S;
  out.middleCols<6>(Filter::kMoving) += X.middleCols<6>(Filter::kMoving);
  return out;
}
// S X.
Matrix StructuredTimes(const Transition& S, const Matrix& X) {
  Matrix out = X;
  out.topRows<Filter::kMoving>().noalias() = S * X.topRows<Filter::kImu>();
  return out;
}
// Sᵀ X S for symmetric X.
Matrix Congruence(const Transition& S, const Matrix& X) {
  const Matrix XS = TimesStructured(X, S);
  return Symmetrized(TimesStructured(XS.transpose(), S));
}

}  // namespace

ImuIntervalFilter::ImuIntervalFilter(const Eigen::Matrix<double, kN, 1>& prior_sigma,
                                     const Eigen::Matrix<double, kImu, 1>& noise, double window,
                                     std::vector<Eigen::MatrixXd> W2) {
  CheckPositive("window", window);
  for (size_t n = 0; n < W2.size(); ++n) {
    const Eigen::MatrixXd& w = W2[n];
    if (w.rows() != w.cols() || w.rows() < 1 || w.rows() > O::MaxRowsAtCompileTime ||
        !w.allFinite()) {
      ThrowFieldError("W2[" + std::to_string(n) + "] (rows)", w.rows(),
                      "must be a finite square matrix of at most " +
                          std::to_string(O::MaxRowsAtCompileTime) + " rows");
    }
    W2_.emplace_back(w);
  }
  for (int i = 0; i < kN; ++i) {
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
  B0_ = prior_sigma.array().square().inverse().matrix().asDiagonal();
  sqrt_noise_ = (window * noise.tail<kNoise>()).cwiseSqrt();
}

ImuIntervalFilter::Matrix ImuIntervalFilter::Information(const std::vector<Window>& windows,
                                                         std::vector<Eigen::MatrixXd>* history,
                                                         Tape* steps) const {
  if (windows.size() != W2_.size()) {
    ThrowFieldError("windows (count)", windows.size(),
                    "the filter was built for " + std::to_string(W2_.size()));
  }
  if (history != nullptr) history->clear();
  if (steps != nullptr) steps->resize(windows.size());
  Matrix B = B0_;
  for (size_t n = 0; n < windows.size(); ++n) {
    const Window& w = windows[n];
    const Weight& W2 = W2_[n];
    const std::string where = "stochastic window " + std::to_string(n);
    if (w.O_n.rows() != W2.rows()) throw Error(where + ": O and W2 sizes differ");
    if (!w.T.allFinite() || !w.O_n.allFinite()) {
      throw Error(where + ": non-finite entries (NaN or inf)");
    }
    // E = √H Φ S^{1/2}: column j is √(H s_k) Φ[:, k], k = 3 + j.
    Tall E = Tall::Zero();
    for (int j = 0; j < kNoise; ++j) {
      const int k = 3 + j;
      E.col(j).head<kMoving>() = sqrt_noise_(j) * w.T.col(k);
      if (k >= kMoving) E(k, j) = sqrt_noise_(j);
    }
    const Tall BE = B * E;
    Eigen::Matrix<double, kNoise, kNoise> M = E.transpose() * BE;
    M.diagonal().array() += 1.0;
    const Eigen::LLT<Eigen::Matrix<double, kNoise, kNoise>> llt(M);
    if (llt.info() != Eigen::Success) {
      throw Error(where + ": the noise update is not positive definite (check the prior)");
    }
    const Tall BEMinv = llt.solve(BE.transpose()).transpose();
    const Matrix B_plus = Symmetrized(B - BEMinv * BE.transpose());
    Matrix Y = B_plus;
    const O W2O = W2.lazyProduct(w.O_n);
    Y.noalias() += w.O_n.transpose().lazyProduct(W2O);
    // Φ⁻¹'s block: [A⁻¹, −A⁻¹ T_b] with A = T's p, θ, v columns, T_b its bias columns.
    const Eigen::PartialPivLU<Eigen::Matrix<double, kMoving, kMoving>> lu(w.T.leftCols<kMoving>());
    if (!(std::abs(lu.determinant()) > 0.0)) throw Error(where + ": transition Φ is singular");
    Transition Psi;
    Psi.leftCols<kMoving>() = lu.inverse();
    Psi.rightCols<6>() = -Psi.leftCols<kMoving>() * w.T.rightCols<6>();
    B = Congruence(Psi, Y);
    if (history != nullptr) history->push_back(B);
    if (steps != nullptr) {
      Step& s = (*steps)[n];
      s.Psi = Psi;
      s.E = E;
      s.BEMinv = BEMinv;
      s.B_plus = B_plus;
      s.B_next = B;
    }
  }
  return B;
}

ImuIntervalFilter::Adjoint ImuIntervalFilter::Backward(const std::vector<Window>& windows,
                                                       const Tape& steps,
                                                       const Matrix& B_bar_in) const {
  const size_t N = windows.size();
  if (steps.size() != N) {
    ThrowFieldError("tape (count)", steps.size(), "must have one step per window");
  }
  Adjoint adjoint;
  adjoint.T.resize(N);
  adjoint.O_n.resize(N);
  Matrix B_bar = Symmetrized(B_bar_in);  // ∂J/∂B_{n+1}
  for (size_t i = N; i-- > 0;) {
    const Window& w = windows[i];
    const Step& s = steps[i];
    // B_{n+1} = Ψᵀ Y Ψ, Ψ = Φ⁻¹:  Ȳ = Ψ B̄ Ψᵀ,  Φ̄ = −2 B_{n+1} B̄ Ψᵀ (rows p, θ, v).
    const Matrix PsiB = StructuredTimes(s.Psi, B_bar);
    const Matrix Y_bar = Symmetrized(StructuredTimes(s.Psi, Matrix(PsiB.transpose())));
    const Eigen::Matrix<double, kMoving, kN> X = (s.B_next * B_bar).topRows<kMoving>();
    Transition& T_bar = adjoint.T[i];
    T_bar.leftCols<kMoving>().noalias() = -2.0 * X.leftCols<kImu>() * s.Psi.transpose();
    T_bar.rightCols<6>() = -2.0 * X.middleCols<6>(kMoving);
    // Y = (P⁺)⁻¹ + Oᵀ W2 O.
    const O OY = w.O_n.lazyProduct(Y_bar);
    adjoint.O_n[i].noalias() = 2.0 * W2_[i].lazyProduct(OY);
    // (P⁺)⁻¹ = (B⁻¹ + E Eᵀ)⁻¹:  Ē = −2 (P⁺)⁻¹ Ȳ B E M⁻¹,  B̄_n = Gᵀ Ȳ G.
    const Tall E_bar = -2.0 * s.B_plus * (Y_bar * s.BEMinv);
    for (int j = 0; j < kNoise; ++j) {
      T_bar.col(3 + j) += sqrt_noise_(j) * E_bar.col(j).head<kMoving>();
    }
    Matrix G = -s.BEMinv * s.E.transpose();
    G.diagonal().array() += 1.0;
    B_bar = Symmetrized(G.transpose() * Y_bar * G);
  }
  return adjoint;
}

}  // namespace oat
