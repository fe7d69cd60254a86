#include "delta/haptics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "delta/kinematics.hpp"

namespace delta {

double handle_damping(const Geometry& geometry, const ActuatorParameters& actuator, const Eigen::Vector3d& position,
                      const Eigen::Vector3d& direction) {
  // The handle's damping matrix is B = J⁻ᵀ diag(b_j) J⁻¹ (F = -B Ṗ). A wall pushes along n only and
  // leaves the handle free in the other directions, so the velocity a force f n causes is
  // -f B⁻¹ n and the damping felt along n is 1 / (nᵀ B⁻¹ n), with B⁻¹ = J diag(1/b_j) Jᵀ:
  // 1 / Σ_j (Jᵀ n)_j² / b_j. (nᵀ B n, the damping when the handle is held to move along n only,
  // is never smaller, and agrees only where n is an eigenvector of B, e.g. on the symmetry axis.)
  const Eigen::Matrix3d j = jacobian(geometry, inverse_kinematics(geometry, position));
  const Eigen::Vector3d lever = j.transpose() * direction.normalized();  // [m/rad]
  double compliance = 0;  // nᵀ B⁻¹ n [m/(N·s)]
  for (int k = 0; k < 3; ++k) {
    if (lever[k] == 0) continue;
    if (!(actuator.viscous_friction[k] > 0)) return 0.0;  // a joint without friction lets the handle move freely along n
    compliance += lever[k] * lever[k] / actuator.viscous_friction[k];
  }
  return compliance > 0 ? 1.0 / compliance : std::numeric_limits<double>::infinity();
}

double colgate_stiffness_limit(double device_damping, double wall_damping, double period_s) {
  return std::max(0.0, 2.0 * (device_damping - std::abs(wall_damping)) / period_s);
}

}  // namespace delta
