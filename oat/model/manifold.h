#pragma once

/// State manifolds as products of blocks: Euclidean blocks R^n and unit quaternions S³
/// (stored in Eigen's coefficient order x, y, z, w). The tangent space stacks the blocks'
/// tangent spaces; a quaternion block is perturbed locally (right):
///
///     z ⊞ δ:  Euclidean  x + δ,   quaternion  q ⊗ Exp(δθ)          (docs/architecture.md §3)
///     z₁ ⊟ z₀: Euclidean x₁ − x₀,  quaternion  Log(q₀⁻¹ ⊗ q₁)
///
/// J_⊞ = ∂(z ⊞ δ)/∂δ at δ = 0 maps tangent vectors to state-coordinate vectors; the
/// observability matrix is ∂L/∂z · J_⊞ (docs/math.md §2).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <string_view>

#include "oat/common/error.h"
#include "oat/common/so3.h"

namespace oat {

enum class BlockKind { kEuclidean, kQuaternion };

/// One named block of a state vector.
struct StateBlock {
  std::string_view name;
  BlockKind kind;
  int offset;          ///< first coordinate in the state vector
  int size;            ///< coordinates (4 for a quaternion)
  int tangent_offset;  ///< first coordinate in the tangent vector
  int tangent_size;    ///< tangent dimension (3 for a quaternion)
};

constexpr StateBlock EuclideanBlock(std::string_view name, int offset, int tangent_offset,
                                    int size) {
  return {name, BlockKind::kEuclidean, offset, size, tangent_offset, size};
}
constexpr StateBlock QuaternionBlock(std::string_view name, int offset, int tangent_offset) {
  return {name, BlockKind::kQuaternion, offset, 4, tangent_offset, 3};
}

/// z ⊞ δ for any scalar (δ may carry derivatives).
template <typename T, int NZ, int NT, size_t NB>
Eigen::Matrix<T, NZ, 1> Plus(const std::array<StateBlock, NB>& blocks,
                             const Eigen::Matrix<T, NZ, 1>& z,
                             const Eigen::Matrix<T, NT, 1>& delta) {
  Eigen::Matrix<T, NZ, 1> out = z;
  for (const StateBlock& b : blocks) {
    if (b.kind == BlockKind::kEuclidean) {
      out.segment(b.offset, b.size) += delta.segment(b.tangent_offset, b.size);
    } else if constexpr (NZ >= 4) {  // a quaternion block needs room for 4 coordinates
      const Eigen::Quaternion<T> q(z.template segment<4>(b.offset));
      const Eigen::Matrix<T, 3, 1> theta = delta.template segment<3>(b.tangent_offset);
      out.template segment<4>(b.offset) = (q * QuaternionExp<T>(theta)).coeffs();
    }
  }
  return out;
}

/// z₁ ⊟ z₀ (double only; used to compare states).
template <int NZ, int NT, size_t NB>
Eigen::Matrix<double, NT, 1> Minus(const std::array<StateBlock, NB>& blocks,
                                   const Eigen::Matrix<double, NZ, 1>& z1,
                                   const Eigen::Matrix<double, NZ, 1>& z0) {
  Eigen::Matrix<double, NT, 1> out;
  for (const StateBlock& b : blocks) {
    if (b.kind == BlockKind::kEuclidean) {
      out.segment(b.tangent_offset, b.size) =
          z1.segment(b.offset, b.size) - z0.segment(b.offset, b.size);
    } else if constexpr (NZ >= 4) {
      const Eigen::Quaterniond q0(z0.template segment<4>(b.offset));
      const Eigen::Quaterniond q1(z1.template segment<4>(b.offset));
      out.template segment<3>(b.tangent_offset) = QuaternionLog(q0.conjugate() * q1);
    }
  }
  return out;
}

/// J_⊞ at z: for a quaternion block ∂(q ⊗ Exp(δθ))/∂δθ at 0 = ½ [q]_L [0; I₃].
template <int NZ, int NT, size_t NB>
Eigen::Matrix<double, NZ, NT> PlusJacobian(const std::array<StateBlock, NB>& blocks,
                                           const Eigen::Matrix<double, NZ, 1>& z) {
  Eigen::Matrix<double, NZ, NT> J = Eigen::Matrix<double, NZ, NT>::Zero();
  for (const StateBlock& b : blocks) {
    if (b.kind == BlockKind::kEuclidean) {
      J.block(b.offset, b.tangent_offset, b.size, b.size).setIdentity();
    } else if constexpr (NZ >= 4) {
      const Eigen::Quaterniond q(z.template segment<4>(b.offset));
      for (int i = 0; i < 3; ++i) {
        Eigen::Quaterniond e(0, 0, 0, 0);
        e.vec()(i) = 0.5;
        J.template block<4, 1>(b.offset, b.tangent_offset + i) = (q * e).coeffs();
      }
    }
  }
  return J;
}

/// The block named `name`; throws Error listing the valid names otherwise.
template <size_t NB>
const StateBlock& FindBlock(const std::array<StateBlock, NB>& blocks, std::string_view name) {
  for (const StateBlock& b : blocks) {
    if (b.name == name) return b;
  }
  std::string names;
  for (const StateBlock& b : blocks) names += (names.empty() ? "" : ", ") + std::string(b.name);
  throw Error("state block '" + std::string(name) + "': unknown (this model has: " + names + ")");
}

}  // namespace oat
