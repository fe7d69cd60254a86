#include "delta/haptics.hpp"

#include <algorithm>
#include <cmath>

#include "delta/kinematics.hpp"

namespace delta {

double handle_damping(const Geometry& geometry, const ActuatorParameters& actuator, const Eigen::Vector3d& position,
                      const Eigen::Vector3d& direction) {
  const ChainState chain = evaluate_chain(geometry, inverse_kinematics(geometry, position));
  // θ̇ = J⁻¹ n for a unit handle velocity along n; the friction's power is θ̇ᵀ diag(b) θ̇.
  const Eigen::Vector3d joint_rate = joint_velocity(chain, direction.normalized());
  return joint_rate.dot(actuator.viscous_friction.cwiseProduct(joint_rate));
}

double colgate_stiffness_limit(double device_damping, double wall_damping, double period_s) {
  return std::max(0.0, 2.0 * (device_damping - std::abs(wall_damping)) / period_s);
}

}  // namespace delta
