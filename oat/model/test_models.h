#pragma once

// Random states and inputs shared by the observability tests.

#include <random>

#include "oat/model/visual_inertial_model.h"

namespace oat::testing {

inline Eigen::Matrix<double, 23, 1> RandomViState(unsigned seed) {
  using Vi = VisualInertialModel;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix<double, 23, 1> z;
  for (int i = 0; i < 23; ++i) z(i) = u(rng);
  z.segment<4>(Vi::kQ).normalize();
  z.segment<4>(Vi::kQic).normalize();
  z.segment<3>(Vi::kBg) *= 0.1;
  z.segment<3>(Vi::kBa) *= 0.3;
  return z;
}

inline Eigen::Matrix<double, 6, 1> RandomViInput(unsigned seed) {
  std::mt19937 rng(seed + 1000);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix<double, 6, 1> in;
  in << u(rng), u(rng), u(rng), 2 * u(rng), 2 * u(rng), 9.81 + u(rng);
  return in;
}

}  // namespace oat::testing
