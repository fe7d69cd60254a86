#include "delta/model/dynamics.hpp"

#include "delta/cpu_dispatch.hpp"
#include <cmath>
#include <numbers>

namespace delta {

namespace {
constexpr double kPi = std::numbers::pi;

// W: row i = R d_i'ᵀ, so that Ḃ_i = W.row(i)ᵀ θ̇_i.
Eigen::Matrix3d tip_tangents(const DynamicModel& model, const ChainState& chain) {
  return model.geometry.disk_radius * chain.arm_tangent;
}

double disk_centroid(const Geometry& geometry, const DiskOverrides& disk) {
  return disk.centroid.value_or(half_ring_centroid(geometry.disk_radius));
}

double disk_inertia(const Geometry& geometry, const MassProperties& masses,
                    const DiskOverrides& disk) {
  return disk.inertia.value_or(half_ring_inertia(masses.half_disk, geometry.disk_radius));
}
}  // namespace

double half_ring_centroid(double disk_radius) { return 2.0 * disk_radius / (kPi + 2.0); }

double half_ring_inertia(double half_disk_mass, double disk_radius) {
  return (3.0 * kPi + 2.0) / (3.0 * kPi + 6.0) * half_disk_mass * disk_radius * disk_radius;
}

BaseParameters lumped_parameters(const Geometry& geometry, const MassProperties& masses,
                                 const RodSplit& split, const DiskOverrides& disk) {
  const double r = geometry.disk_radius;
  auto end_effector_mass = [&](double alpha) {  // paper Eq. 2
    return masses.platform + 3.0 * masses.short_rod + 6.0 * (1.0 - alpha) * masses.long_rod;
  };
  auto tip_mass = [&](double alpha) {  // paper Eq. 13
    return masses.short_rod + 2.0 * alpha * masses.long_rod;
  };
  BaseParameters p;
  p.arm_inertia = disk_inertia(geometry, masses, disk) + tip_mass(split.inertial) * r * r;
  p.end_effector_mass = end_effector_mass(split.inertial);
  p.rod_coupling = 0.0;
  p.end_effector_mass_gravity = end_effector_mass(split.gravity);
  p.arm_gravity_moment = tip_mass(split.gravity) * r;
  p.disk_gravity_moment = masses.half_disk * disk_centroid(geometry, disk);
  return p;
}

BaseParameters rigid_parameters(const Geometry& geometry, const MassProperties& masses,
                                const DiskOverrides& disk) {
  // Per arm: half disk (I_d), top short rod at B_i (m_sp R²), two long rods with
  // T = m_lp/6 (|Ḃ|² + Ḃ·Ṗ + |Ṗ|²) each; platform and bottom short rods translate with P.
  const double r = geometry.disk_radius;
  BaseParameters p;
  p.arm_inertia = disk_inertia(geometry, masses, disk) +
                  (masses.short_rod + 2.0 / 3.0 * masses.long_rod) * r * r;
  p.end_effector_mass = masses.platform + 3.0 * masses.short_rod + 2.0 * masses.long_rod;
  p.rod_coupling = masses.long_rod / 3.0;
  p.end_effector_mass_gravity = masses.platform + 3.0 * masses.short_rod + 3.0 * masses.long_rod;
  p.arm_gravity_moment = (masses.short_rod + masses.long_rod) * r;
  p.disk_gravity_moment = masses.half_disk * disk_centroid(geometry, disk);
  return p;
}

DELTA_CLONED Eigen::Matrix3d mass_matrix(const DynamicModel& model, const ChainState& chain) {
  // M_ij = I_arm δ_ij + m_e J_i·J_j + k R (d_i'·J_j + d_j'·J_i), J_j the columns of J: symmetric,
  // six entries (the plant computes one at every stage of the integrator).
  const BaseParameters& p = model.parameters;
  const Eigen::Matrix3d& j = chain.jacobian;
  const Eigen::Matrix3d gram = j.transpose() * j;
  Eigen::Matrix3d mass = p.end_effector_mass * gram;
  mass.diagonal().array() += p.arm_inertia;
  if (p.rod_coupling != 0.0) {
    const Eigen::Matrix3d coupling = (p.rod_coupling * model.geometry.disk_radius) * (chain.arm_tangent * j);  // k W J
    mass += coupling + coupling.transpose();
  }
  return mass;
}

DELTA_CLONED Eigen::Vector3d gravity_torque(const DynamicModel& model, const ChainState& chain) {
  const BaseParameters& p = model.parameters;
  const double g = model.gravity;
  // Platform: m_e,grav g Jᵀ e_z (paper Eq. 5 with the sign of G = ∂V/∂θ).
  Eigen::Vector3d torque = p.end_effector_mass_gravity * g * chain.jacobian.row(2).transpose();
  for (int arm = 0; arm < 3; ++arm) {
    // Arm tip and half disk (paper Eqs. 10-11, corrected): ∂/∂θ_i of
    // g cos φ_i (g_arm cos θ_i + g_disk sin θ_i).
    const double c = model.geometry.cos_arm_angle[arm];
    torque[arm] += g * c *
                   (-p.arm_gravity_moment * chain.sin_theta[arm] +
                    p.disk_gravity_moment * chain.cos_theta[arm]);
  }
  return torque;
}

namespace {
// Jᵀ (m_e P̈ + k Σ_j B̈_j) + k W P̈ + G: the torque of the platform's and rods' motion and of
// gravity, given P̈ [m/s²] and Σ_j B̈_j [m/s²] (W: row i = R d_i'ᵀ).
DELTA_CLONED Eigen::Vector3d platform_torque(const DynamicModel& model, const ChainState& chain, const Eigen::Vector3d& acceleration,
                                const Eigen::Vector3d& tip_acceleration) {
  const BaseParameters& p = model.parameters;
  Eigen::Vector3d torque = gravity_torque(model, chain);
  if (p.rod_coupling != 0.0) {
    torque.noalias() += (p.rod_coupling * model.geometry.disk_radius) * (chain.arm_tangent * acceleration);
    torque.noalias() += chain.jacobian.transpose() * (p.end_effector_mass * acceleration + p.rod_coupling * tip_acceleration);
  } else {
    torque.noalias() += chain.jacobian.transpose() * (p.end_effector_mass * acceleration);
  }
  return torque;
}

// -R Σ_j d_j θ̇_j²: Σ_j B̈_j at θ̈ = 0.
Eigen::Vector3d tip_centripetal(const DynamicModel& model, const ChainState& chain) {
  return -model.geometry.disk_radius * (chain.arm_direction.transpose() * chain.dtheta.cwiseAbs2());
}
}  // namespace

DELTA_CLONED Eigen::Vector3d inverse_dynamics(const DynamicModel& model, const ChainState& chain,
                                 const Eigen::Vector3d& ddtheta) {
  // Lagrange's form without M: τ = I_arm θ̈ + Jᵀ (m_e P̈ + k Σ_j B̈_j) + k W P̈ + G, with
  // P̈ = J θ̈ + J̇ θ̇ and Σ_j B̈_j = R Σ_j (d_j' θ̈_j - d_j θ̇_j²).
  const BaseParameters& p = model.parameters;
  const Eigen::Vector3d acceleration = chain.jacobian * ddtheta + chain.jacobian_dot_dtheta;
  Eigen::Vector3d tips = Eigen::Vector3d::Zero();
  if (p.rod_coupling != 0.0) {
    tips = model.geometry.disk_radius * (chain.arm_tangent.transpose() * ddtheta) + tip_centripetal(model, chain);
  }
  return p.arm_inertia * ddtheta + platform_torque(model, chain, acceleration, tips);
}

Eigen::Vector3d bias_torque(const DynamicModel& model, const ChainState& chain) {
  const Eigen::Vector3d tips =
      model.parameters.rod_coupling != 0.0 ? tip_centripetal(model, chain) : Eigen::Vector3d::Zero();
  return platform_torque(model, chain, chain.jacobian_dot_dtheta, tips);
}

double kinetic_energy(const DynamicModel& model, const ChainState& chain) {
  const BaseParameters& p = model.parameters;
  const Eigen::Vector3d tip_speed_along =
      tip_tangents(model, chain) * chain.velocity;  // (R d_i'·Ṗ)_i
  return 0.5 * p.arm_inertia * chain.dtheta.squaredNorm() +
         0.5 * p.end_effector_mass * chain.velocity.squaredNorm() +
         p.rod_coupling * chain.dtheta.dot(tip_speed_along);
}

double potential_energy(const DynamicModel& model, const ChainState& chain) {
  const BaseParameters& p = model.parameters;
  double arms = 0.0;
  for (int arm = 0; arm < 3; ++arm) {
    arms += model.geometry.cos_arm_angle[arm] *
            (p.arm_gravity_moment * chain.cos_theta[arm] +
             p.disk_gravity_moment * chain.sin_theta[arm]);
  }
  return model.gravity * (p.end_effector_mass_gravity * chain.position.z() + arms);
}

}  // namespace delta
