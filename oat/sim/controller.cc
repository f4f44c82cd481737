#include "oat/sim/controller.h"

#include <cmath>

#include "oat/common/constants.h"
#include "oat/common/error.h"
#include "oat/common/so3.h"

namespace oat::sim {
namespace {

Eigen::Vector3d Vee(const Eigen::Matrix3d& S) { return {S(2, 1), S(0, 2), S(1, 0)}; }

void CheckGain(const char* name, const Eigen::Vector3d& gain) {
  for (int i = 0; i < 3; ++i) {
    CheckPositive(std::string("controller.") + name + "[" + std::to_string(i) + "]", gain[i]);
  }
}

}  // namespace

void LeeControllerOptions::Validate() const {
  CheckGain("position_gain", position_gain);
  CheckGain("velocity_gain", velocity_gain);
  CheckGain("attitude_gain", attitude_gain);
  CheckGain("angular_rate_gain", angular_rate_gain);
}

LeeController::LeeController(const VehicleParameters& vehicle, const LeeControllerOptions& options)
    : vehicle_(vehicle), options_(options) {
  options_.Validate();
}

ControlWrench LeeController::Compute(const VehicleState& x, const FlatState<double>& desired,
                                     double desired_yaw,
                                     const Eigen::Vector4d& rotor_speeds) const {
  const double m = vehicle_.mass;
  const Eigen::Matrix3d R = x.q_WI.toRotationMatrix();
  const Eigen::Vector3d e_p = x.p_WI - desired.p_WI;
  const Eigen::Vector3d e_v = x.v_W - desired.v_W;
  Eigen::Vector3d F = m * (-options_.position_gain.cwiseProduct(e_p) -
                           options_.velocity_gain.cwiseProduct(e_v) + desired.a_W - GravityW());
  if (options_.drag_compensation) {
    const Eigen::Vector3d v_I = R.transpose() * x.v_W;
    F += R * (vehicle_.rotor_drag_coefficient * rotor_speeds.sum() *
              Eigen::Vector3d(v_I.x(), v_I.y(), 0.0));
  }

  // Desired attitude from the force direction and the heading, as the flatness map builds it.
  const double norm = F.norm();
  const Eigen::Vector3d z_d = norm > 1e-9 ? Eigen::Vector3d(F / norm) : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d x_psi(std::cos(desired_yaw), std::sin(desired_yaw), 0.0);
  Eigen::Vector3d y_d = z_d.cross(x_psi);
  y_d = y_d.norm() > 1e-9 ? Eigen::Vector3d(y_d.normalized()) : desired.R_WI.col(1);
  const Eigen::Vector3d x_d = y_d.cross(z_d);
  Eigen::Matrix3d R_d;
  R_d << x_d, y_d, z_d;

  ControlWrench out;
  out.thrust = F.dot(R.col(2));
  const Eigen::Matrix3d R_rel = R.transpose() * R_d;
  const Eigen::Vector3d e_R = 0.5 * Vee(R_d.transpose() * R - R_rel);
  const Eigen::Vector3d omega_d = R_rel * desired.omega_I;
  const Eigen::Vector3d alpha_d = R_rel * desired.alpha_I;
  const Eigen::Vector3d e_omega = x.omega_I - omega_d;
  const Eigen::Matrix3d& J = vehicle_.inertia;
  out.torque_I = -options_.attitude_gain.cwiseProduct(e_R) -
                 options_.angular_rate_gain.cwiseProduct(e_omega) + x.omega_I.cross(J * x.omega_I) -
                 J * (Skew(x.omega_I) * omega_d - alpha_d);
  return out;
}

}  // namespace oat::sim
