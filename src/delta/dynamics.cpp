#include "delta/dynamics.hpp"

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

Eigen::Matrix3d mass_matrix(const DynamicModel& model, const ChainState& chain) {
  const BaseParameters& p = model.parameters;
  const Eigen::Matrix3d& jacobian = chain.jacobian;
  Eigen::Matrix3d mass = p.end_effector_mass * jacobian.transpose() * jacobian;
  mass.diagonal().array() += p.arm_inertia;
  if (p.rod_coupling != 0.0) {
    const Eigen::Matrix3d coupling = tip_tangents(model, chain) * jacobian;  // W J
    mass += p.rod_coupling * (coupling + coupling.transpose());
  }
  return mass;
}

Eigen::Vector3d gravity_torque(const DynamicModel& model, const ChainState& chain) {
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

Eigen::Vector3d bias_torque(const DynamicModel& model, const ChainState& chain) {
  const BaseParameters& p = model.parameters;
  const Eigen::Vector3d& jdot_dtheta = chain.jacobian_dot_dtheta;  // P̈ at θ̈ = 0
  Eigen::Vector3d bias = p.end_effector_mass * (chain.jacobian.transpose() * jdot_dtheta);
  if (p.rod_coupling != 0.0) {
    // Σ_j B̈_j at θ̈ = 0: -R Σ_j d_j θ̇_j².
    const Eigen::Vector3d tip_centripetal =
        -model.geometry.disk_radius *
        (chain.arm_direction.transpose() * chain.dtheta.cwiseAbs2());
    bias += p.rod_coupling * (tip_tangents(model, chain) * jdot_dtheta +
                              chain.jacobian.transpose() * tip_centripetal);
  }
  return bias + gravity_torque(model, chain);
}

Eigen::Vector3d inverse_dynamics(const DynamicModel& model, const ChainState& chain,
                                 const Eigen::Vector3d& ddtheta) {
  return mass_matrix(model, chain) * ddtheta + bias_torque(model, chain);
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
