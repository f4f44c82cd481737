#include "oat/objective/window_information.h"

#include <array>

#include "oat/common/error.h"
#include "oat/observability/observability_matrix.h"
#include "oat/observability/visual_inertial_observability.h"

namespace oat {
namespace {

constexpr int kTangentDim = VisualInertialModel::kTangentDim;

/// The tangent blocks that hold `columns` (bit 7, kTimeOffsetBit, for t_d's column 21).
unsigned BlocksOf(const std::vector<int>& columns) {
  unsigned blocks = 0;
  for (const int c : columns) blocks |= 1u << (c / 3);
  return blocks;
}

/// Whether `columns` are 0 … n − 1, every column of an O of n columns.
bool IsEveryColumn(const std::vector<int>& columns, Eigen::Index n) {
  if (columns.size() != static_cast<size_t>(n)) return false;
  for (int i = 0; i < n; ++i) {
    if (columns[i] != i) return false;
  }
  return true;
}

/// The written-out observability matrix at a flat state (zero nominal biases), on the tangent
/// blocks `blocks` (VisualInertialObservabilityMatrix).
template <typename T>
VisualInertialO<T> ClosedFormO(const FlatState<T>& x, const sensor::RigidTransform& T_IC, int order,
                               unsigned blocks) {
  return VisualInertialObservabilityMatrix<T>(x.R_WI, x.q_WI, x.omega_I, x.a_m, T_IC.p, T_IC.q,
                                              order, blocks, &x.v_W);
}

}  // namespace

WindowInformation::WindowInformation(const FlatTrajectory<double>& layout,
                                     std::vector<double> starts)
    : starts_(std::move(starts)) {
  for (const double t : starts_) weights_.push_back(WeightsAt(layout.spline(), t, 4));
}

PoseWindowInformation::PoseWindowInformation(const FlatTrajectory<double>& layout,
                                             std::vector<double> starts,
                                             const sensor::RigidTransform& T_IC, int order,
                                             std::vector<Eigen::MatrixXd> weights)
    : WindowInformation(layout, std::move(starts)),
      T_IC_(T_IC),
      order_(order),
      W_(std::move(weights)) {
  if (W_.size() != starts_.size()) {
    ThrowFieldError("weights (count)", W_.size(), "must be one per window");
  }
}

void PoseWindowInformation::Value(const Eigen::Matrix4Xd& c, int n, const std::vector<int>& columns,
                                  Factor* O, Matrix* information) const {
  const FlatState<double> x =
      FlatnessMap(FlatOutputs(c, weights_[n], starts_[n]), AngularAcceleration::kSkip);
  const unsigned blocks = BlocksOf(columns);
  const Eigen::Index dim =
      (blocks & kTimeOffsetBit) != 0 ? VisualInertialModel::kTangentDimWithTimeOffset : kTangentDim;
  if (IsEveryColumn(columns, dim)) {
    *O = ClosedFormO(x, T_IC_, order_, blocks);
  } else {
    *O = ClosedFormO(x, T_IC_, order_, blocks)(Eigen::all, columns);
  }
  information->resize(0, 0);
}

void PoseWindowInformation::Adjoint(const Eigen::Matrix4Xd& c, int n,
                                    const std::vector<int>& columns, const Bar& O_bar, const Bar&,
                                    Eigen::Matrix4Xd* gradient) const {
  // O on FlatJets carries ∂O/∂(a, jerk, ψ, ψ̇); d_p = ⟨Ō, ∂O/∂y_p⟩ over the given columns.
  const VisualInertialO<FlatJet> O =
      ClosedFormO(FlatnessMap(SeededAttitudeOutputs(FlatOutputs(c, weights_[n], starts_[n])),
                              AngularAcceleration::kSkip),
                  T_IC_, order_, BlocksOf(columns));
  std::array<double, 8> d{};
  std::array<double, kFlatParams> through_v{};  // t_d's column: ∂O(a, t_d)/∂v_a = 1, a < 3
  bool has_v = false;
  for (size_t k = 0; k < columns.size(); ++k) {
    for (Eigen::Index r = 0; r < O.rows(); ++r) {
      const FlatJet& o = O(r, columns[k]);
      const double w = O_bar(r, static_cast<Eigen::Index>(k));
      for (int p = 0; p < o.n; ++p) d[p] += w * o.v[p];
    }
    if (columns[k] == VisualInertialModel::kDtd) {
      has_v = true;
      for (int a = 0; a < 3; ++a) through_v[3 + a] += O_bar(a, static_cast<Eigen::Index>(k));
    }
  }
  ChainAttitudeToControlPoints(d, weights_[n], 1.0, gradient);
  if (has_v) ChainToControlPoints(through_v, weights_[n], 1.0, gradient);
}

namespace {

/// The motion the landmark information depends on, at a flat state.
template <typename T>
LandmarkWindowState<T> LandmarkState(const FlatState<T>& x) {
  return {x.R_WI, x.v_W, x.omega_I, x.a_m};
}

/// A LocalJet without the position's three derivatives (which the landmark information does
/// not depend on): LandmarkJet variable i is LocalJet variable 3 + i.
LandmarkJet WithoutPosition(const LocalJet& x) {
  LandmarkJet y(x.a);
  if (x.n == 0) return y;
  y.n = kLandmarkJetSize;
  for (int i = 0; i < kLandmarkJetSize; ++i) y.v[i] = x.derivative(3 + i);
  return y;
}

}  // namespace

LandmarkWindowInformation::LandmarkWindowInformation(const FlatTrajectory<double>& layout,
                                                     std::vector<double> starts,
                                                     LandmarkInformation landmarks,
                                                     std::vector<Eigen::MatrixXd> coefficients,
                                                     std::vector<double> scale)
    : WindowInformation(layout, std::move(starts)),
      landmarks_(std::move(landmarks)),
      coefficients_(std::move(coefficients)),
      scale_(std::move(scale)) {
  if (coefficients_.size() != starts_.size() || scale_.size() != starts_.size()) {
    ThrowFieldError("coefficients, scale (count)", coefficients_.size(), "must be one per window");
  }
}

std::vector<int> LandmarkWindowInformation::Columns(const std::vector<int>&) const {
  return AllColumns(landmarks_.state_dim());
}

void LandmarkWindowInformation::Value(const Eigen::Matrix4Xd& c, int n, const std::vector<int>&,
                                      Factor* O, Matrix* information) const {
  const FlatState<double> x =
      FlatnessMap(FlatOutputs(c, weights_[n], starts_[n]), AngularAcceleration::kSkip);
  O->resize(0, landmarks_.state_dim());
  *information = scale_[n] * landmarks_.Window(LandmarkState(x), coefficients_[n]);
}

void LandmarkWindowInformation::Adjoint(const Eigen::Matrix4Xd& c, int n, const std::vector<int>&,
                                        const Bar&, const Bar& I_bar,
                                        Eigen::Matrix4Xd* gradient) const {
  const FlatState<LocalJet> x = FlatnessMap(
      SeededFlatOutputs(FlatOutputs(c, weights_[n], starts_[n])), AngularAcceleration::kSkip);
  const auto drop = [](const LocalJet& e) { return WithoutPosition(e); };
  const LandmarkWindowState<LandmarkJet> state{x.R_WI.unaryExpr(drop), x.v_W.unaryExpr(drop),
                                               x.omega_I.unaryExpr(drop), x.a_m.unaryExpr(drop)};
  const std::array<double, kLandmarkJetSize> g =
      landmarks_.Adjoint(state, coefficients_[n], scale_[n] * I_bar);
  std::array<double, kFlatParams> full{};
  for (int i = 0; i < kLandmarkJetSize; ++i) full[3 + i] = g[i];
  ChainToControlPoints(full, weights_[n], 1.0, gradient);
}

}  // namespace oat
