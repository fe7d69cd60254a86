#pragma once
// Kinematics of the modified delta (docs/model.md §1): inverse and forward geometric models, the
// Jacobian J (Ṗ = J θ̇) and J̇. All positions in the world frame W [m], angles [rad].
// Singular or unreachable configurations throw KinematicError, never return NaN.
#include <array>

#include <Eigen/Core>

#include "delta/model/geometry.hpp"

namespace delta {

/// Below these measures a configuration counts as singular (KinematicError).
/// Parallel: |det Â|, Â = rows (C_i - B_i)ᵀ / L (unit rows; 1 = orthogonal rods, 0 = coplanar).
/// Serial: |(C_i - B_i)·d_i'| / L (cosine of the angle between rod i and the arm's tangent;
/// 0 = rod aligned with the arm, the edge of the workspace).
inline constexpr double kParallelSingularityTolerance = 1e-3;
inline constexpr double kSerialSingularityTolerance = 1e-3;

/// Unit vectors of arm i at angle θ_i: d_i = cos θ u_i + sin θ e_x and d_i' = ∂d_i/∂θ_i.
Eigen::Vector3d arm_direction(const Geometry& geometry, int arm, double theta);
Eigen::Vector3d arm_tangent(const Geometry& geometry, int arm, double theta);

/// Arm tip B_i = r_b u_i + R d_i(θ_i) [m], W.
Eigen::Vector3d arm_tip(const Geometry& geometry, int arm, double theta);

/// Everything the dynamics needs at one state (θ, θ̇), computed once.
struct ChainState {
  Eigen::Vector3d theta = Eigen::Vector3d::Zero();   // [rad]
  Eigen::Vector3d dtheta = Eigen::Vector3d::Zero();  // [rad/s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // P [m], W
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // Ṗ = J θ̇ [m/s], W
  Eigen::Matrix3d jacobian = Eigen::Matrix3d::Zero();  // J [m/rad]
  Eigen::Vector3d jacobian_dot_dtheta = Eigen::Vector3d::Zero();  // J̇ θ̇ [m/s²], W
  Eigen::Matrix3d rod_rows = Eigen::Matrix3d::Zero();  // A: row i = (C_i - B_i)ᵀ [m]
  Eigen::Matrix3d rod_rows_inverse = Eigen::Matrix3d::Zero();  // A⁻¹ [1/m]
  Eigen::Vector3d rod_moment = Eigen::Vector3d::Zero();  // diagonal of B: R (C_i - B_i)·d_i' [m²]
  Eigen::Matrix3d arm_direction = Eigen::Matrix3d::Zero();  // row i: d_iᵀ
  Eigen::Matrix3d arm_tangent = Eigen::Matrix3d::Zero();    // row i: d_i'ᵀ
  Eigen::Vector3d cos_theta = Eigen::Vector3d::Ones();      // cos θ_i
  Eigen::Vector3d sin_theta = Eigen::Vector3d::Zero();      // sin θ_i
  double parallel_measure = 0;  // |det Â|, see kParallelSingularityTolerance
  double serial_measure = 0;    // min_i |(C_i - B_i)·d_i'| / L
};

/// cos θ_i and sin θ_i from those at a nearby θ_ref by the angle-addition formulas (cheaper than
/// libm and as accurate, to 1e-16, for |θ_i - θ_ref,i| <= 0.05 rad; libm further away). The outputs
/// may be the references.
void trig_near(const Eigen::Vector3d& theta, const Eigen::Vector3d& reference, const Eigen::Vector3d& cos_reference,
               const Eigen::Vector3d& sin_reference, Eigen::Vector3d& cos_theta, Eigen::Vector3d& sin_theta);

/// atan2(y, x) [rad] within 2 ulp of libm's (tests: kinematics_test), about four times faster; the
/// inverse kinematics of every control tick calls it three times.
double quick_atan2(double y, double x);

/// Position-level quantities at θ (P, J, A, B); velocity terms zero. Throws KinematicError
/// when the rods cannot close (out of workspace) or the pose is singular.
ChainState evaluate_chain(const Geometry& geometry, const Eigen::Vector3d& theta);

/// The same, with cos θ_i and sin θ_i already known (the integrator's stages get them from
/// the period's start by the angle-addition formulas, which is cheaper than libm).
ChainState evaluate_chain(const Geometry& geometry, const Eigen::Vector3d& theta,
                          const Eigen::Vector3d& cos_theta, const Eigen::Vector3d& sin_theta);
/// The same when P is known to be FK(θ) (θ came from inverse kinematics of it): no sphere
/// intersection. `position` may be null (then it is computed).
ChainState evaluate_chain(const Geometry& geometry, const Eigen::Vector3d& theta, const Eigen::Vector3d& cos_theta,
                          const Eigen::Vector3d& sin_theta, const Eigen::Vector3d* position);

/// θ̇ = J⁻¹ Ṗ and θ̈ = J⁻¹ (P̈ - J̇ θ̇) [rad/s, rad/s²] at P = FK(θ) (θ, cos θ and sin θ as
/// solve_inverse_kinematics gives them), without forming J: cheaper than evaluate_chain,
/// set_chain_velocity and joint_velocity. Throws KinematicError at a singular pose as they do.
void joint_rates(const Geometry& geometry, const Eigen::Vector3d& theta, const Eigen::Vector3d& cos_theta,
                 const Eigen::Vector3d& sin_theta, const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                 const Eigen::Vector3d& acceleration, Eigen::Vector3d& dtheta, Eigen::Vector3d& ddtheta);

/// Adds the velocity-level terms (θ̇, Ṗ, J̇ θ̇) to a state from evaluate_chain(geometry, θ).
void set_chain_velocity(const Geometry& geometry, const Eigen::Vector3d& dtheta, ChainState& chain);

/// evaluate_chain followed by set_chain_velocity.
ChainState evaluate_chain(const Geometry& geometry, const Eigen::Vector3d& theta,
                          const Eigen::Vector3d& dtheta);

/// Inverse geometric model P → θ, closed form per arm, the branch continuous with θ = 0 at the
/// home pose; θ_i in (-π, π]. Throws KinematicError when P is out of reach.
Eigen::Vector3d inverse_kinematics(const Geometry& geometry, const Eigen::Vector3d& position);
/// The same without throwing (nor allocating): fills θ and returns -1, or returns the index of
/// the first arm that cannot reach P (θ then partly filled). With `cos_theta` and `sin_theta`
/// also cos θ_i and sin θ_i, from the solution's own terms (no trigonometric call).
int solve_inverse_kinematics(const Geometry& geometry, const Eigen::Vector3d& position, Eigen::Vector3d& theta,
                             Eigen::Vector3d* cos_theta = nullptr, Eigen::Vector3d* sin_theta = nullptr);

/// Forward geometric model θ → P: intersection of the three spheres |P - (B_i - r_p u_i)| = L,
/// the assembly mode of the home pose (P on the +x side of the sphere centres' plane).
/// Throws KinematicError when the rods cannot close.
Eigen::Vector3d forward_kinematics(const Geometry& geometry, const Eigen::Vector3d& theta);

/// J(θ) = A⁻¹ B, Ṗ = J θ̇. Throws KinematicError at a singularity.
Eigen::Matrix3d jacobian(const Geometry& geometry, const Eigen::Vector3d& theta);

/// J̇(θ, θ̇) = A⁻¹ (Ḃ - Ȧ J) [m/(rad·s)].
Eigen::Matrix3d jacobian_derivative(const Geometry& geometry, const Eigen::Vector3d& theta,
                                    const Eigen::Vector3d& dtheta);

/// θ̇ = J⁻¹ Ṗ = B⁻¹ A Ṗ for a chain from evaluate_chain (cheap: B is diagonal).
Eigen::Vector3d joint_velocity(const ChainState& chain, const Eigen::Vector3d& cartesian_velocity);

}  // namespace delta
