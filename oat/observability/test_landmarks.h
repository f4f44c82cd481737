#pragma once

// The landmark model's test fixtures (oat/observability/landmark_information.h,
// oat/model/stereo_landmark_model.h), shared by the observability tests: a rig, a moving and
// turning window start, and the generic model's state for the same motion.

#include <Eigen/Geometry>

#include "oat/model/stereo_landmark_model.h"
#include "oat/observability/landmark_information.h"
#include "oat/sensor/calibration.h"

namespace oat::testing::landmark {

inline sensor::Calibration Rig() {
  sensor::Calibration rig;
  rig.T_IC_initial.p = Eigen::Vector3d(0.05, -0.03, 0.02);
  rig.T_IC_initial.q =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, -1).normalized()));
  rig.T_IC_true = rig.T_IC_initial;
  return rig;
}

// A moving, turning vehicle at a window start.
inline LandmarkWindowState<double> Motion() {
  LandmarkWindowState<double> x;
  x.R_WI = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.5, 1).normalized()).toRotationMatrix();
  x.v_W = Eigen::Vector3d(0.8, -0.4, 0.3);
  x.omega = Eigen::Vector3d(0.4, -0.9, 0.6);
  x.accel = Eigen::Vector3d(0.7, 0.2, 9.9);
  return x;
}

// The generic model's state for the same motion and a landmark at p_C in the left camera.
inline Eigen::Matrix<double, 26, 1> GenericState(const LandmarkWindowState<double>& x,
                                                 const sensor::RigidTransform& T_IC,
                                                 const Eigen::Vector3d& p_C) {
  const Eigen::Vector3d p(1.0, -2.0, 1.5);
  Eigen::Matrix<double, 26, 1> z = Eigen::Matrix<double, 26, 1>::Zero();
  z.segment<3>(0) = p;
  z.segment<4>(3) = Eigen::Quaterniond(x.R_WI).coeffs();
  z.segment<3>(7) = x.v_W;
  z.segment<3>(16) = T_IC.p;
  z.segment<4>(19) = T_IC.q.coeffs();
  z.segment<3>(23) = p + x.R_WI * (T_IC.q * p_C + T_IC.p);
  return z;
}

inline Eigen::Matrix<double, 6, 1> GenericInput(const LandmarkWindowState<double>& x) {
  Eigen::Matrix<double, 6, 1> u;
  u << x.omega, x.accel;
  return u;
}

inline StereoLandmarkModel GenericModel(const sensor::Calibration& rig) {
  StereoLandmarkModel model;
  model.camera = rig.camera;
  model.baseline = rig.baseline;
  return model;
}

}  // namespace oat::testing::landmark
