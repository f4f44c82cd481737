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

void UpdaterOptions::Validate(const std::string& prefix) const {
  const auto field = [&](std::string_view name) { return JoinFieldPath(prefix, name); };
  if (!(chi2_confidence > 0.0 && chi2_confidence < 1.0))
    ThrowFieldError(field("chi2_confidence"), chi2_confidence, "must be in (0, 1)");
  CheckPositive(field("chi2_multiplier"), chi2_multiplier);
  if (min_track_clones < 2)
    ThrowFieldError(field("min_track_clones"), min_track_clones, "must be >= 2");
  triangulation.Validate(field("triangulation"));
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

void FindTrackSpan(const FeatureTrack& track, const State& state, TrackSpan* span) {
  const std::uint64_t first_frame = state.clones.front().frame;
  span->clone_of.clear();
  span->first = state.num_clones();
  span->last = -1;
  span->observations = 0;
  span->distinct_clones = 0;
  int previous = -1;
  for (const TrackObservation& o : track.observations) {
    const std::int64_t j = static_cast<std::int64_t>(o.frame - first_frame);
    if (o.frame < first_frame || j >= state.num_clones()) {
      span->clone_of.push_back(-1);
      continue;
    }
    span->clone_of.push_back(static_cast<int>(j));
    span->first = std::min(span->first, static_cast<int>(j));
    span->last = std::max(span->last, static_cast<int>(j));
    ++span->observations;
    if (j != previous) ++span->distinct_clones;
    previous = static_cast<int>(j);
  }
}

WindowPoses::WindowPoses(const State& state, bool first_estimates_jacobians)
    : extrinsic_dim(state.calibrates_extrinsics() ? kExtrinsicDim : 0),
      time_offset_dim(state.calibrates_time_offset() ? kTimeOffsetDim : 0),
      p_IC(state.T_IC.p),
      R_IC(state.T_IC.q.toRotationMatrix()) {
  const int n = state.num_clones();
  p_WI.resize(n);
  p_WI_lin.resize(n);
  R_WI.resize(n);
  R_WI_lin.resize(n);
  v_W.resize(n);
  omega_I.resize(n);
  for (int i = 0; i < n; ++i) {
    const Clone& c = state.clones[i];
    p_WI[i] = c.p_WI;
    R_WI[i] = c.q_WI.toRotationMatrix();
    p_WI_lin[i] = first_estimates_jacobians ? c.p_WI_fej : c.p_WI;
    R_WI_lin[i] = first_estimates_jacobians ? c.q_WI_fej.toRotationMatrix() : R_WI[i];
    v_W[i] = c.v_W;
    omega_I[i] = c.omega_I;
  }
}

void WindowPoses::Shifted(int j, double delta, bool linearisation, Eigen::Vector3d* p,
                          Eigen::Matrix3d* R) const {
  *p = (linearisation ? p_WI_lin[j] : p_WI[j]) + v_W[j] * delta;
  *R = (linearisation ? R_WI_lin[j] : R_WI[j]) *
       QuaternionExp(Eigen::Vector3d(omega_I[j] * delta)).toRotationMatrix();
}

bool FeatureJacobian(const FeatureCameraModel& model, const WindowPoses& poses,
                     const FeatureTrack& track, const TrackSpan& span, const Eigen::Vector3d& p_W,
                     FeatureSystem* system) {
  const int e = poses.extrinsic_dim;
  system->extrinsic_dim = e;
  system->time_offset_dim = poses.time_offset_dim;
  system->first_clone = span.first;
  system->num_clones = span.last - span.first + 1;
  const int cols = system->cols();
  Eigen::MatrixXd& A = system->A;
  A.setZero(3 + cols + 1, 2 * span.observations);
  system->blocks.resize(span.observations);
  int obs = 0;
  for (std::size_t k = 0; k < track.observations.size(); ++k) {
    const int j = span.clone_of[k];
    if (j < 0) continue;
    const TrackObservation& o = track.observations[k];
    Eigen::Vector2d predicted, linearized;
    ReprojectionJacobians Jac;
    bool projected = false;
    // ProjectPoint leaves its outputs unwritten when it fails: refuse before using them.
    if (o.row_time == 0.0) {
      projected = ProjectPoint(model.camera, model.baseline, o.camera, poses.p_WI[j], poses.R_WI[j],
                               poses.p_IC, poses.R_IC, p_W, &predicted) &&
                  ProjectPoint(model.camera, model.baseline, o.camera, poses.p_WI_lin[j],
                               poses.R_WI_lin[j], poses.p_IC, poses.R_IC, p_W, &linearized, &Jac);
    } else {  // a rolling shutter's row: the poses moved by δ (WindowPoses)
      Eigen::Vector3d p_now, p_lin;
      Eigen::Matrix3d R_now, R_lin;
      poses.Shifted(j, o.row_time, false, &p_now, &R_now);
      poses.Shifted(j, o.row_time, true, &p_lin, &R_lin);
      projected = ProjectPoint(model.camera, model.baseline, o.camera, p_now, R_now, poses.p_IC,
                               poses.R_IC, p_W, &predicted) &&
                  ProjectPoint(model.camera, model.baseline, o.camera, p_lin, R_lin, poses.p_IC,
                               poses.R_IC, p_W, &linearized, &Jac);
      if (projected) {
        const Eigen::Matrix3d E_inv =
            QuaternionExp(Eigen::Vector3d(-poses.omega_I[j] * o.row_time)).toRotationMatrix();
        Jac.clone.rightCols<3>() = (Jac.clone.rightCols<3>() * E_inv).eval();
      }
    }
    if (!projected) {
      *system = FeatureSystem();
      return false;
    }
    ObservationBlocks& b = system->blocks[obs];
    b.clone = j - span.first;
    const int col = 2 * obs;
    if (o.whitening) {  // a distorted lens's anisotropic noise (feature_model.h)
      const Eigen::Matrix2d& W = *o.whitening;
      b.H_clone = W * Jac.clone;
      b.H_extrinsic = W * Jac.extrinsic;
      b.r = W * (o.pixel - predicted);
      A.block<3, 2>(0, col) = (W * Jac.point).transpose();
    } else {
      const double s = o.inverse_sigma;
      b.H_clone = s * Jac.clone;
      b.H_extrinsic = s * Jac.extrinsic;
      b.r = s * (o.pixel - predicted);
      A.block<3, 2>(0, col) = s * Jac.point.transpose();
    }
    A.block<6, 2>(3 + e + kCloneDim * b.clone, col) = b.H_clone.transpose();
    if (e > 0) A.block<6, 2>(3, col) = b.H_extrinsic.transpose();
    A.block<1, 2>(3 + cols, col) = b.r.transpose();
    ++obs;
  }
  if (!A.row(3 + cols).allFinite()) {
    *system = FeatureSystem();
    return false;
  }
  return true;
}

double ProjectedChi2(const FeatureSystem& feature, const State& state) {
  const int e = feature.extrinsic_dim;
  const int cols = feature.cols();
  const int n = static_cast<int>(feature.blocks.size());
  const int m = 2 * n;
  const int nb = (e > 0 ? 1 : 0) + feature.num_clones;  // 6-column blocks of the local columns
  const Eigen::MatrixXd& P = state.P;
  const int first_clone_block = e > 0 ? 1 : 0;
  const auto offset = [&](int block) {  // state offset of local block `block`
    return e > 0 && block == 0
               ? kImuDim
               : state.clone_offset(feature.first_clone + block - first_clone_block);
  };
  // B = H_x P_local (m × cols), one 2 × 6 block at a time.
  Eigen::MatrixXd B(m, cols);
  for (int i = 0; i < n; ++i) {
    const ObservationBlocks& b = feature.blocks[i];
    const int ci = offset(first_clone_block + b.clone);
    for (int k = 0; k < nb; ++k) {
      const int ok = offset(k);
      Eigen::Matrix<double, 2, 6> Bik = b.H_clone * P.block<6, 6>(ci, ok);
      if (e > 0) Bik.noalias() += b.H_extrinsic * P.block<6, 6>(kImuDim, ok);
      B.block<2, 6>(2 * i, 6 * k) = Bik;
    }
  }
  // S = B H_xᵀ + I.
  Eigen::MatrixXd S(m, m);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      const ObservationBlocks& b = feature.blocks[j];
      Eigen::Matrix2d Sij =
          B.block<2, 6>(2 * i, 6 * (first_clone_block + b.clone)) * b.H_clone.transpose();
      if (e > 0) Sij.noalias() += B.block<2, 6>(2 * i, 0) * b.H_extrinsic.transpose();
      S.block<2, 2>(2 * i, 2 * j) = Sij;
      S.block<2, 2>(2 * j, 2 * i) = Sij.transpose();
    }
  }
  S.diagonal().array() += 1.0;
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  // X = L⁻¹ [H_f r]: rᵀS⁻¹r = ‖x_r‖², u = X_fᵀ x_r, H_fᵀS⁻¹H_f = X_fᵀ X_f.
  Eigen::MatrixXd X = feature.A.topRows(3).transpose();
  X.conservativeResize(Eigen::NoChange, 4);
  X.col(3) = feature.A.row(3 + cols).transpose();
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

Chi2Gate::Chi2Gate(double confidence, double multiplier)
    : confidence_(confidence), multiplier_(multiplier) {}

double Chi2Gate::Threshold(int dof) {
  if (dof >= static_cast<int>(thresholds_.size())) {
    const int old = static_cast<int>(thresholds_.size());
    thresholds_.resize(dof + 1, 0.0);
    for (int k = std::max(old, 1); k <= dof; ++k) {
      thresholds_[k] = multiplier_ * ChiSquaredQuantile(confidence_, k);
    }
  }
  return thresholds_[dof];
}

void AccumulateNormalEquations(const FeatureSystem& projected, Eigen::MatrixXd* J,
                               Eigen::VectorXd* g) {
  const int e = projected.extrinsic_dim;
  const int cols = projected.cols();
  // JL = H_xᵀH_x (lower triangle) and gL = H_xᵀr from the unprojected 2 × 12 row pairs.
  Eigen::MatrixXd JL = Eigen::MatrixXd::Zero(cols, cols);
  Eigen::VectorXd gL = Eigen::VectorXd::Zero(cols);
  for (const ObservationBlocks& b : projected.blocks) {
    const int c = e + kCloneDim * b.clone;
    JL.block<6, 6>(c, c).noalias() += b.H_clone.transpose() * b.H_clone;
    gL.segment<6>(c).noalias() += b.H_clone.transpose() * b.r;
    if (e > 0) {
      JL.block<6, 6>(c, 0).noalias() += b.H_clone.transpose() * b.H_extrinsic;
      JL.block<6, 6>(0, 0).noalias() += b.H_extrinsic.transpose() * b.H_extrinsic;
      gL.head<6>().noalias() += b.H_extrinsic.transpose() * b.r;
    }
  }
  // H_oᵀH_o = H_xᵀH_x − (Q₁ᵀH_x)ᵀ(Q₁ᵀH_x), with (Q₁ᵀH_x)ᵀ the first three columns of A's
  // H_x rows after the rotations; likewise H_oᵀr_o = H_xᵀr − (Q₁ᵀH_x)ᵀ(Q₁ᵀr).
  const Eigen::MatrixXd T3 = projected.A.block(3, 0, cols, 3);
  JL.selfadjointView<Eigen::Lower>().rankUpdate(T3, -1.0);
  JL.triangularView<Eigen::StrictlyUpper>() = JL.transpose();
  for (int k = 0; k < 3; ++k) gL -= projected.A(3 + cols, k) * T3.col(k);
  const int a0 = projected.active_offset();
  const int span = cols - e;
  if (e > 0) {
    J->topLeftCorner(e, e) += JL.topLeftCorner(e, e);
    J->block(0, a0, e, span) += JL.topRightCorner(e, span);
    J->block(a0, 0, span, e) += JL.bottomLeftCorner(span, e);
    g->head(e) += gL.head(e);
  }
  J->block(a0, a0, span, span) += JL.bottomRightCorner(span, span);
  g->segment(a0, span) += gL.tail(span);
}

void AccumulateGivensQr(const FeatureSystem& projected, Eigen::MatrixXd* R_t,
                        Eigen::VectorXd* r_t) {
  const int e = projected.extrinsic_dim;
  const int cols = projected.cols();
  const int dof = projected.dof();
  const auto H_o_t = projected.A.block(3, 3, cols, dof);  // H_oᵀ
  const auto r_o = projected.A.row(3 + cols).tail(dof).transpose();
  const int a0 = projected.active_offset();
  const int span = cols - e;
  Eigen::VectorXd row(R_t->rows());
  for (int i = 0; i < dof; ++i) {
    row.setZero();
    if (e > 0) row.head(e) = H_o_t.col(i).head(e);
    row.segment(a0, span) = H_o_t.col(i).tail(span);
    GivensQrAppend(row, r_o[i], R_t, r_t);
  }
}

void QrInformation(const Eigen::MatrixXd& R_t, const Eigen::VectorXd& r_t, Eigen::MatrixXd* J,
                   Eigen::VectorXd* g) {
  const Eigen::MatrixXd R = R_t.triangularView<Eigen::Lower>().transpose();
  const Eigen::MatrixXd Rt = R.transpose();
  *J = Rt * R;
  *g = Rt * r_t;
}

namespace {

/// The views of a track's in-window observations at the current poses, for triangulation.
void CurrentTriangulationViews(const WindowPoses& poses, double baseline, const FeatureTrack& track,
                               const TrackSpan& span, std::vector<TriangulationView>* views) {
  const Eigen::Vector3d p_C0C1(baseline, 0.0, 0.0);
  views->clear();
  for (std::size_t k = 0; k < track.observations.size(); ++k) {
    const int j = span.clone_of[k];
    if (j < 0) continue;
    const TrackObservation& o = track.observations[k];
    TriangulationView v;
    Eigen::Vector3d p_WI = poses.p_WI[j];
    Eigen::Matrix3d R_WI = poses.R_WI[j];
    if (o.row_time != 0.0) poses.Shifted(j, o.row_time, false, &p_WI, &R_WI);
    v.R_WC = R_WI * poses.R_IC;
    v.p_WC = p_WI + R_WI * poses.p_IC;
    if (o.camera == 1) v.p_WC += v.R_WC * p_C0C1;
    v.pixel = o.pixel;
    views->push_back(v);
  }
}

}  // namespace

MsckfUpdater::MsckfUpdater(const sensor::Calibration& calibration, const UpdaterOptions& options,
                           bool first_estimates_jacobians)
    : options_(Validated(options)),
      fej_(first_estimates_jacobians),
      model_{calibration.camera, calibration.baseline},
      gate_(options.chi2_confidence, options.chi2_multiplier) {}

UpdateStats MsckfUpdater::Update(const std::vector<const FeatureTrack*>& tracks, State* state) {
  UpdateStats stats;
  if (tracks.empty() || state->clones.empty()) return stats;
  const int active = state->dim() - kImuDim;  // [15, dim): extrinsic, t_d and clones
  const WindowPoses poses(*state, fej_);
  const bool normal_equations = options_.compression == UpdateCompression::kNormalEquations;
  if (normal_equations) {
    J_.setZero(active, active);
    g_.setZero(active);
  } else {
    R_t_.setZero(active, active);
    r_t_.setZero(active);
  }
  for (const FeatureTrack* track : tracks) {
    // 0. The clones the track spans.
    FindTrackSpan(*track, *state, &span_);
    if (span_.distinct_clones < options_.min_track_clones) {
      ++stats.rejected_too_short;
      continue;
    }
    // 1. Triangulation with the current estimates; 2. the linearised system.
    CurrentTriangulationViews(poses, model_.baseline, *track, span_, &views_);
    const TriangulationResult tri = Triangulate(model_.camera, views_, options_.triangulation);
    if (!tri.ok() || !FeatureJacobian(model_, poses, *track, span_, tri.p_W, &system_)) {
      ++stats.rejected_triangulation;
      continue;
    }
    // 3. χ² gate, before the projection (block-sparse, header comment).
    if (!gate_.Accepts(ProjectedChi2(system_, *state), system_.dof())) {
      ++stats.rejected_chi2;
      continue;
    }
    // 4. Left-nullspace projection; 5. compression.
    NullspaceProjectTransposed(system_.A);
    ++stats.features_used;
    stats.rows += system_.dof();
    if (normal_equations) {
      AccumulateNormalEquations(system_, &J_, &g_);
    } else {
      AccumulateGivensQr(system_, &R_t_, &r_t_);
    }
  }
  if (stats.features_used == 0) return stats;
  // 6. One EKF update from the compressed information.
  if (!normal_equations) QrInformation(R_t_, r_t_, &J_, &g_);
  if (InformationEkfUpdate(J_, g_, kImuDim, state)) {
    stats.applied = true;
  } else {
    stats.rejected_nonfinite = true;
  }
  return stats;
}

}  // namespace oat::estimation
