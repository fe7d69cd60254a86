#pragma once
// The lumped model's regressor (docs/model.md §5): τ = Y(θ, θ̇, θ̈) π, linear in the base parameters
//   π = (m_e, m_e_grav, I_arm, g_arm, g_disk, b_1, b_2, b_3, f_c,1, f_c,2, f_c,3),
// built from the same kinematics and the same common form as dynamics.hpp (with k = 0):
//   τ = I_arm θ̈ + m_e Jᵀ P̈ + m_e_grav g Jᵀ e_z + g cos φ_i (−g_arm sin θ_i + g_disk cos θ_i)
//       + b_i θ̇_i + f_c,i tanh(θ̇_i / ω_s),           P̈ = J θ̈ + J̇ θ̇.
// Reflected rotor inertia, equal on the three joints, is part of I_arm.
#include <array>
#include <string_view>

#include <Eigen/Core>

#include "delta/model/dynamics.hpp"
#include "delta/model/actuator.hpp"

namespace delta {

inline constexpr int kMassParameterCount = 5;      // m_e .. g_disk
inline constexpr int kFrictionParameterCount = 6;  // b_1..3, f_c,1..3
inline constexpr int kParameterCount = kMassParameterCount + kFrictionParameterCount;

/// Name (as in the report), unit and meaning of each entry of π, in order.
struct ParameterInfo {
  std::string_view name;
  std::string_view unit;
  std::string_view meaning;
};
const std::array<ParameterInfo, kParameterCount>& parameter_info();

using ParameterVector = Eigen::Matrix<double, kParameterCount, 1>;
/// Three rows of Y, one per joint [N·m per unit of each parameter].
using RegressorRows = Eigen::Matrix<double, 3, kParameterCount>;

/// π of a lumped model (k must be 0) and the actuator's friction.
ParameterVector parameter_vector(const BaseParameters& parameters, const ActuatorParameters& actuator);

/// Y at a chain state (θ, θ̇ set) and θ̈ [rad/s²]; gravity g [m/s²], Coulomb smoothing
/// velocity ω_s [rad/s].
RegressorRows regressor(const Geometry& geometry, double gravity, const ChainState& chain,
                        const Eigen::Vector3d& ddtheta, double coulomb_velocity);

/// ∂τ/∂k of the rigid model's rod coupling term (dynamics.hpp): W P̈ + Jᵀ Σ_j B̈_j [N·m/kg].
/// Not a fitted parameter (k = 0 in the lumped model); it lets the rigid-body model be
/// compared on the same data.
Eigen::Vector3d rod_coupling_column(const Geometry& geometry, const ChainState& chain,
                                    const Eigen::Vector3d& ddtheta);

}  // namespace delta
