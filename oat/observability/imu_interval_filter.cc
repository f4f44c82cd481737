#include "oat/observability/imu_interval_filter.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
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
    // W2 = Lᵀ L from its eigen-decomposition, dropping eigenvalues below 1e-14 of the
    // largest: W2 is a Gram matrix of the measurement times, of rank (measurements per window)
    // × m when that is below m(r+1) (two camera times and 21 rows at the defaults).
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(0.5 * (w + w.transpose()));
    const Eigen::VectorXd lambda = eigen.eigenvalues();
    const double largest = lambda.cwiseAbs().maxCoeff();
    if (lambda.minCoeff() < -1e-12 * largest) {
      ThrowFieldError("W2[" + std::to_string(n) + "] (smallest eigenvalue)", lambda.minCoeff(),
                      "must be positive semidefinite");
    }
    Weight L(w.rows(), w.rows());
    int rank = 0;
    for (Eigen::Index i = 0; i < lambda.size(); ++i) {
      if (lambda(i) > 1e-14 * largest) {
        L.row(rank++) = std::sqrt(lambda(i)) * eigen.eigenvectors().col(i).transpose();
      }
    }
    W2_factor_.emplace_back(L.topRows(rank));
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
  if (windows.size() != W2_factor_.size()) {
    ThrowFieldError("windows (count)", windows.size(),
                    "the filter was built for " + std::to_string(W2_factor_.size()));
  }
  if (history != nullptr) history->clear();
  if (steps != nullptr) steps->resize(windows.size());
  Matrix B = B0_;
  for (size_t n = 0; n < windows.size(); ++n) {
    const Window& w = windows[n];
    const Weight& L = W2_factor_[n];
    const std::string where = "stochastic window " + std::to_string(n);
    if (w.O_n.rows() != L.cols()) throw Error(where + ": O and W2 sizes differ");
    if (!w.T.allFinite() || !w.O_n.allFinite()) {
      throw Error(where + ": non-finite entries (NaN or inf)");
    }
    // E = √H Φ S^{1/2}: column j is √(H s_k) Φ[:, k], k = 3 + j; its rows p, θ, v are E9,
    // its rows b_g, b_a the diagonal √(H s_k) (k ≥ 9), its extrinsic rows zero.
    Eigen::Matrix<double, kMoving, kNoise> E9;
    for (int j = 0; j < kNoise; ++j) E9.col(j) = sqrt_noise_(j) * w.T.col(3 + j);
    Tall BE;
    BE.noalias() = B.leftCols<kMoving>() * E9;
    for (int j = kMoving - 3; j < kNoise; ++j) BE.col(j) += sqrt_noise_(j) * B.col(3 + j);
    Eigen::Matrix<double, kNoise, kNoise> M;
    M.noalias() = E9.transpose() * BE.topRows<kMoving>();
    for (int j = kMoving - 3; j < kNoise; ++j) M.row(j) += sqrt_noise_(j) * BE.row(3 + j);
    M.diagonal().array() += 1.0;
    const Eigen::LLT<Eigen::Matrix<double, kNoise, kNoise>> llt(M);
    if (llt.info() != Eigen::Success) {
      throw Error(where + ": the noise update is not positive definite (check the prior)");
    }
    // (P⁺)⁻¹ = B − Zᵀ Z with Z = C⁻¹ (B E)ᵀ, M = C Cᵀ: forward substitution on the rows.
    const Eigen::Matrix<double, kNoise, kNoise>& C = llt.matrixLLT();  // lower triangle
    Eigen::Matrix<double, kNoise, kN, Eigen::RowMajor> Z = BE.transpose();
    for (int i = 0; i < kNoise; ++i) {
      for (int k = 0; k < i; ++k) Z.row(i) -= C(i, k) * Z.row(k);
      Z.row(i) /= C(i, i);
    }
    Matrix B_plus = B;
    B_plus.noalias() -= Z.transpose() * Z;
    B_plus = Symmetrized(B_plus);
    Matrix Y = B_plus;
    const O LO = L * w.O_n;  // Oᵀ W2 O = (L O)ᵀ (L O)
    Y.noalias() += LO.transpose() * LO;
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
      s.E.setZero();
      s.E.topRows<kMoving>() = E9;
      for (int j = kMoving - 3; j < kNoise; ++j) s.E(3 + j, j) = sqrt_noise_(j);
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
    const Weight& L = W2_factor_[i];
    const O OY = w.O_n.lazyProduct(Y_bar);
    const O LOY = L.lazyProduct(OY);
    adjoint.O_n[i].noalias() = 2.0 * L.transpose().lazyProduct(LOY);
    // (P⁺)⁻¹ = (B⁻¹ + E Eᵀ)⁻¹:  Ē = −2 (P⁺)⁻¹ Ȳ B E M⁻¹,  B̄_n = Gᵀ Ȳ G.
    const Tall E_bar = -2.0 * s.B_plus * (Y_bar * s.BEMinv);
    for (int j = 0; j < kNoise; ++j) {
      T_bar.col(3 + j) += sqrt_noise_(j) * E_bar.col(j).head<kMoving>();
    }
    Matrix G = -s.BEMinv * s.E.transpose();
    G.diagonal().array() += 1.0;
    B_bar = Symmetrized(G.transpose() * Y_bar * G);
  }
}

}  // namespace oat
