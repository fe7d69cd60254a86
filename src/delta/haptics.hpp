#pragma once
// What a rendered wall can be (docs/haptics.md "Passive, stable"): the device's own damping at the
// handle, and the stiffness the sampled-data passivity condition allows.
#include <Eigen/Core>

#include "delta/geometry.hpp"
#include "delta/plant.hpp"

namespace delta {

/// The joints' viscous friction b_j [N·m·s/rad] as the handle feels it along the unit `direction`
/// n at `position` [m, W] when it is free in the other directions (a wall pushes along n only):
/// b = 1 / (nᵀ B⁻¹ n) [N·s/m] with B = J⁻ᵀ diag(b_j) J⁻¹ the handle's damping matrix (F = -B Ṗ),
/// i.e. 1 / Σ_j (Jᵀn)_j² / b_j; 0 if a joint that moves along n has no friction. Throws
/// KinematicError when the position is out of reach.
double handle_damping(const Geometry& geometry, const ActuatorParameters& actuator, const Eigen::Vector3d& position,
                      const Eigen::Vector3d& direction);

/// Colgate and Schenkel (1997): a wall of stiffness K [N/m] and damping B [N·s/m] rendered with
/// period T [s], zero-order hold and a backward-difference velocity, on a device with physical
/// damping b [N·s/m], is passive when b > K T / 2 + |B|. The largest such K: 2 (b - |B|) / T,
/// 0 when |B| >= b.
double colgate_stiffness_limit(double device_damping, double wall_damping, double period_s);

}  // namespace delta
