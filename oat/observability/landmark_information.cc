#include "oat/observability/landmark_information.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <string>

#include "oat/common/constants.h"
#include "oat/common/error.h"
#include "oat/common/so3.h"
#include "oat/model/system_model.h"
#include "oat/observability/weights.h"

namespace oat {
namespace {

constexpr int kTangent = 24;  // δz (21) and δℓ (3)
constexpr int kOutputs = 4;   // u_l, v_l, u_r, v_r

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

}  // namespace

void LandmarkModelOptions::Validate() const {
  ValidateFields(*this);
  if (!(max_depth >= min_depth)) {
    ThrowFieldError("max_depth", max_depth, "must be >= min_depth = " + ToString(min_depth));
  }
}

namespace {

// The camera-frame series of a landmark and its Jacobian (docs/math.md §13): c^(k) for
// k = 0 … r and B = ∂[c^(0); …; c^(r)]/∂δ, 3(r+1) × 24, rows k·3 + axis, in closed form:
//   e^(0) = y₀ = R_WIᵀ(ℓ − p):  ∂/∂δp = −R_WIᵀ, ∂/∂δθ = [y₀]×, ∂/∂δℓ = R_WIᵀ
//   e^(1) = −v_b:               ∂/∂δv = −R_WIᵀ, ∂/∂δθ = −[v_b]×
//   e^(2) = −â − g_b:           ∂/∂δθ = −[g_b]×, ∂/∂δb_a = I
//   e^(m) = −Ŵ^{m−2} â:         ∂/∂δb_a = Ŵ^{m−2}, ∂/∂δb_g = D_{m−2}(â)
//   d^(k) = Σ_m C(k, m) (−Ŵ)^{k−m} e^(m),  ∂((−Ŵ)^j x)/∂δb_g = −(−1)^j D_j(x)
//   c^(k) = R_ICᵀ (d^(k) − [k = 0] p_IC):  ∂/∂δp_IC = −[k = 0] R_ICᵀ, ∂/∂δθ_IC = [c^(k)]×
// with D_j(x) = ∂(Ŵ^j x)/∂ω̂ = −[Ŵ^{j−1} x]× + Ŵ D_{j−1}(x), D_0 = 0.
template <typename T>
struct CameraSeries {
  std::array<Vec3<T>, kMaxLieOrder + 1> c;
  Eigen::Matrix<T, Eigen::Dynamic, 24> B;
};

// A 3 × 24 Jacobian as its eight 3 × 3 tangent blocks (p, θ, v, b_g, b_a, p_IC, θ_IC, ℓ),
// with a mask of the non-zero ones: the products below touch only those.
template <typename T>
struct Blocks {
  std::array<Mat3<T>, 8> b;
  unsigned mask = 0;
  void Set(int block, const Mat3<T>& m) {
    b[block] = m;
    mask |= 1u << block;
  }
  void Add(int block, const Mat3<T>& m) {
    if ((mask >> block) & 1u) {
      b[block] += m;
    } else {
      Set(block, m);
    }
  }
  // this += M X, or += X when `identity` (M = I).
  void AddProduct(const Mat3<T>& M, bool identity, const Blocks& X) {
    for (int i = 0; i < 8; ++i) {
      if (((X.mask >> i) & 1u) == 0) continue;
      if (identity) {
        Add(i, X.b[i]);
      } else {
        Add(i, Mat3<T>(M * X.b[i]));
      }
    }
  }
};

// R X for a constant R: each product by the cheaper double × T.
template <typename T>
Mat3<T> ConstantTimes(const Eigen::Matrix3d& R, const Mat3<T>& X) {
  Mat3<T> out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      T sum = R(i, 0) * X(0, j);
      sum += R(i, 1) * X(1, j);
      sum += R(i, 2) * X(2, j);
      out(i, j) = sum;
    }
  }
  return out;
}

template <typename T>
CameraSeries<T> CameraSeriesOf(const LandmarkWindowState<T>& x, const Eigen::Vector3d& p_C,
                               const sensor::RigidTransform& T_IC, int order) {
  using M3 = Mat3<T>;
  enum { kP, kTheta, kV, kBg, kBa, kPic, kThetaIc, kL };
  const M3 I = M3::Identity();
  const M3 Rt = x.R_WI.transpose();
  const Eigen::Matrix3d R_IC = T_IC.q.normalized().toRotationMatrix();
  const Vec3<T> y0 = (R_IC * p_C + T_IC.p).template cast<T>();
  const Vec3<T> v_b = Rt * x.v_W;
  const Vec3<T> g_b = Rt * GravityW().cast<T>();
  const M3 W = Skew<T>(x.omega);
  const M3 minus_W = -W;
  // D_j(v) by recursion.
  const auto D = [&](const Vec3<T>& v, int j) {
    M3 d = M3::Zero();
    Vec3<T> W_v = v;  // Ŵ^{i−1} v
    for (int i = 1; i <= j; ++i) {
      d = (-Skew<T>(W_v) + W * d).eval();
      W_v = (W * W_v).eval();
    }
    return d;
  };
  std::array<Vec3<T>, kMaxLieOrder + 1> e;
  std::array<Blocks<T>, kMaxLieOrder + 1> de;
  e[0] = y0;
  de[0].Set(kP, -Rt);
  de[0].Set(kTheta, Skew<T>(y0));
  de[0].Set(kL, Rt);
  if (order >= 1) {
    e[1] = -v_b;
    de[1].Set(kV, -Rt);
    de[1].Set(kTheta, -Skew<T>(v_b));
  }
  if (order >= 2) {
    e[2] = -(x.accel + g_b);
    de[2].Set(kTheta, -Skew<T>(g_b));
    de[2].Set(kBa, I);
  }
  M3 W_power = I;  // Ŵ^{m−2}
  for (int m = 3; m <= order; ++m) {
    W_power = (W * W_power).eval();
    e[m] = -(W_power * x.accel);
    de[m].Set(kBa, W_power);
    de[m].Set(kBg, D(x.accel, m - 2));
  }
  CameraSeries<T> out;
  out.B.setZero(3 * (order + 1), kTangent);
  const Eigen::Matrix3d R_CI_value = R_IC.transpose();
  const M3 R_CI = R_CI_value.cast<T>();
  std::array<M3, kMaxLieOrder + 1> powers;  // (−Ŵ)^j
  powers[0] = I;
  for (int j = 1; j <= order; ++j) powers[j] = (minus_W * powers[j - 1]).eval();
  for (int k = 0; k <= order; ++k) {
    Vec3<T> d = Vec3<T>::Zero();
    Blocks<T> dd;
    double binomial = 1.0;  // C(k, m), from m = k down
    for (int m = k; m >= 0; --m) {
      const int j = k - m;
      if (j > 0) binomial = binomial * (m + 1) / j;
      d += binomial * (powers[j] * e[m]);
      // j = 0 has C(k, k) = 1 and (−Ŵ)⁰ = I.
      dd.AddProduct(j == 0 ? powers[0] : M3(binomial * powers[j]), j == 0, de[m]);
      if (j > 0) dd.Add(kBg, M3((j % 2 == 0 ? -binomial : binomial) * D(e[m], j)));  // −(−1)^j
    }
    Vec3<T> c = R_CI * d;
    if (k == 0) {
      c -= R_CI * T_IC.p.cast<T>();
      dd.Set(kPic, -I);  // R_CI applied below
    }
    for (int i = 0; i < 8; ++i) {
      if ((dd.mask >> i) & 1u) {
        out.B.template block<3, 3>(3 * k, 3 * i) = ConstantTimes(R_CI_value, dd.b[i]);
      }
    }
    out.B.template block<3, 3>(3 * k, 3 * kThetaIc) = Skew<T>(c);
    out.c[k] = c;
  }
  return out;
}

// A ratio series Q = X/Z (RatioSeries) and its Jacobians ∂Q_k/∂X_i and ∂Q_k/∂Z_i, by
// differentiating the recursion:
//   ∂Q_k/∂X_i = ([i = k] − Σ_{m=1}^{k} C(k, m) Z_m ∂Q_{k−m}/∂X_i) / Z_0
//   ∂Q_k/∂Z_i = (−[1 ≤ i ≤ k] C(k, i) Q_{k−i} − Σ_{m=1}^{k} C(k, m) Z_m ∂Q_{k−m}/∂Z_i
//                − [i = 0] Q_k) / Z_0
template <typename T>
struct Ratio {
  using Square = Eigen::Matrix<T, kMaxLieOrder + 1, kMaxLieOrder + 1>;
  std::array<T, kMaxLieOrder + 1> Q;
  Square dX, dZ;  // (k, i)
};

template <typename T>
Ratio<T> RatioWithJacobian(const std::array<T, kMaxLieOrder + 1>& X,
                           const std::array<T, kMaxLieOrder + 1>& Z, int order) {
  Ratio<T> r;
  r.dX.setZero();
  r.dZ.setZero();
  const T inverse = T(1.0) / Z[0];
  double C[kMaxLieOrder + 1][kMaxLieOrder + 1] = {};
  for (int k = 0; k <= order; ++k) {
    C[k][0] = 1.0;
    for (int m = 1; m <= k; ++m) C[k][m] = C[k][m - 1] * (k - m + 1) / m;
  }
  for (int k = 0; k <= order; ++k) {
    T q = X[k];
    for (int m = 1; m <= k; ++m) q -= C[k][m] * Z[m] * r.Q[k - m];
    r.Q[k] = q * inverse;
    for (int i = 0; i <= k; ++i) {
      T dx = T(i == k ? 1.0 : 0.0);
      T dz = i == 0 ? T(-r.Q[k]) : T(-(C[k][i] * r.Q[k - i]));
      for (int m = 1; m <= k - i; ++m) {
        dx -= C[k][m] * Z[m] * r.dX(k - m, i);
      }
      for (int m = 1; m <= k; ++m) {
        if (k - m >= i) dz -= C[k][m] * Z[m] * r.dZ(k - m, i);
      }
      r.dX(k, i) = dx * inverse;
      r.dZ(k, i) = dz * inverse;
    }
  }
  return r;
}

// A = ∂[pixels^(0); …; pixels^(r)]/∂[c^(0); …; c^(r)], 4(r+1) × 3(r+1): the perspective
// division term by term (the right camera sees x − b).
template <typename T>
Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> PixelSeriesJacobian(
    const std::array<Vec3<T>, kMaxLieOrder + 1>& c, const sensor::PinholeCamera& camera,
    double baseline, int order) {
  std::array<T, kMaxLieOrder + 1> x, y, z, one;
  for (int k = 0; k <= order; ++k) {
    x[k] = c[k](0);
    y[k] = c[k](1);
    z[k] = c[k](2);
    one[k] = T(k == 0 ? 1.0 : 0.0);
  }
  const Ratio<T> qx = RatioWithJacobian(x, z, order);
  const Ratio<T> qy = RatioWithJacobian(y, z, order);
  const Ratio<T> q1 = RatioWithJacobian(one, z, order);
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> A(kOutputs * (order + 1), 3 * (order + 1));
  A.setConstant(T(0.0));
  for (int k = 0; k <= order; ++k) {
    for (int i = 0; i <= k; ++i) {  // ∂/∂c^(i): only i ≤ k
      A(k * kOutputs + 0, 3 * i + 0) = camera.fx * qx.dX(k, i);
      A(k * kOutputs + 0, 3 * i + 2) = camera.fx * qx.dZ(k, i);
      A(k * kOutputs + 1, 3 * i + 1) = camera.fy * qy.dX(k, i);
      A(k * kOutputs + 1, 3 * i + 2) = camera.fy * qy.dZ(k, i);
      A(k * kOutputs + 2, 3 * i + 0) = camera.fx * qx.dX(k, i);
      A(k * kOutputs + 2, 3 * i + 2) = camera.fx * (qx.dZ(k, i) - baseline * q1.dZ(k, i));
    }
    A.row(k * kOutputs + 3) = A.row(k * kOutputs + 1);
  }
  return A;
}

void CheckLandmark(int order, const Eigen::Vector3d& p_C) {
  if (order < 0 || order > kMaxLieOrder) {
    ThrowFieldError("order", order, "Lie derivative order must be in [0, 4]");
  }
  if (!(p_C.z() > 0.0)) ThrowFieldError("landmark depth", p_C.z(), "must be > 0");
}

template <typename T>
void CheckDepth(const CameraSeries<T>& series) {
  if (!(ScalarValue(series.c[0](2)) > 0.0)) {
    ThrowFieldError("landmark depth in the camera", ScalarValue(series.c[0](2)), "must be > 0");
  }
}

}  // namespace

template <typename T>
Eigen::Matrix<T, Eigen::Dynamic, 24> LandmarkObservabilityMatrix(
    const LandmarkWindowState<T>& x, const Eigen::Vector3d& p_C, const sensor::RigidTransform& T_IC,
    const sensor::PinholeCamera& camera, double baseline, int order) {
  CheckLandmark(order, p_C);
  const CameraSeries<T> series = CameraSeriesOf(x, p_C, T_IC, order);
  CheckDepth(series);
  return PixelSeriesJacobian(series.c, camera, baseline, order) * series.B;
}

template Eigen::Matrix<double, Eigen::Dynamic, 24> LandmarkObservabilityMatrix<double>(
    const LandmarkWindowState<double>&, const Eigen::Vector3d&, const sensor::RigidTransform&,
    const sensor::PinholeCamera&, double, int);
template Eigen::Matrix<LandmarkJet, Eigen::Dynamic, 24> LandmarkObservabilityMatrix<LandmarkJet>(
    const LandmarkWindowState<LandmarkJet>&, const Eigen::Vector3d&, const sensor::RigidTransform&,
    const sensor::PinholeCamera&, double, int);

Eigen::Matrix<double, 9, 1> LandmarkFlowTangent(const LandmarkWindowState<double>& x) {
  Eigen::Matrix<double, 9, 1> f;
  f << x.v_W, x.omega, x.R_WI * x.accel + GravityW();
  return f;
}

namespace {

// [M_z, M_{p,θ,v} f, M_ℓ]: a Jacobian over [δz, δℓ] (24 columns) with the t_d column
// inserted at 21. For O it is O_td = L^{i+1}; for the camera series' B it is B f, so that
// A [B_z, B f, B_ℓ] is O with the time offset.
template <typename T, typename Derived>
Eigen::Matrix<T, Eigen::Dynamic, 25> WithTimeOffsetColumn(const Eigen::MatrixBase<Derived>& M,
                                                          const Eigen::Matrix<T, 9, 1>& f) {
  Eigen::Matrix<T, Eigen::Dynamic, 25> out(M.rows(), 25);
  out.template leftCols<21>() = M.template leftCols<21>();
  out.col(21).noalias() = M.template leftCols<9>() * f;
  out.template rightCols<3>() = M.template rightCols<3>();
  return out;
}

}  // namespace

template <typename T>
Eigen::Matrix<T, Eigen::Dynamic, 25> LandmarkObservabilityMatrixWithTimeOffset(
    const LandmarkWindowState<T>& x, const Eigen::Vector3d& p_C, const sensor::RigidTransform& T_IC,
    const sensor::PinholeCamera& camera, double baseline, int order) {
  return WithTimeOffsetColumn<T>(
      LandmarkObservabilityMatrix<T>(x, p_C, T_IC, camera, baseline, order),
      LandmarkFlowTangent(x));
}

template Eigen::Matrix<double, Eigen::Dynamic, 25>
LandmarkObservabilityMatrixWithTimeOffset<double>(const LandmarkWindowState<double>&,
                                                  const Eigen::Vector3d&,
                                                  const sensor::RigidTransform&,
                                                  const sensor::PinholeCamera&, double, int);

LandmarkSet RepresentativeLandmarks(const sensor::PinholeCamera& camera,
                                    const LandmarkModelOptions& options) {
  options.Validate();
  // Gauss–Legendre nodes and weights on [−1, 1] (Abramowitz & Stegun, Table 25.4).
  static const std::array<std::vector<std::pair<double, double>>, 5> kRules{{
      {{0.0, 2.0}},
      {{-0.5773502691896258, 1.0}, {0.5773502691896258, 1.0}},
      {{-0.7745966692414834, 5.0 / 9.0}, {0.0, 8.0 / 9.0}, {0.7745966692414834, 5.0 / 9.0}},
      {{-0.8611363115940526, 0.3478548451374538},
       {-0.3399810435848563, 0.6521451548625461},
       {0.3399810435848563, 0.6521451548625461},
       {0.8611363115940526, 0.3478548451374538}},
      {{-0.9061798459386640, 0.2369268850561891},
       {-0.5384693101056831, 0.4786286704993665},
       {0.0, 0.5688888888888889},
       {0.5384693101056831, 0.4786286704993665},
       {0.9061798459386640, 0.2369268850561891}},
  }};
  const auto& rule = kRules[static_cast<size_t>(options.grid - 1)];
  const auto map = [](double node, double lo, double hi) {
    return 0.5 * (lo + hi) + 0.5 * (hi - lo) * node;
  };
  LandmarkSet set;
  for (const auto& [nu, wu] : rule) {
    for (const auto& [nv, wv] : rule) {
      for (const auto& [nd, wd] : rule) {
        const Eigen::Vector2d pixel(map(nu, 0.0, camera.width), map(nv, 0.0, camera.height));
        const double depth = map(nd, options.min_depth, options.max_depth);
        set.p_C.push_back(depth * camera.Unproject(pixel));
        set.weight.push_back(options.per_frame * wu * wv * wd / 8.0);
      }
    }
  }
  return set;
}

LandmarkInformation::LandmarkInformation(const sensor::Calibration& rig,
                                         const LandmarkModelOptions& options, int order,
                                         bool time_offset)
    : camera_(rig.camera),
      baseline_(rig.baseline),
      T_IC_(rig.T_IC_initial),
      order_(order),
      time_offset_(time_offset) {
  options.Validate();
  if (rig.mode != sensor::SensorMode::kStereo) {
    throw Error("sensor = " + sensor::SensorModeName(rig.mode) +
                ": the landmark model predicts a stereo camera's pixels; a pose-sensor rig "
                "plans with the pose model (model: pose)");
  }
  // Distortion and the right camera's own K pass: the model plans with the pinhole
  // approximation (the header's comment).
  sensor::CheckModelledCameras(rig, "the planners' landmark model");
  if (!(rig.pixel_noise > 0.0) || !std::isfinite(rig.pixel_noise)) {
    ThrowFieldError("camera.pixel_noise", rig.pixel_noise,
                    "must be > 0 for the landmark model (its weight is 1 / σ²)");
  }
  if (!(rig.camera.fx > 0.0)) {
    ThrowFieldError("camera.intrinsics (fx)", rig.camera.fx, "focal lengths must be > 0");
  }
  if (!(rig.camera.fy > 0.0)) {
    ThrowFieldError("camera.intrinsics (fy)", rig.camera.fy, "focal lengths must be > 0");
  }
  if (order < 0 || order > kMaxLieOrder) {
    ThrowFieldError("order", order, "Lie derivative order must be in [0, 4]");
  }
  T_IC_.q.normalize();
  pixel_information_ = 1.0 / (rig.pixel_noise * rig.pixel_noise);
  prior_information_ = 1.0 / (options.prior_std * options.prior_std);
  landmarks_ = RepresentativeLandmarks(rig.camera, options);
}

void LandmarkInformation::SetLandmarks(LandmarkSet landmarks) {
  if (landmarks.weight.empty()) landmarks.weight.assign(landmarks.p_C.size(), 1.0);
  if (landmarks.weight.size() != landmarks.p_C.size()) {
    ThrowFieldError("landmarks (weights)", landmarks.weight.size(),
                    "must be one per landmark (" + std::to_string(landmarks.p_C.size()) + ")");
  }
  landmarks_ = std::move(landmarks);
}

namespace {

LandmarkWindowState<double> ValueOf(const LandmarkWindowState<LandmarkJet>& x) {
  const auto value = [](const LandmarkJet& e) { return e.a; };
  return {x.R_WI.unaryExpr(value), x.v_W.unaryExpr(value), x.omega.unaryExpr(value),
          x.accel.unaryExpr(value)};
}

// g_p += ⟨f̄, ∂f/∂x_p⟩ for f = [v_W; ω̂; R_WI â + g], from the jets' derivatives of v_W, ω̂,
// R_WI and â (∂(R â)_i = Σ_k ∂R_ik â_k + R_ik ∂â_k), without jet arithmetic.
void ContractFlowTangent(const LandmarkWindowState<LandmarkJet>& x,
                         const Eigen::Matrix<double, 9, 1>& f_bar,
                         std::array<double, kLandmarkJetSize>* g) {
  const auto add = [g](const LandmarkJet& e, double bar) {
    for (int p = 0; p < e.n; ++p) (*g)[p] += bar * e.v[p];
  };
  for (int i = 0; i < 3; ++i) {
    add(x.v_W(i), f_bar(i));
    add(x.omega(i), f_bar(3 + i));
    for (int k = 0; k < 3; ++k) {
      add(x.R_WI(i, k), f_bar(6 + i) * x.accel(k).a);
      add(x.accel(k), f_bar(6 + i) * x.R_WI(i, k).a);
    }
  }
}

// One landmark's marginal information Ĩ and the K of its adjoint's E = [I, −K], over the
// kStateDim state columns of O (δz, or [δz, t_d]) followed by δℓ.
struct Marginal {
  Eigen::MatrixXd information;  // kStateDim × kStateDim
  Eigen::MatrixXd K;            // 𝒥_zℓ 𝒥_ℓℓ⁻¹, kStateDim × 3
  Eigen::MatrixXd WO;           // W O, rows × (kStateDim + 3)
};

template <int kStateDim>
Marginal Marginalize(const Eigen::MatrixXd& O, const Eigen::MatrixXd& W, double prior) {
  Marginal m;
  m.WO.noalias() = W * O;
  Eigen::MatrixXd joint(kStateDim + 3, kStateDim + 3);
  joint.noalias() = O.transpose() * m.WO;
  joint.bottomRightCorner<3, 3>().diagonal().array() += prior;
  const Eigen::LLT<Eigen::Matrix3d> llt(Eigen::Matrix3d(joint.bottomRightCorner<3, 3>()));
  if (llt.info() != Eigen::Success) {
    throw Error(
        "landmark information: a landmark's information is not positive definite (check "
        "landmarks.prior_std and the camera's intrinsics)");
  }
  m.K = llt.solve(Eigen::Matrix<double, 3, kStateDim>(joint.bottomLeftCorner<3, kStateDim>()))
            .transpose();
  m.information = joint.topLeftCorner<kStateDim, kStateDim>();
  m.information.noalias() -= m.K * joint.bottomLeftCorner<3, kStateDim>();
  m.information = 0.5 * (m.information + m.information.transpose()).eval();
  return m;
}

}  // namespace

Eigen::MatrixXd LandmarkInformation::Window(const LandmarkWindowState<double>& x,
                                            const Eigen::MatrixXd& coefficients) const {
  return time_offset_ ? WindowOf<22>(x, coefficients) : WindowOf<21>(x, coefficients);
}

std::array<double, kLandmarkJetSize> LandmarkInformation::Adjoint(
    const LandmarkWindowState<LandmarkJet>& x, const Eigen::MatrixXd& coefficients,
    const Eigen::MatrixXd& I_bar) const {
  if (I_bar.rows() != state_dim() || I_bar.cols() != state_dim()) {
    ThrowFieldError("landmark information adjoint (the size of Ī)",
                    std::to_string(I_bar.rows()) + " × " + std::to_string(I_bar.cols()),
                    "must be " + std::to_string(state_dim()) + " square");
  }
  return time_offset_ ? AdjointOf<22>(x, coefficients, I_bar)
                      : AdjointOf<21>(x, coefficients, I_bar);
}

template <int kStateDim>
Eigen::MatrixXd LandmarkInformation::WindowOf(const LandmarkWindowState<double>& x,
                                              const Eigen::MatrixXd& coefficients) const {
  const Eigen::MatrixXd W =
      KroneckerWeight(coefficients, pixel_information_ * Eigen::Matrix4d::Identity());
  Eigen::MatrixXd I = Eigen::MatrixXd::Zero(kStateDim, kStateDim);
  for (size_t j = 0; j < landmarks_.p_C.size(); ++j) {
    Eigen::MatrixXd O;
    if constexpr (kStateDim == 22) {
      O = LandmarkObservabilityMatrixWithTimeOffset<double>(x, landmarks_.p_C[j], T_IC_, camera_,
                                                            baseline_, order_);
    } else {
      O = LandmarkObservabilityMatrix<double>(x, landmarks_.p_C[j], T_IC_, camera_, baseline_,
                                              order_);
    }
    I += landmarks_.weight[j] * Marginalize<kStateDim>(O, W, prior_information_).information;
  }
  return I;
}

template <int kStateDim>
std::array<double, kLandmarkJetSize> LandmarkInformation::AdjointOf(
    const LandmarkWindowState<LandmarkJet>& x, const Eigen::MatrixXd& coefficients,
    const Eigen::MatrixXd& I_bar_in) const {
  const Eigen::MatrixXd W =
      KroneckerWeight(coefficients, pixel_information_ * Eigen::Matrix4d::Identity());
  const Eigen::MatrixXd I_bar = 0.5 * (I_bar_in + I_bar_in.transpose());
  std::array<double, kLandmarkJetSize> g{};
  const auto value = [](const LandmarkJet& e) { return e.a; };
  const auto contract = [&g](const auto& jets, const Eigen::MatrixXd& bar) {
    for (Eigen::Index col = 0; col < jets.cols(); ++col) {
      for (Eigen::Index r = 0; r < jets.rows(); ++r) {
        const LandmarkJet& o = jets(r, col);
        const double b = bar(r, col);
        for (int p = 0; p < o.n; ++p) g[p] += b * o.v[p];
      }
    }
  };
  // With t_d, O = A B' with B' = [B_z, B f, B_ℓ]; B̄' reaches B and the flow tangent f by
  // hand (B̄_{p,θ,v} += b̄ fᵀ, f̄ += B_{p,θ,v}ᵀ b̄, b̄ = B̄'s t_d column), so the jets are
  // those of the path without t_d, and f̄ meets the motion's jets once per window.
  Eigen::Matrix<double, 9, 1> f, f_bar;
  if constexpr (kStateDim == 22) {
    f = LandmarkFlowTangent(ValueOf(x));
    f_bar.setZero();
  }
  for (size_t j = 0; j < landmarks_.p_C.size(); ++j) {
    CheckLandmark(order_, landmarks_.p_C[j]);
    // O = A B: the camera series' Jacobian B in closed form and the division's A, both
    // with their derivatives; Ō reaches them as Ā = Ō Bᵀ and B̄ = Aᵀ Ō.
    const CameraSeries<LandmarkJet> series = CameraSeriesOf(x, landmarks_.p_C[j], T_IC_, order_);
    CheckDepth(series);
    const Eigen::Matrix<LandmarkJet, Eigen::Dynamic, Eigen::Dynamic> A_jet =
        PixelSeriesJacobian(series.c, camera_, baseline_, order_);
    const Eigen::MatrixXd A = A_jet.unaryExpr(value);
    Eigen::MatrixXd B = series.B.unaryExpr(value);
    if constexpr (kStateDim == 22) B = WithTimeOffsetColumn<double>(B, f);
    const Eigen::MatrixXd O = A * B;
    const Marginal m = Marginalize<kStateDim>(O, W, prior_information_);
    // Ō = 2 w W O Eᵀ Ī E with E = [I, −K]: X = (W O Eᵀ) Ī, Ō = 2w [X, −X K].
    const Eigen::MatrixXd WOEt = m.WO.leftCols(kStateDim) - m.WO.rightCols(3) * m.K.transpose();
    const Eigen::MatrixXd X = 2.0 * landmarks_.weight[j] * (WOEt * I_bar);
    Eigen::MatrixXd O_bar(O.rows(), kStateDim + 3);
    O_bar.leftCols(kStateDim) = X;
    O_bar.rightCols(3).noalias() = -X * m.K;
    contract(A_jet, O_bar * B.transpose());
    if constexpr (kStateDim == 22) {
      const Eigen::MatrixXd B_bar_td = A.transpose() * O_bar;
      const Eigen::VectorXd b_bar = B_bar_td.col(21);
      Eigen::MatrixXd B_bar(B_bar_td.rows(), kTangent);
      B_bar.leftCols(21) = B_bar_td.leftCols(21);
      B_bar.leftCols(9).noalias() += b_bar * f.transpose();
      B_bar.rightCols(3) = B_bar_td.rightCols(3);
      f_bar.noalias() += B.leftCols(9).transpose() * b_bar;
      contract(series.B, B_bar);
    } else {
      contract(series.B, A.transpose() * O_bar);
    }
  }
  if constexpr (kStateDim == 22) ContractFlowTangent(x, f_bar, &g);
  return g;
}

}  // namespace oat
