#pragma once

/// A planar unicycle z = (x, y, θ), u = (v, ω): ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω, with either
/// a position sensor h = (x, y) or a range sensor h = √(x² + y²) to the origin. Its
/// unobservable cases are known in closed form: with the position sensor the heading is
/// unobservable when v = 0 (O has rank 2, null space e_θ); with the range sensor a rotation
/// of the whole state about the origin, (−y, x, 1), is never observable.

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "oat/model/manifold.h"
#include "oat/model/system_model.h"

namespace oat {

enum class UnicycleSensor { kPosition, kRange };

template <UnicycleSensor kSensor>
struct UnicycleModel {
  static constexpr int kStateDim = 3;
  static constexpr int kTangentDim = 3;
  static constexpr int kInputDim = 2;
  static constexpr int kOutputDim = kSensor == UnicycleSensor::kPosition ? 2 : 1;
  static constexpr int kNoiseDim = 2;  // on the speed and the turn rate
  static constexpr std::array<StateBlock, 2> kBlocks{EuclideanBlock("position", 0, 0, 2),
                                                     EuclideanBlock("heading", 2, 2, 1)};

  template <typename T>
  Eigen::Matrix<T, 3, 1> Dynamics(const Eigen::Matrix<T, 3, 1>& z,
                                  const Eigen::Matrix<T, 2, 1>& u) const {
    using std::cos;
    using std::sin;
    return {u(0) * cos(z(2)), u(0) * sin(z(2)), u(1)};
  }

  template <typename T>
  Eigen::Matrix<T, kOutputDim, 1> Measurement(const Eigen::Matrix<T, 3, 1>& z) const {
    using std::sqrt;
    if constexpr (kSensor == UnicycleSensor::kPosition) {
      return z.template head<2>();
    } else {
      Eigen::Matrix<T, 1, 1> h;
      h(0) = sqrt(z(0) * z(0) + z(1) * z(1));
      return h;
    }
  }

  template <typename T>
  void ErrorStateJacobians(const Eigen::Matrix<T, 3, 1>& z, const Eigen::Matrix<T, 2, 1>& u,
                           Eigen::Matrix<T, 3, 3>* F, Eigen::Matrix<T, 3, 2>* G) const {
    using std::cos;
    using std::sin;
    F->setZero();
    (*F)(0, 2) = -u(0) * sin(z(2));
    (*F)(1, 2) = u(0) * cos(z(2));
    G->setZero();
    (*G)(0, 0) = cos(z(2));
    (*G)(1, 0) = sin(z(2));
    (*G)(2, 1) = T(1);
  }
};

}  // namespace oat
