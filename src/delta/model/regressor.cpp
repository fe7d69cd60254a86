#include "delta/model/regressor.hpp"

#include <cmath>

namespace delta {

const std::array<ParameterInfo, kParameterCount>& parameter_info() {
  static const std::array<ParameterInfo, kParameterCount> table{{
      {"m_e", "kg", "end-effector mass seen by inertia"},
      {"m_e_grav", "kg", "end-effector mass seen by gravity"},
      {"I_arm", "kg*m^2", "arm inertia about its joint (half disk, tip mass, rotor)"},
      {"g_arm", "kg*m", "arm-tip gravity moment m_p R"},
      {"g_disk", "kg*m", "half-disk gravity moment m_d r_c"},
      {"b1", "N*m*s/rad", "viscous friction, joint 1"},
      {"b2", "N*m*s/rad", "viscous friction, joint 2"},
      {"b3", "N*m*s/rad", "viscous friction, joint 3"},
      {"f_c1", "N*m", "Coulomb friction, joint 1"},
      {"f_c2", "N*m", "Coulomb friction, joint 2"},
      {"f_c3", "N*m", "Coulomb friction, joint 3"},
  }};
  return table;
}

ParameterVector parameter_vector(const BaseParameters& parameters, const ActuatorParameters& actuator) {
  ParameterVector pi;
  pi << parameters.end_effector_mass, parameters.end_effector_mass_gravity, parameters.arm_inertia,
      parameters.arm_gravity_moment, parameters.disk_gravity_moment, actuator.viscous_friction,
      actuator.coulomb_friction;
  return pi;
}

RegressorRows regressor(const Geometry& geometry, double gravity, const ChainState& chain,
                        const Eigen::Vector3d& ddtheta, double coulomb_velocity) {
  RegressorRows y = RegressorRows::Zero();
  const Eigen::Vector3d acceleration = chain.jacobian * ddtheta + chain.jacobian_dot_dtheta;  // P̈
  y.col(0) = chain.jacobian.transpose() * acceleration;
  y.col(1) = gravity * chain.jacobian.row(2).transpose();
  y.col(2) = ddtheta;
  for (int joint = 0; joint < 3; ++joint) {
    const double c = gravity * geometry.cos_arm_angle[joint];
    y(joint, 3) = -c * chain.sin_theta[joint];
    y(joint, 4) = c * chain.cos_theta[joint];
    y(joint, kMassParameterCount + joint) = chain.dtheta[joint];
    y(joint, kMassParameterCount + 3 + joint) = std::tanh(chain.dtheta[joint] / coulomb_velocity);
  }
  return y;
}

Eigen::Vector3d rod_coupling_column(const Geometry& geometry, const ChainState& chain,
                                    const Eigen::Vector3d& ddtheta) {
  const double r = geometry.disk_radius;
  const Eigen::Vector3d acceleration = chain.jacobian * ddtheta + chain.jacobian_dot_dtheta;  // P̈
  // Σ_j B̈_j = R Σ_j (d_j' θ̈_j − d_j θ̇_j²)
  const Eigen::Vector3d tips = r * (chain.arm_tangent.transpose() * ddtheta -
                                    chain.arm_direction.transpose() * chain.dtheta.cwiseAbs2());
  return r * chain.arm_tangent * acceleration + chain.jacobian.transpose() * tips;
}

}  // namespace delta
