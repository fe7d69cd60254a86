#pragma once
// Joint-space controllers (docs/model.md §3), sampled at a fixed period with zero-order hold.
// Hatted terms (M̂, Ĉ, Ĝ) come from the controller's own model, which may differ from the plant.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "delta/model/actuator.hpp"
#include "delta/model/dynamics.hpp"
#include "delta/sim/trajectory.hpp"

namespace delta {

enum class ControllerType {
  computed_torque,  // τ = M̂(θ)(θ̈_d + K_p e + K_d ė) + Ĉ θ̇ + Ĝ(θ)   (paper Eq. 22)
  pd,               // τ = K_p e + K_d ė
  pd_gravity,       // τ = K_p e + K_d ė + Ĝ(θ)
  feedforward,      // τ = M̂(θ_d) θ̈_d + Ĉ(θ_d, θ̇_d) θ̇_d + Ĝ(θ_d) + K_p e + K_d ė   (Codourey)
  none,             // τ = 0
  open_loop,        // τ replayed from a table (t, tau1..3), zero-order hold
  virtual_wall,     // τ = Jᵀ n f_wall + Ĝ(θ): a wall rendered at the handle (docs/haptics.md)
  impedance,        // τ = Jᵀ F_env(P, Ṗ) + compensation: an environment rendered at the handle (docs/haptics.md)
};

/// Parses "computed_torque", "pd", ...; returns false for an unknown name.
bool parse_controller_type(const std::string& name, ControllerType& type);
const char* controller_type_name(ControllerType type);

/// Joint torques against time, held from each row to the next.
struct TorqueTable {
  std::vector<double> times_s;             // strictly increasing
  std::vector<Eigen::Vector3d> torques_Nm;  // τ at times_s[k]
  std::string source;                       // file name, for messages
  /// The row in force at t (the last with time <= t); t must not precede the first row.
  const Eigen::Vector3d& at(double t) const;
};

/// A virtual wall: the half-space behind the plane through `point` [m, W] with unit `normal`
/// pointing out of the wall, into free space. Inside, at depth d = (point - P)·n > 0, it pushes the
/// handle along n with f = max(0, K d - B Ṗ·n) [N]: a spring and a damper that push, never pull.
struct VirtualWall {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = -Eigen::Vector3d::UnitX();
  double stiffness_N_per_m = 1000.0;  // K
  double damping_Ns_per_m = 0.0;      // B
};

struct WallContact {
  double penetration_m = 0;  // d = (point - P)·n: > 0 inside the wall, < 0 the distance to it
  double force_N = 0;        // f >= 0, along the normal
};

/// The wall at the handle's position P [m] and velocity Ṗ [m/s] (W).
WallContact wall_contact(const VirtualWall& wall, const Eigen::Vector3d& position, const Eigen::Vector3d& velocity);

/// A spring and damper from the handle to a point, per world axis: F = K (point − P) − B Ṗ [N].
struct VirtualSpring {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();      // [m], W
  Eigen::Vector3d stiffness = Eigen::Vector3d::Zero();  // K [N/m]
  Eigen::Vector3d damping = Eigen::Vector3d::Zero();    // B [N·s/m]
};

/// What the impedance controller renders at the handle: free space (neither), a spring to a
/// point, walls, or a spring and walls together (their forces add).
struct Environment {
  bool has_spring = false;
  VirtualSpring spring;
  std::vector<VirtualWall> walls;
};

/// The environment's force on the handle at P [m], Ṗ [m/s] (W) [N].
Eigen::Vector3d environment_force(const Environment& environment, const Eigen::Vector3d& position,
                                  const Eigen::Vector3d& velocity);

/// What of the device's own dynamics the impedance controller cancels: gravity from
/// controller.model, and the joints' friction with `friction` (viscous and smoothed Coulomb, the
/// plant's own law, sim/plant.hpp friction_torque) at the sensed rates.
struct Compensation {
  bool gravity = true;
  bool friction = false;
  /// The device's own inertia, M̂(θ) θ̈̂ + Ĉ(θ, θ̇) θ̇, with θ̈̂ the backward difference of the
  /// sensed rates through a first-order low-pass of `acceleration_cutoff_hz` (ControllerState).
  bool inertia = false;
  double acceleration_cutoff_hz = 100.0;
  /// Force feedback K_f >= 0: τ += Jᵀ K_f (F_env + F_s), with F_s the handle's force sensor
  /// (ControllerState::handle_force). The device's remaining dynamics are felt divided by 1 + K_f.
  double force_feedback = 0;
  ActuatorParameters friction_model;  // its viscous_friction, coulomb_friction, coulomb_velocity
  /// The model gravity is compensated from when it is not controller.model: an identify
  /// report's identified base parameters (compensation.model).
  std::optional<DynamicModel> model;
};

/// Time-domain passivity (Hannaford and Ryu; docs/haptics.md "Time-domain passivity") on the
/// force the controller renders (the wall, or the impedance controller's environment). The
/// observer sums the energy that went into the rendered environment through the held torque,
///   E(n) = −Σ_{k=1..n} τ_r(k−1) · (θ(k) − θ(k−1))   [J]  (sensed θ; ≥ 0: it took more than it gave),
/// exact for a zero-order hold. The controller (`control`) adds a damping −α Ṗ to the rendered
/// force when the power it would give the handle over the next period, F·Ṗ T, is more than E:
/// α = (F·Ṗ T − E) / (|Ṗ|² T), at most m_v / T (m_v the handle's apparent mass along Ṗ from
/// controller.model: more would stop and reverse it within one period) and at most `max_damping`.
struct Passivity {
  bool control = true;  // false: observe only
  double max_damping_Ns_per_m = std::numeric_limits<double>::infinity();
};

struct ControllerSettings {
  ControllerType type = ControllerType::computed_torque;
  /// Gains, diagonal. computed_torque: K_p [1/s²], K_d [1/s] (paper: 1900, 10). The other
  /// feedback laws act on torque directly: K_p [N·m/rad], K_d [N·m·s/rad].
  Eigen::Vector3d kp = Eigen::Vector3d::Constant(1900.0);
  Eigen::Vector3d kd = Eigen::Vector3d::Constant(10.0);
  double period_s = 1e-3;  // control period, zero-order hold
  DynamicModel model;      // the controller's model (M̂, Ĉ, Ĝ)
  TorqueTable open_loop;   // open_loop only
  VirtualWall wall;        // virtual_wall only
  Environment environment;    // impedance only
  Compensation compensation;  // impedance only
  std::optional<Passivity> passivity;  // virtual_wall and impedance
};

/// What a controller carries from tick to tick: the impedance controller's acceleration
/// estimate. A run starts with a default one.
struct ControllerState {
  bool started = false;
  Eigen::Vector3d previous_rate = Eigen::Vector3d::Zero();  // the last tick's sensed θ̇ [rad/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();   // θ̈̂ [rad/s²], filtered
  /// What the handle's force sensor reads this tick, the hand's push on the handle [N], W: set by
  /// the loop before the controller is called (0 without a sensor).
  Eigen::Vector3d handle_force = Eigen::Vector3d::Zero();
  /// The passivity observer (Passivity): its energy E [J], the damping α it added this tick
  /// [N·s/m], and what it needs of the last tick.
  double observed_energy = 0;
  double passivity_damping = 0;
  Eigen::Vector3d previous_theta = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_rendered_torque = Eigen::Vector3d::Zero();  // τ_r held over the last period [N·m]
};

/// Torque command [N·m] at time t from the measured state (a chain at θ, θ̇ as sensed) and the
/// desired motion, called once a control tick, in order. Allocation-free.
Eigen::Vector3d control_torque(const ControllerSettings& controller, double t, const ChainState& measured,
                               const DesiredMotion& desired, ControllerState& state);

}  // namespace delta
