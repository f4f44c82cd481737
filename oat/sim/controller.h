#pragma once

/// The Lee geometric tracking controller on SE(3) (T. Lee, M. Leok, N. H. McClamroch,
/// "Geometric tracking control of a quadrotor UAV on SE(3)", CDC 2010), with the
/// feed-forward of the flatness map (desired acceleration, angular velocity and angular
/// acceleration), gains as RotorS' Lee position controller for the hummingbird:
///
///     e_p = p − p_d,  e_v = v − v_d
///     F   = −K_p e_p − K_v e_v + m (a_d − g_W) + F_drag          (desired force, W)
///     z_d = F / ‖F‖,  y_d = z_d × x_ψ / ‖·‖,  x_d = y_d × z_d,  x_ψ = (cos ψ_d, sin ψ_d, 0)
///     f   = F · R z_I                                             (collective thrust)
///     e_R = ½ (R_dᵀ R − Rᵀ R_d)^∨,  e_ω = ω − Rᵀ R_d ω_d
///     τ   = −K_R e_R − K_ω e_ω + ω × J ω − J ([ω]× Rᵀ R_d ω_d − Rᵀ R_d α_d)
///
/// F_drag is the rotor drag the vehicle model predicts at the current rotor speeds; without
/// it the vehicle lags the plan by centimetres at 2 m/s.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "oat/sim/vehicle.h"
#include "oat/trajectory/flatness.h"

namespace oat::sim {

struct LeeControllerOptions {
  Eigen::Vector3d position_gain{4.0, 4.0, 4.0};        ///< K_p / m [1/s²]
  Eigen::Vector3d velocity_gain{2.7, 2.7, 2.7};        ///< K_v / m [1/s]
  Eigen::Vector3d attitude_gain{2.0, 3.0, 0.15};       ///< K_R [N m/rad]
  Eigen::Vector3d angular_rate_gain{0.4, 0.52, 0.18};  ///< K_ω [N m s/rad]
  bool drag_compensation = true;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("position_gain", &position_gain);
    a->Visit("velocity_gain", &velocity_gain);
    a->Visit("attitude_gain", &attitude_gain);
    a->Visit("angular_rate_gain", &angular_rate_gain);
    a->Visit("drag_compensation", &drag_compensation);
  }
  /// Throws Error naming a non-positive or non-finite gain.
  void Validate() const;
};

/// Collective thrust [N] and body torque [N m].
struct ControlWrench {
  double thrust = 0.0;
  Eigen::Vector3d torque_I = Eigen::Vector3d::Zero();
};

class LeeController {
 public:
  LeeController(const VehicleParameters& vehicle, const LeeControllerOptions& options);

  /// The wrench that tracks `desired` from `state` with the rotors at `rotor_speeds`.
  ControlWrench Compute(const VehicleState& state, const FlatState<double>& desired,
                        double desired_yaw, const Eigen::Vector4d& rotor_speeds) const;

 private:
  VehicleParameters vehicle_;
  LeeControllerOptions options_;
};

}  // namespace oat::sim
