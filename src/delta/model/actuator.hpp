#pragma once
// What the motors add to the mechanism at each joint (docs/model.md §2b): reflected rotor inertia,
// friction and the torque limit. The plant applies them (sim/plant.hpp); identification fits the
// friction (model/regressor.hpp).
#include <limits>

#include <Eigen/Core>

namespace delta {

/// Per-joint actuation and losses; all off by default.
struct ActuatorParameters {
  Eigen::Vector3d rotor_inertia = Eigen::Vector3d::Zero();     // n² J_m [kg·m²], reflected to the joint
  Eigen::Vector3d gear_ratio = Eigen::Vector3d::Ones();        // n = θ_m / θ
  Eigen::Vector3d viscous_friction = Eigen::Vector3d::Zero();  // b [N·m·s/rad]
  Eigen::Vector3d coulomb_friction = Eigen::Vector3d::Zero();  // f_c [N·m]
  double coulomb_velocity = 0.01;  // ω_s [rad/s]: Coulomb friction is f_c tanh(θ̇/ω_s)
  Eigen::Vector3d torque_limit =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());  // τ_max [N·m]
};

}  // namespace delta
