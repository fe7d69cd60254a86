#pragma once
// A compliant cable transmission between each motor and its arm (docs/model.md §2d): the motor's
// rotor, reflected to the joint, is a second body on each joint axis, joined to the arm by the
// cable's torsional stiffness k and damping c. With φ = θ_m / n the motor angle on the joint side
// [rad] and J_r = n² J_m the reflected rotor inertia [kg·m²] (plant.actuator.rotor_inertia):
//   M(θ) θ̈ + C θ̇ + G = τ_c,        J_r φ̈ = τ − τ_c − friction(φ̇),
//   τ_c = k (φ − θ) + c (φ̇ − θ̇)   (the torque the cable transmits to the joint [N·m]),
// τ the commanded joint torque (n times the motor's). Friction is the motor's, reflected; as k
// grows, φ → θ and the plant becomes today's (M + J_r) θ̈ = τ − friction − C θ̇ − G.
// Slip: the spring's rest offset s (the cable's creep over the pinion) is a state; τ_c =
// k (φ − θ − s) + c (φ̇ − θ̇), held within ±grip_torque_Nm, and where the spring would exceed
// the grip after a substep, s takes up the excess (the cable slips). Not modelled: the MuJoCo
// plant's cable (config refuses plant.transmission with plant.model mujoco).
#include <array>
#include <limits>

#include <string>

#include <Eigen/Core>

#include "delta/sim/plant.hpp"

namespace delta {

/// The transmission's linear modes at a chain state (θ̇ ignored): the 6-DOF system (θ, φ)
/// linearised, gravity's and the velocity terms' stiffness left out. Three frequencies [Hz], in
/// increasing order: the transmission's modes (the three others are the free mechanism's, 0).
Eigen::Vector3d transmission_frequencies_hz(const Plant& plant, const ChainState& chain);

/// Most RK4 substeps a control period the cable may need: a 318 kHz mode at a 1 ms period, far
/// above any real cable (the paper's capstan is near 700 Hz: 22 substeps). Past it a run would take
/// hours for seconds simulated: the stiffness is a slip (a unit, an exponent), refused before the run.
inline constexpr double kMaxCableSubsteps = 1e4;

/// The substeps the cable needs a control period at `chain`: its fastest mode's (ω_max h <= 0.2)
/// or its damping's fastest decay's (λ h <= 1), whichever is more, rounded up and unbounded (for
/// messages and cost estimates).
double transmission_substeps_needed(const Plant& plant, const ChainState& chain, double period_s);

/// What sets transmission_substeps_needed, for a message: "KEY: the cable's fastest mode, 3.442e+04
/// Hz," or "plant.transmission.damping: the cable's damping, a decay at 2e+05 1/s,".
std::string transmission_substeps_reason(const Plant& plant, const ChainState& chain, double period_s);

/// RK4 substeps per control period for the transmission: ω_max h <= 0.2 with ω_max the
/// fastest mode at `chain` (RK4's phase error is then below 2e-5 rad a step), and at least
/// plant.integrator.substeps, and enough for the damping's decay. InputError past kMaxCableSubsteps,
/// naming the stiffness's key (or the damping's), the mode's frequency (or decay rate) and the
/// substeps it would need.
int transmission_substeps(const Plant& plant, const ChainState& chain, double period_s);

/// The plant with its transmission, stepped by fixed-step RK4 (transmission_substeps).
class CableStepper final : public PlantStepper {
 public:
  /// The motor starts where the joint is (no twist), at the joint's rate.
  CableStepper(const Plant& plant, const PlantState& initial, double period_s);
  Eigen::Vector3d acceleration(const ChainState& chain, const Eigen::Vector3d& applied_torque, double t) override;
  void advance(PlantState& state, const Eigen::Vector3d& applied_torque, double start_s, double period_s,
               const PeriodStart& known) override;
  long right_hand_side_evaluations() const override { return evaluations_; }

  /// φ = θ_m / n [rad] and its rate [rad/s].
  Eigen::Vector3d motor_angle() const { return {x_[6], x_[7], x_[8]}; }
  Eigen::Vector3d motor_rate() const { return {x_[9], x_[10], x_[11]}; }
  /// Sets the motor's state (a test's initial twist).
  void set_motor(const Eigen::Vector3d& angle, const Eigen::Vector3d& rate);
  /// The torque the cable transmits at the current state [N·m].
  Eigen::Vector3d cable_torque() const;
  int substeps() const { return substeps_; }
  double max_twist_rad() const override { return max_twist_rad_; }  // largest |φ_i − θ_i| at a substep's end
  bool motor_state(Eigen::Vector3d& angle, Eigen::Vector3d& rate) const override {
    angle = motor_angle();
    rate = motor_rate();
    return true;
  }
  /// Slip so far: the time any joint's cable slipped [s] (whole substeps), the first substep's
  /// end at which one did [s] (NaN: never), and the largest |s_i| [rad, at the joint].
  double slip_time_s() const { return slip_time_s_; }
  double first_slip_s() const { return first_slip_s_; }
  double max_slip_rad() const { return max_slip_rad_; }

 private:
  using State = std::array<double, 12>;  // θ, θ̇, φ, φ̇
  void derivative(const State& x, const Eigen::Vector3d& torque, double t, State& dx);
  Plant joint_;  // the mechanism alone: no rotor inertia, no friction (they are the motor's)
  ActuatorParameters motor_;
  Transmission transmission_;
  State x_{};
  int substeps_ = 1;
  long evaluations_ = 0;
  double max_twist_rad_ = 0;
  Eigen::Vector3d slip_ = Eigen::Vector3d::Zero();  // s [rad]
  double slip_time_s_ = 0, first_slip_s_ = std::numeric_limits<double>::quiet_NaN(), max_slip_rad_ = 0;
};

}  // namespace delta
