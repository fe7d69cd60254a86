#pragma once
// The plant's right-hand side θ̈(θ, θ̇, τ) in one pass over scalars, for the integrator's stages.
//
// It computes what evaluate_chain, set_chain_velocity and forward_dynamics compute (kinematics.hpp,
// plant.hpp), written out by component with every intermediate in a register instead of a
// ChainState: about a third of their cost, which is most of a control tick's. Those functions
// stay the reference: the tests hold this kernel to them at random states, and wherever the pass
// meets something it does not do itself (a singular pose, rods that cannot close, a mass matrix
// that is not positive definite) it returns false and the caller asks the reference, which
// throws the error that names the place. A plant with a hand always takes the reference path.
#include <Eigen/Core>

namespace delta {

struct Plant;

class PlantKernel {
 public:
  /// The constants of `plant` (geometry, base parameters, actuator), copied.
  explicit PlantKernel(const Plant& plant);

  /// True when the plant has no hand, so acceleration() applies.
  bool applies() const { return applies_; }

  /// θ̈ [rad/s²] at (θ, θ̇) with cos θ_i, sin θ_i given, under the applied torque [N·m]. False
  /// (θ̈ unset) where the reference path must decide, see above.
  bool acceleration(const Eigen::Vector3d& dtheta, const Eigen::Vector3d& cos_theta, const Eigen::Vector3d& sin_theta,
                    const Eigen::Vector3d& applied_torque, Eigen::Vector3d& ddtheta) const;

 private:
  bool applies_ = false;
  double uy_[3], uz_[3];   // u_i = (0, u_y, u_z)
  double r_ = 0, l_ = 0;   // R, L [m]
  double offset_ = 0;      // r_b - r_p [m]
  double parallel_limit_ = 0, serial_limit_ = 0;  // the singularity tolerances times L³ [m³], L [m]
  double arm_inertia_[3];  // I_arm + n² J_m [kg·m²]
  double mass_ = 0;        // m_e [kg]
  double coupling_ = 0;    // k R [kg·m]
  double coupling_mass_ = 0;  // k [kg]
  double weight_ = 0;      // m_e,grav g [N]
  double arm_weight_[3], disk_weight_[3];  // g cos φ_i g_arm, g cos φ_i g_disk [N·m]
  double viscous_[3], coulomb_[3];  // b [N·m·s/rad], f_c [N·m]
  double coulomb_velocity_ = 1;     // ω_s [rad/s]
};

}  // namespace delta
