#pragma once
// The simulated plant: a dynamic model (rigid or lumped) plus actuation and losses (docs/model.md §2b),
// integrated with Boost.Odeint between control ticks.
#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "delta/model/actuator.hpp"
#include "delta/model/dynamics.hpp"
#include "delta/sim/plant_kernel.hpp"
#include "delta/sim/trajectory.hpp"

namespace delta {

enum class IntegratorMethod {
  rk4,     // classic Runge-Kutta 4, `substeps` fixed steps per control period (default)
  dopri5,  // adaptive Dormand-Prince 5(4) with error control: for stiff friction or springs
  rkf78,   // adaptive Runge-Kutta-Fehlberg 7(8), for tight reference runs
};

struct IntegratorSettings {
  IntegratorMethod method = IntegratorMethod::rk4;
  double absolute_tolerance = 1e-9;  // on θ [rad] and θ̇ [rad/s]
  double relative_tolerance = 1e-9;
  int substeps = 1;  // rk4 only
};

/// The MuJoCo plant's solver settings (config plant.mujoco; docs/mujoco.md).
struct MujocoSettings {
  double timestep_s = 2e-4;            // MuJoCo's step [s]; a whole number of them per control period
  double solref_timeconst_s = 4e-4;    // loop-closure constraints: time constant [s] (2 steps: MuJoCo's
  double solref_dampratio = 1.0;       // stability floor) and damping ratio of their stabilisation
  std::array<double, 5> solimp{0.9999, 0.9999, 0.001, 0.5, 2.0};  // impedance (d0, dwidth, width, mid, power)
  std::string integrator = "RK4";     // "RK4" or "Euler" (MuJoCo's semi-implicit Euler)
};

/// A compliant transmission between each motor and its arm (config plant.transmission;
/// sim/transmission.hpp has the equations). Per joint.
struct Transmission {
  Eigen::Vector3d stiffness = Eigen::Vector3d::Zero();  // k [N·m/rad], torsional, at the joint
  Eigen::Vector3d damping = Eigen::Vector3d::Zero();    // c [N·m·s/rad], at the joint
  /// The capstan's grip (Euler–Eytelwein): the largest torque the cable transmits without
  /// slipping on the pinion or going slack, 2 R T₀ tanh(μ π wraps) [N·m] with R the sector's
  /// radius (geometry.disk_radius) and T₀ the pretension; infinite when no pretension is given.
  double grip_torque_Nm = std::numeric_limits<double>::infinity();
  /// Where the stiffness came from, as messages name it.
  std::string stiffness_key = "plant.transmission.stiffness";
};

enum class EncoderSide {
  joint,  // the encoder reads the arm's angle θ
  motor,  // it reads the motor's, θ_m = n φ: the arm's angle as the controller sees it is φ
};

/// What the MuJoCo model is built from: the components, not the lumped base parameters.
struct MujocoMechanism {
  Geometry geometry;
  double gravity = 9.81;  // g [m/s²]
  MassProperties masses;
  DiskOverrides disk;
  ActuatorParameters actuator;
  MujocoSettings settings;
  /// The cable (no grip: MuJoCo's cable does not slip): the rotors become bodies on hinges, each
  /// joined to its arm by a fixed tendon with the cable's stiffness and damping.
  std::optional<Transmission> transmission;
};

/// A hand holding the handle (docs/haptics.md "The hand"): a mass m_h moving with the handle, and a
/// spring k_h and damper b_h from the handle to where the person means the hand to be, X_h(t).
/// It pushes on the handle with F_h = k_h (X_h - P) + b_h (Ẋ_h - Ṗ) and adds m_h to the
/// handle's inertia (not to its weight: the arm carries the hand's own weight).
struct Hand {
  double mass_kg = 0.1;
  double stiffness_N_per_m = 200.0;
  double damping_Ns_per_m = 2.0;
  std::shared_ptr<const Trajectory> reference;  // X_h(t): the scenario's trajectory
};

/// The force the hand applies to the handle [N], W, at the chain's state and time t [s].
Eigen::Vector3d hand_force(const Hand& hand, const Geometry& geometry, const ChainState& chain, double t);

struct Plant {
  DynamicModel model;  // the rigid-body model (for a MuJoCo plant: its geometry, and a reference)
  ActuatorParameters actuator;
  std::optional<Transmission> transmission;  // unset: the motors drive the joints rigidly
  IntegratorSettings integrator;
  std::optional<MujocoMechanism> mujoco;  // set: MuJoCo integrates the plant, not Odeint
  std::optional<Hand> hand;               // set: a hand holds the handle (native plant only)
};

/// Torque the joint limit lets through: each component clamped to ±τ_max [N·m].
Eigen::Vector3d saturate_torque(const ActuatorParameters& actuator, const Eigen::Vector3d& torque);

/// Friction torque opposing motion: b θ̇ + f_c tanh(θ̇/ω_s) [N·m].
Eigen::Vector3d friction_torque(const ActuatorParameters& actuator, const Eigen::Vector3d& dtheta);

/// θ̈ [rad/s²] of the plant at the chain's state and time t [s] under the applied joint torque [N·m]:
/// (M + diag(n² J_m)) θ̈ = τ - friction - C θ̇ - G, and with a hand
/// (M + ... + m_h JᵀJ) θ̈ = ... + Jᵀ (F_h - m_h J̇ θ̇).
Eigen::Vector3d forward_dynamics(const Plant& plant, const ChainState& chain,
                                 const Eigen::Vector3d& applied_torque, double t);

/// ODE state: (θ1, θ2, θ3, θ̇1, θ̇2, θ̇3). A std::array keeps Odeint allocation-free.
using PlantState = std::array<double, 6>;

/// What the caller already computed at a period's start (each optional; saves work, changes no
/// result): θ̈ at the state under the torque to be held, and the chain at the state.
struct PeriodStart {
  const Eigen::Vector3d* acceleration = nullptr;
  const ChainState* chain = nullptr;  // its θ must be the state's
};

/// Advances the plant over control periods with the torque held constant (zero-order hold).
/// Keeps the adaptive step size from one period to the next. Throws KinematicError if a
/// stage reaches a singular or unreachable pose, RunError if the step size collapses.
class PlantIntegrator {
 public:
  explicit PlantIntegrator(const Plant& plant);
  /// From time `start_s` to `start_s + period_s` [s]. `known.acceleration` saves one right-hand
  /// side evaluation per period, `known.chain` the trigonometry of the start.
  void advance(PlantState& state, const Eigen::Vector3d& applied_torque, double start_s, double period_s,
               const PeriodStart& known = {});
  long right_hand_side_evaluations() const { return evaluations_; }

 private:
  const Plant& plant_;
  PlantKernel kernel_;  // the right-hand side's fast path
  double step_s_ = 0;  // last accepted adaptive step [s], 0 before the first
  long evaluations_ = 0;
};

/// The plant's time stepping as simulate() sees it: the model above integrated with Odeint, or
/// MuJoCo (mujoco/mujoco_plant.hpp; loop/plant_stepper.hpp chooses). advance() takes the state from the last call (or the initial one).
class PlantStepper {
 public:
  virtual ~PlantStepper() = default;
  /// θ̈ [rad/s²] at `chain` (the current state, at time t [s]) under the applied joint torque [N·m].
  virtual Eigen::Vector3d acceleration(const ChainState& chain, const Eigen::Vector3d& applied_torque, double t) = 0;
  /// One control period from `start_s` with the torque held; `known` as for PlantIntegrator.
  virtual void advance(PlantState& state, const Eigen::Vector3d& applied_torque, double start_s, double period_s,
                       const PeriodStart& known) = 0;
  virtual long right_hand_side_evaluations() const = 0;
  /// The largest loop-closure error so far [m] (a constraint-based plant); 0 for the native one.
  virtual double constraint_violation_m() const { return 0; }
  /// With a compliant transmission: φ = θ_m / n and φ̇ [rad, rad/s], and the largest twist |φ − θ|
  /// so far [rad]; without one, false and θ.
  virtual bool motor_state(Eigen::Vector3d& /*angle*/, Eigen::Vector3d& /*rate*/) const { return false; }
  virtual double max_twist_rad() const { return 0; }
};

/// The native plant: forward_dynamics integrated by PlantIntegrator.
class OdeintStepper final : public PlantStepper {
 public:
  explicit OdeintStepper(const Plant& plant);
  Eigen::Vector3d acceleration(const ChainState& chain, const Eigen::Vector3d& applied_torque, double t) override;
  void advance(PlantState& state, const Eigen::Vector3d& applied_torque, double start_s, double period_s,
               const PeriodStart& known) override;
  long right_hand_side_evaluations() const override { return integrator_.right_hand_side_evaluations(); }

 private:
  const Plant& plant_;
  PlantIntegrator integrator_;
};

}  // namespace delta
