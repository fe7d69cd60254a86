#pragma once
// The mechanism as a MuJoCo model (MJCF text), generated from a config: an independent virtual
// prototype, the role ADAMS played in the paper. Needs no MuJoCo to generate (export-mjcf); the
// mujoco plant (mujoco_plant.hpp) loads it. docs/mujoco.md explains the bodies, the
// loop closures and the solver settings.
//
// Bodies (all frames aligned with W at the home pose θ = 0, which is MuJoCo's qpos0):
// - disk_i: hinge theta_i at A_i about a_i; mass m_d + m_sp (the half ring and the top short rod
//   at B_i), inertia about the hinge I_d + m_sp R² (plus the reflected rotor inertia as the
//   joint's armature, viscous friction as its damping);
// - rod_i, child of disk_i: ball joint at B_i; both long rods of parallelogram i as one slender
//   body from B_i to C_i, mass 2 m_lp, inertia 2 m_lp L²/12 across (a rod's exact energy
//   m/6 (|Ḃ|² + Ḃ·Ṗ + |Ṗ|²)), a negligible one along its axis;
// - platform: three slide joints (it only translates, as the parallelograms make it), mass
//   m_m + 3 m_sp (the bottom short rods move with it);
// - each loop closed by a `connect` equality: rod_i's far end stays at C_i = P + r_p u_i.
#include <string>

#include <Eigen/Core>

#include "delta/model/dynamics.hpp"
#include "delta/sim/plant.hpp"

namespace delta {

/// A consistent configuration of every MuJoCo joint for the joint state (θ, θ̇): hinges, the
/// rods' ball quaternions (w, x, y, z) and angular velocities (rod frame), the platform's slides
/// relative to the home pose. Throws KinematicError outside the workspace.
/// In MuJoCo's order (the bodies' order in the MJCF): per arm θ_i then rod i's quaternion (qpos)
/// or angular velocity (qvel), then the platform's x, y, z.
struct MujocoPose {
  Eigen::Matrix<double, 18, 1> qpos;
  Eigen::Matrix<double, 15, 1> qvel;
};
MujocoPose mujoco_pose(const Geometry& geometry, const Eigen::Vector3d& theta, const Eigen::Vector3d& dtheta);

/// The MJCF document. `initial` (θ, θ̇) becomes the keyframe "initial". `title` names the model.
/// Throws InputError when the masses cannot make a physical body (a zero mass, or a disk
/// inertia below m_d r_c², which no body of that mass and centroid can have).
std::string make_mjcf(const MujocoMechanism& mechanism, const Eigen::Vector3d& initial_theta,
                      const Eigen::Vector3d& initial_dtheta, const std::string& title);

}  // namespace delta
