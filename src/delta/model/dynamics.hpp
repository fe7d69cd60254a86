#pragma once
// Dynamic models of the modified delta (docs/model.md §2): τ = M(θ) θ̈ + C(θ, θ̇) θ̇ + G(θ).
//
// Both the lumped model (§2a, the paper's) and the rigid-body model (§2b, the plant) take one
// form, fixed by six base parameters:
//   T = ½ I_arm |θ̇|² + ½ m_e |Ṗ|² + k Σ_i Ḃ_i·Ṗ                     (kinetic energy)
//   V = g [ m_e,grav z_P + Σ_i cos φ_i (g_arm cos θ_i + g_disk sin θ_i) ]   (potential, + const)
// Lagrange's equations then give
//   τ = I_arm θ̈ + m_e Jᵀ P̈ + k (W P̈ + Jᵀ Σ_j B̈_j) + G(θ),   W: row i = R d_i'ᵀ,
// with P̈ = J θ̈ + J̇ θ̇ and B̈_j = R d_j' θ̈_j - R d_j θ̇_j². The lumped model has k = 0; the exact
// slender-rod energy m/6 (|Ḃ|² + Ḃ·Ṗ + |Ṗ|²) has k = m_lp / 3 (two rods per arm).
#include <optional>

#include <Eigen/Core>

#include "delta/model/geometry.hpp"
#include "delta/model/kinematics.hpp"

namespace delta {

/// Component masses [kg]; defaults are docs/model.md §1's.
struct MassProperties {
  double platform = 0.10;   // m_m
  double long_rod = 0.03;   // m_lp, each of the six long rods
  double short_rod = 0.01;  // m_sp, each of the six short rods (three top, three bottom)
  double half_disk = 0.15;  // m_d, each closed half ring
};

/// Half-disk constants. Unset values take the closed-half-ring formulas (docs/model.md §2a errata).
struct DiskOverrides {
  std::optional<double> centroid;  // r_c [m], distance pivot → centroid
  std::optional<double> inertia;   // I_d [kg·m²], about the pivot axis
};

/// Rod-mass split: the fraction α of each long rod lumped at its upper end (paper: 2/3).
/// α_I acts on the inertial terms, α_G on the gravity terms; usually α_I = α_G.
struct RodSplit {
  double inertial = 2.0 / 3.0;
  double gravity = 2.0 / 3.0;
};

/// The base parameters of the common form above (docs/model.md §5 names: m_e, m_e_grav, I_arm, g_arm,
/// g_disk; k is the rigid model's rod coupling).
struct BaseParameters {
  double arm_inertia = 0;                // I_arm [kg·m²], per arm about its joint
  double end_effector_mass = 0;          // m_e [kg], seen by inertia
  double rod_coupling = 0;               // k [kg], cross term Ḃ_i·Ṗ (0 in the lumped model)
  double end_effector_mass_gravity = 0;  // m_e,grav [kg], seen by gravity
  double arm_gravity_moment = 0;         // g_arm = m_p R [kg·m]
  double disk_gravity_moment = 0;        // g_disk = m_d r_c [kg·m]
};

/// Closed half ring (arc + diameter) of radius R: centroid r_c = 2R/(π+2) (paper Eq. 12 erratum).
double half_ring_centroid(double disk_radius);
/// Closed half ring about its pivot: I_d = (3π+2)/(3π+6) m_d R² (paper Eq. 14 erratum).
double half_ring_inertia(double half_disk_mass, double disk_radius);

/// Lumped model (paper Eqs. 2, 13-15, corrected): m_e(α) = m_m + 3 m_sp + 6 (1-α) m_lp,
/// m_p(α) = m_sp + 2 α m_lp, I_arm = I_d + m_p(α_I) R², g_arm = m_p(α_G) R, g_disk = m_d r_c.
BaseParameters lumped_parameters(const Geometry& geometry, const MassProperties& masses,
                                 const RodSplit& split, const DiskOverrides& disk);

/// Rigid-body model (docs/model.md §2b): I_arm = I_d + (m_sp + 2/3 m_lp) R², m_e = m_m + 3 m_sp + 2 m_lp,
/// k = m_lp/3, m_e,grav = m_m + 3 m_sp + 3 m_lp, g_arm = (m_sp + m_lp) R, g_disk = m_d r_c.
BaseParameters rigid_parameters(const Geometry& geometry, const MassProperties& masses,
                                const DiskOverrides& disk);

/// A dynamic model: the constant geometry, base parameters and gravity.
struct DynamicModel {
  Geometry geometry;
  BaseParameters parameters;
  double gravity = 9.81;  // g [m/s²], gravity vector (0, 0, -g) in W
};

/// M(θ) [kg·m²], symmetric positive definite inside the workspace.
Eigen::Matrix3d mass_matrix(const DynamicModel& model, const ChainState& chain);

/// G(θ) = ∂V/∂θ [N·m], the torque that holds the arms against gravity.
Eigen::Vector3d gravity_torque(const DynamicModel& model, const ChainState& chain);

/// C(θ, θ̇) θ̇ + G(θ) [N·m].
Eigen::Vector3d bias_torque(const DynamicModel& model, const ChainState& chain);

/// τ = M(θ) θ̈ + C θ̇ + G [N·m] (chain holds θ and θ̇).
Eigen::Vector3d inverse_dynamics(const DynamicModel& model, const ChainState& chain,
                                 const Eigen::Vector3d& ddtheta);

/// T = ½ θ̇ᵀ M θ̇ [J].
double kinetic_energy(const DynamicModel& model, const ChainState& chain);

/// V(θ) [J], up to a constant.
double potential_energy(const DynamicModel& model, const ChainState& chain);

}  // namespace delta
