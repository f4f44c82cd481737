#pragma once

// The sensor rig the objective's tests share.

#include <Eigen/Geometry>
#include <cmath>

#include "oat/sensor/calibration.h"

namespace oat::testing {

/// The default rig with a nominal camera mounting away from the identity.
inline sensor::Calibration TestRig() {
  sensor::Calibration rig;
  rig.T_IC_initial.p = Eigen::Vector3d(0.08, -0.03, 0.05);
  rig.T_IC_initial.q = Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()) *
                                          Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()));
  return rig;
}

}  // namespace oat::testing
