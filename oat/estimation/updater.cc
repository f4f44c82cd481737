#include "oat/estimation/updater.h"

#include <Eigen/Cholesky>
#include <Eigen/Jacobi>
#include <algorithm>
#include <cmath>
#include <limits>

#include "oat/common/error.h"
#include "oat/common/so3.h"
#include "oat/estimation/chi_squared.h"

namespace oat::estimation {

std::string UpdateCompressionName(UpdateCompression compression) {
  return std::string(EnumName(compression));
}

UpdateCompression ParseUpdateCompression(const std::string& text, const std::string& field) {
  return ParseEnum<UpdateCompression>(text, field);
}

void UpdaterOptions::Validate(const std::string& prefix) const {
  const std::string p = prefix.empty() ? std::string() : prefix + ".";
  if (!(chi2_confidence > 0.0 && chi2_confidence < 1.0))
    ThrowFieldError(p + "chi2_confidence", chi2_confidence, "must be in (0, 1)");
  CheckPositive(p + "chi2_multiplier", chi2_multiplier);
  if (min_track_clones < 2)
    ThrowFieldError(p + "min_track_clones", min_track_clones, "must be >= 2");
  triangulation.Validate(p + "triangulation");
}

bool ProjectPoint(const sensor::PinholeCamera& camera, double baseline, int camera_index,
                  const Eigen::Vector3d& p_WI, const Eigen::Matrix3d& R_WI,
                  const Eigen::Vector3d& p_IC, const Eigen::Matrix3d& R_IC,
                  const Eigen::Vector3d& p_W, Eigen::Vector2d* pixel,
                  ReprojectionJacobians* jacobians) {
  const Eigen::Vector3d p_I = R_WI.transpose() * (p_W - p_WI);
  const Eigen::Vector3d p_C0 = R_IC.transpose() * (p_I - p_IC);
  Eigen::Vector3d p_C = p_C0;
  if (camera_index == 1) p_C.x() -= baseline;
  if (!(p_C.z() > 0.0)) return false;
  const double iz = 1.0 / p_C.z();
  *pixel = {camera.fx * p_C.x() * iz + camera.cx, camera.fy * p_C.y() * iz + camera.cy};
  if (jacobians == nullptr) return true;
  Eigen::Matrix<double, 2, 3> Pi;
  Pi << camera.fx * iz, 0.0, -camera.fx * p_C.x() * iz * iz, 0.0, camera.fy * iz,
      -camera.fy * p_C.y() * iz * iz;
  const Eigen::Matrix<double, 2, 3> Pi_R_CI = Pi * R_IC.transpose();
  jacobians->point = Pi_R_CI * R_WI.transpose();
  jacobians->clone.leftCols<3>() = -jacobians->point;
  jacobians->clone.rightCols<3>() = Pi_R_CI * Skew(p_I);
  jacobians->extrinsic.leftCols<3>() = -Pi_R_CI;
  jacobians->extrinsic.rightCols<3>() = Pi * Skew(p_C0);
  return true;
}

void NullspaceProjectTransposed(Eigen::Ref<Eigen::MatrixXd> A, int feature_columns) {
  const Eigen::Index m = A.cols();
  Eigen::JacobiRotation<double> G;
  for (Eigen::Index k = 0; k < feature_columns; ++k) {
    for (Eigen::Index i = m - 1; i > k; --i) {
      if (A(k, i) == 0.0) continue;
      G.makeGivens(A(k, i - 1), A(k, i));
      // Gᴴ on rows (i − 1, i) of the system, i.e. on columns (i − 1, i) of A, zeroes H_f(i, k).
      A.applyOnTheRight(i - 1, i, G);
    }
  }
}

void NullspaceProject(Eigen::Ref<Eigen::MatrixXd> H_f, Eigen::Ref<Eigen::MatrixXd> H_x,
                      Eigen::Ref<Eigen::VectorXd> r) {
  const Eigen::Index f = H_f.cols(), c = H_x.cols();
  Eigen::MatrixXd A(f + c + 1, H_f.rows());
  A.topRows(f) = H_f.transpose();
  A.middleRows(f, c) = H_x.transpose();
  A.bottomRows(1) = r.transpose();
  NullspaceProjectTransposed(A, static_cast<int>(f));
  H_f = A.topRows(f).transpose();
  H_x = A.middleRows(f, c).transpose();
  r = A.bottomRows(1).transpose();
}

double WhitenedChi2(const Eigen::MatrixXd& H, const Eigen::VectorXd& r, int offset,
                    const State& state) {
  const Eigen::MatrixXd P_aa = state.P.block(offset, offset, H.cols(), H.cols());
  const Eigen::MatrixXd Ht = H.transpose();
  const Eigen::MatrixXd PHt = P_aa * Ht;
  Eigen::MatrixXd S = H * PHt;
  S.diagonal().array() += 1.0;
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  Eigen::MatrixXd x = r;
  llt.matrixL().solveInPlace(x);
  return x.squaredNorm();
}

bool WhitenedEkfUpdate(const Eigen::MatrixXd& H, const Eigen::VectorXd& r, int offset,
                       State* state) {
  if (H.rows() == 0) return true;
  const Eigen::MatrixXd Ht = H.transpose();
  const Eigen::MatrixXd J = Ht * H;
  const Eigen::VectorXd g = Ht * r;
  return InformationEkfUpdate(J, g, offset, state);
}

// Transposes are materialised below so that only column-major products, one rank update
// and one triangular solve are instantiated: this file is the module's heaviest to
// compile, and CI builds it twice on two cores.
bool InformationEkfUpdate(const Eigen::MatrixXd& J, const Eigen::VectorXd& g, int offset,
                          State* state) {
  const Eigen::Index na = J.rows();
  if (na == 0) return true;
  Eigen::MatrixXd& P = state->P;
  const Eigen::MatrixXd P_aa = P.block(offset, offset, na, na);
  const Eigen::LLT<Eigen::MatrixXd> llt_p(P_aa);
  if (llt_p.info() != Eigen::Success) return false;
  const Eigen::MatrixXd L = llt_p.matrixL();
  const Eigen::MatrixXd Lt = L.transpose();
  // C = I + Lᵀ J L = L_C L_Cᵀ.
  const Eigen::MatrixXd JL = J * L;
  Eigen::MatrixXd C = Lt * JL;
  C = 0.5 * (C + C.transpose()).eval();
  C.diagonal().array() += 1.0;
  const Eigen::LLT<Eigen::MatrixXd> llt_c(C);
  if (llt_c.info() != Eigen::Success) return false;
  // Bᵀ = L⁻¹ P_a:,  E = L_C⁻¹ Bᵀ:  δx = Eᵀ L_C⁻¹ Lᵀ g,  P⁺ = P − B Bᵀ + Eᵀ E
  // (= P − B (I − C⁻¹) Bᵀ).
  Eigen::MatrixXd Bt = P.middleRows(offset, na);
  llt_p.matrixL().solveInPlace(Bt);
  Eigen::MatrixXd E = Bt;
  llt_c.matrixL().solveInPlace(E);
  Eigen::MatrixXd h = Lt * g;
  llt_c.matrixL().solveInPlace(h);
  const Eigen::MatrixXd B = Bt.transpose();
  const Eigen::MatrixXd Et = E.transpose();
  const Eigen::VectorXd dx = Et * h;
  Eigen::MatrixXd P_new = P;
  P_new.selfadjointView<Eigen::Lower>().rankUpdate(B, -1.0);
  P_new.selfadjointView<Eigen::Lower>().rankUpdate(Et, 1.0);
  P_new.triangularView<Eigen::StrictlyUpper>() = P_new.transpose();
  if (!dx.allFinite() || !P_new.allFinite() || (P_new.diagonal().array() < 0.0).any()) {
    return false;
  }
  const State backup = *state;
  P = std::move(P_new);
  state->Correct(dx);
  if (!state->IsFinite()) {
    *state = backup;
    return false;
  }
  return true;
}

void GivensQrAppend(Eigen::Ref<Eigen::VectorXd> row, double residual, Eigen::MatrixXd* R_t,
                    Eigen::VectorXd* r_t) {
  const Eigen::Index n = row.size();
  for (Eigen::Index j = 0; j < n; ++j) {
    const double b = row[j];
    if (b == 0.0) continue;
    const double a = (*R_t)(j, j);
    const double rho = std::hypot(a, b);
    const double c = a / rho, s = b / rho;
    // Rotate row j of R (column j of Rᵀ, contiguous) against the new row.
    for (Eigen::Index k = j; k < n; ++k) {
      const double x = (*R_t)(k, j), y = row[k];
      (*R_t)(k, j) = c * x + s * y;
      row[k] = c * y - s * x;
    }
    const double x = (*r_t)[j];
    (*r_t)[j] = c * x + s * residual;
    residual = c * residual - s * x;
  }
}

MsckfUpdater::MsckfUpdater(const sensor::Calibration& calibration, const UpdaterOptions& options,
                           bool first_estimates_jacobians, double pixel_sigma)
    : camera_(calibration.camera),
      baseline_(calibration.baseline),
      options_(options),
      fej_(first_estimates_jacobians) {
  options.Validate("update");
  CheckPositive("pixel noise σ", pixel_sigma);
  inverse_sigma_ = 1.0 / pixel_sigma;
}

double MsckfUpdater::Chi2Threshold(int dof) {
  if (dof >= static_cast<int>(chi2_table_.size())) {
    const int old = static_cast<int>(chi2_table_.size());
    chi2_table_.resize(dof + 1, 0.0);
    for (int k = std::max(old, 1); k <= dof; ++k) {
      chi2_table_[k] = options_.chi2_multiplier * ChiSquaredQuantile(options_.chi2_confidence, k);
    }
  }
  return chi2_table_[dof];
}

void MsckfUpdater::AccumulateUnprojected(int e, int cols) {
  // JL = H_xᵀH_x (lower triangle) and gL = H_xᵀr from the 2 × 12 row pairs.
  JL_.setZero(cols, cols);
  gL_.setZero(cols);
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    const ObservationBlocks& b = blocks_[i];
    const int c = e + kCloneDim * b.clone;
    const Eigen::Vector2d r = A_.block<1, 2>(3 + cols, 2 * static_cast<int>(i)).transpose();
    JL_.block<6, 6>(c, c).noalias() += b.H_clone.transpose() * b.H_clone;
    gL_.segment<6>(c).noalias() += b.H_clone.transpose() * r;
    if (e > 0) {
      JL_.block<6, 6>(c, 0).noalias() += b.H_clone.transpose() * b.H_extrinsic;
      JL_.block<6, 6>(0, 0).noalias() += b.H_extrinsic.transpose() * b.H_extrinsic;
      gL_.head<6>().noalias() += b.H_extrinsic.transpose() * r;
    }
  }
}

double MsckfUpdater::ProjectedChi2(const State& state, int e, int j0, int j1, int cols) {
  const int n = static_cast<int>(blocks_.size());
  const int m = 2 * n;
  const int nb = (e > 0 ? 1 : 0) + (j1 - j0 + 1);  // 6-column blocks of the local columns
  const Eigen::MatrixXd& P = state.P;
  const auto offset = [&](int block) {  // state offset of local block `block`
    return e > 0 && block == 0 ? kImuDim : state.clone_offset(j0 + block - (e > 0 ? 1 : 0));
  };
  const int first_clone_block = e > 0 ? 1 : 0;
  // B = H_x P_local (m × cols), one 2 × 6 block at a time.
  B_.resize(m, cols);
  for (int i = 0; i < n; ++i) {
    const ObservationBlocks& b = blocks_[i];
    const int ci = offset(first_clone_block + b.clone);
    for (int k = 0; k < nb; ++k) {
      const int ok = offset(k);
      Eigen::Matrix<double, 2, 6> Bik = b.H_clone * P.block<6, 6>(ci, ok);
      if (e > 0) Bik.noalias() += b.H_extrinsic * P.block<6, 6>(kImuDim, ok);
      B_.block<2, 6>(2 * i, 6 * k) = Bik;
    }
  }
  // S = B H_xᵀ + I.
  S_.resize(m, m);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      const ObservationBlocks& b = blocks_[j];
      Eigen::Matrix2d Sij =
          B_.block<2, 6>(2 * i, 6 * (first_clone_block + b.clone)) * b.H_clone.transpose();
      if (e > 0) Sij.noalias() += B_.block<2, 6>(2 * i, 0) * b.H_extrinsic.transpose();
      S_.block<2, 2>(2 * i, 2 * j) = Sij;
      S_.block<2, 2>(2 * j, 2 * i) = Sij.transpose();
    }
  }
  S_.diagonal().array() += 1.0;
  const Eigen::LLT<Eigen::MatrixXd> llt(S_);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  // X = L⁻¹ [H_f r]: rᵀS⁻¹r = ‖x_r‖², u = X_fᵀ x_r, H_fᵀS⁻¹H_f = X_fᵀ X_f.
  Eigen::MatrixXd X = A_.topRows(3).transpose();
  X.conservativeResize(Eigen::NoChange, 4);
  X.col(3) = A_.row(3 + cols).transpose();
  llt.matrixL().solveInPlace(X);
  // (Dot products rather than a 3 × m by m × 3 product, which would instantiate another
  // general matrix product for one 3 × 3 result.)
  Eigen::Vector3d u;
  Eigen::Matrix3d W;
  for (int a = 0; a < 3; ++a) {
    u[a] = X.col(a).dot(X.col(3));
    for (int b = 0; b <= a; ++b) W(a, b) = W(b, a) = X.col(a).dot(X.col(b));
  }
  return X.col(3).squaredNorm() - u.dot(W.ldlt().solve(u));
}

UpdateStats MsckfUpdater::Update(const std::vector<const FeatureTrack*>& tracks, State* state) {
  UpdateStats stats;
  if (tracks.empty() || state->clones.empty()) return stats;
  const int e = state->calibrates_extrinsics() ? kExtrinsicDim : 0;
  const int active = state->dim() - kImuDim;  // [15, dim): extrinsic and clones
  const std::uint64_t first_frame = state->clones.front().frame;
  const Eigen::Matrix3d R_IC = state->T_IC.q.toRotationMatrix();
  const Eigen::Vector3d& p_IC = state->T_IC.p;
  const Eigen::Vector3d p_C0C1(baseline_, 0.0, 0.0);
  std::vector<Eigen::Matrix3d> R_WI(state->num_clones()), R_WI_fej(state->num_clones());
  for (int i = 0; i < state->num_clones(); ++i) {
    R_WI[i] = state->clones[i].q_WI.toRotationMatrix();
    R_WI_fej[i] = fej_ ? state->clones[i].q_WI_fej.toRotationMatrix() : R_WI[i];
  }
  const bool normal_equations = options_.compression == UpdateCompression::kNormalEquations;
  if (normal_equations) {
    J_.setZero(active, active);
    g_.setZero(active);
  } else {
    R_t_.setZero(active, active);
    r_t_.setZero(active);
  }
  std::vector<int> clone_of;
  for (const FeatureTrack* track : tracks) {
    // Clone index of every observation; the span [j0, j1] of clones it touches.
    clone_of.clear();
    int j0 = state->num_clones(), j1 = -1, distinct = 0, previous = -1;
    for (const TrackObservation& o : track->observations) {
      const std::int64_t j = static_cast<std::int64_t>(o.frame - first_frame);
      if (o.frame < first_frame || j >= state->num_clones()) {
        clone_of.push_back(-1);
        continue;
      }
      clone_of.push_back(static_cast<int>(j));
      j0 = std::min(j0, static_cast<int>(j));
      j1 = std::max(j1, static_cast<int>(j));
      if (j != previous) ++distinct;
      previous = static_cast<int>(j);
    }
    if (distinct < options_.min_track_clones) {
      ++stats.rejected_too_short;
      continue;
    }
    // 1. Triangulate with the current estimates.
    views_.clear();
    for (std::size_t k = 0; k < track->observations.size(); ++k) {
      if (clone_of[k] < 0) continue;
      const TrackObservation& o = track->observations[k];
      const Clone& c = state->clones[clone_of[k]];
      TriangulationView v;
      v.R_WC = R_WI[clone_of[k]] * R_IC;
      v.p_WC = c.p_WI + R_WI[clone_of[k]] * p_IC;
      if (o.camera == 1) v.p_WC += v.R_WC * p_C0C1;
      v.pixel = o.pixel;
      views_.push_back(v);
    }
    const TriangulationResult tri = Triangulate(camera_, views_, options_.triangulation);
    if (!tri.ok()) {
      ++stats.rejected_triangulation;
      continue;
    }
    // 2. The whitened, linearised system r = H_x δx + H_f δp_W + n over the local columns
    //    [extrinsic (e) | clones j0 … j1], stored transposed as A = [H_f H_x r]ᵀ so that
    //    the Givens rotations below act on contiguous columns. Each observation's row pair
    //    of H_x is also kept as its two 2 × 6 blocks, for the block-sparse gate.
    const int n = static_cast<int>(views_.size());
    const int rows = 2 * n;
    const int cols = e + kCloneDim * (j1 - j0 + 1);
    A_.setZero(3 + cols + 1, rows);
    blocks_.resize(n);
    int obs = 0;
    bool valid = true;
    for (std::size_t k = 0; k < track->observations.size() && valid; ++k) {
      const int j = clone_of[k];
      if (j < 0) continue;
      const TrackObservation& o = track->observations[k];
      const Clone& c = state->clones[j];
      Eigen::Vector2d predicted, linearized;
      ReprojectionJacobians Jac;
      valid = ProjectPoint(camera_, baseline_, o.camera, c.p_WI, R_WI[j], p_IC, R_IC, tri.p_W,
                           &predicted) &&
              ProjectPoint(camera_, baseline_, o.camera, fej_ ? c.p_WI_fej : c.p_WI, R_WI_fej[j],
                           p_IC, R_IC, tri.p_W, &linearized, &Jac);
      ObservationBlocks& b = blocks_[obs];
      b.clone = j - j0;
      b.H_clone = inverse_sigma_ * Jac.clone;
      b.H_extrinsic = inverse_sigma_ * Jac.extrinsic;
      const int col = 2 * obs;
      A_.block<3, 2>(0, col) = inverse_sigma_ * Jac.point.transpose();
      A_.block<6, 2>(3 + e + kCloneDim * b.clone, col) = b.H_clone.transpose();
      if (e > 0) A_.block<6, 2>(3, col) = b.H_extrinsic.transpose();
      A_.block<1, 2>(3 + cols, col) = inverse_sigma_ * (o.pixel - predicted).transpose();
      ++obs;
    }
    if (!valid || !A_.row(3 + cols).allFinite()) {
      ++stats.rejected_triangulation;
      continue;
    }
    // 3. χ² gate, before the projection: with S = H_x P H_xᵀ + I (block-sparse product),
    //    r_oᵀ (H_o P H_oᵀ + I)⁻¹ r_o = rᵀS⁻¹r − uᵀ (H_fᵀ S⁻¹ H_f)⁻¹ u,  u = H_fᵀ S⁻¹ r,
    //    the same statistic without forming the dense projected H_o.
    const int dof = rows - 3;
    const double chi2 = ProjectedChi2(*state, e, j0, j1, cols);
    if (!(chi2 <= Chi2Threshold(dof))) {
      ++stats.rejected_chi2;
      continue;
    }
    // 4. Left-nullspace projection (Givens, in place). For the normal equations the
    //    unprojected H_xᵀH_x (block-sparse) is formed first: since Qᵀ is orthogonal,
    //    H_oᵀH_o = H_xᵀH_x − (Q₁ᵀH_x)ᵀ(Q₁ᵀH_x) with Q₁ᵀH_x the top 3 rotated rows, which
    //    costs a fraction of a rank-(2n−3) update with the dense H_o.
    if (normal_equations) AccumulateUnprojected(e, cols);
    NullspaceProjectTransposed(A_);
    const auto H_o_t = A_.block(3, 3, cols, dof);  // H_oᵀ
    const auto r_o = A_.row(3 + cols).tail(dof).transpose();
    // 5. Accumulate.
    ++stats.features_used;
    stats.rows += dof;
    const int a0 = e + kCloneDim * j0;  // first clone column of the span, in [15, dim)
    const int span = cols - e;
    if (normal_equations) {
      const Eigen::MatrixXd T3 = A_.block(3, 0, cols, 3);  // (Q₁ᵀH_x)ᵀ
      JL_.selfadjointView<Eigen::Lower>().rankUpdate(T3, -1.0);
      JL_.triangularView<Eigen::StrictlyUpper>() = JL_.transpose();
      for (int k = 0; k < 3; ++k) gL_ -= A_(3 + cols, k) * T3.col(k);
      if (e > 0) {
        J_.topLeftCorner(e, e) += JL_.topLeftCorner(e, e);
        J_.block(0, a0, e, span) += JL_.topRightCorner(e, span);
        J_.block(a0, 0, span, e) += JL_.bottomLeftCorner(span, e);
        g_.head(e) += gL_.head(e);
      }
      J_.block(a0, a0, span, span) += JL_.bottomRightCorner(span, span);
      g_.segment(a0, span) += gL_.tail(span);
    } else {
      // Classic compression: each projected row joins the running R factor by Givens.
      Eigen::VectorXd row(active);
      for (int i = 0; i < dof; ++i) {
        row.setZero();
        if (e > 0) row.head(e) = H_o_t.col(i).head(e);
        row.segment(a0, span) = H_o_t.col(i).tail(span);
        GivensQrAppend(row, r_o[i], &R_t_, &r_t_);
      }
    }
  }
  if (stats.features_used == 0) return stats;
  // 5–6. Compression and the EKF update (J = RᵀR, g = Rᵀr̃ for the QR factor).
  if (!normal_equations) {
    const Eigen::MatrixXd R = R_t_.triangularView<Eigen::Lower>().transpose();
    const Eigen::MatrixXd Rt = R.transpose();
    J_ = Rt * R;
    g_ = Rt * r_t_;
  }
  if (InformationEkfUpdate(J_, g_, kImuDim, state)) {
    stats.applied = true;
  } else {
    stats.rejected_nonfinite = true;
  }
  return stats;
}

}  // namespace oat::estimation
