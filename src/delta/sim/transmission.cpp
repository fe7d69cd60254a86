// A compliant cable transmission (transmission.hpp, docs/model.md §2d).
#include "delta/sim/transmission.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Eigenvalues>

#include "delta/errors.hpp"
#include "delta/number_text.hpp"
#include "delta/model/kinematics.hpp"

namespace delta {

namespace {

// ω_max h at most this (RK4 on an oscillator: phase error about (ωh)⁴/120 a step).
constexpr double kStepPerRadian = 0.2;

}  // namespace

namespace {

// The generalized eigenvalues of (C, M), ascending: M the 6×6 mass matrix of the arms (with the
// hand's m_h Jᵀ J) and the rotors, C = [c, −c; −c, c] the cable's coupling by `per_joint` (its
// stiffness: ω² [1/s²]; its damping: decay rates [1/s]).
Eigen::Matrix<double, 6, 1> coupling_eigenvalues(const Plant& plant, const ChainState& chain, const Eigen::Vector3d& per_joint) {
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  Matrix6 mass = Matrix6::Zero(), coupling = Matrix6::Zero();
  Eigen::Matrix3d joint = mass_matrix(plant.model, chain);
  if (plant.hand) joint += plant.hand->mass_kg * chain.jacobian.transpose() * chain.jacobian;
  mass.topLeftCorner<3, 3>() = joint;
  mass.bottomRightCorner<3, 3>() = plant.actuator.rotor_inertia.asDiagonal();
  const Eigen::Matrix3d c = per_joint.asDiagonal();
  coupling << c, -c, -c, c;
  return Eigen::GeneralizedSelfAdjointEigenSolver<Matrix6>(coupling, mass, Eigen::EigenvaluesOnly).eigenvalues();
}

}  // namespace

Eigen::Vector3d transmission_frequencies_hz(const Plant& plant, const ChainState& chain) {
  if (!plant.transmission) throw InputError("transmission_frequencies_hz: the plant has no transmission");
  const Eigen::Matrix<double, 6, 1> squares = coupling_eigenvalues(plant, chain, plant.transmission->stiffness);
  Eigen::Vector3d hz;
  for (int i = 0; i < 3; ++i) hz[i] = std::sqrt(std::max(0.0, squares[3 + i])) / (2 * std::numbers::pi);
  return hz;
}

namespace {

// The fastest decay rate the cable's damping gives [1/s]: the largest λ of C v = λ M v. A damping
// so large that it dominates makes a mode that decays at this rate, which RK4 follows only with λ h <= 1.
double damping_rate(const Plant& plant, const ChainState& chain) {
  return std::max(0.0, coupling_eigenvalues(plant, chain, plant.transmission->damping)[5]);
}

constexpr double kDecayPerStep = 1.0;  // λ h at most this

}  // namespace

double transmission_substeps_needed(const Plant& plant, const ChainState& chain, double period_s) {
  const double fastest = 2 * std::numbers::pi * transmission_frequencies_hz(plant, chain)[2];  // [rad/s]
  return std::max(std::ceil(fastest * period_s / kStepPerRadian), std::ceil(damping_rate(plant, chain) * period_s / kDecayPerStep));
}

std::string transmission_substeps_reason(const Plant& plant, const ChainState& chain, double period_s) {
  const double fastest_hz = transmission_frequencies_hz(plant, chain)[2];
  const double by_stiffness = std::ceil(2 * std::numbers::pi * fastest_hz * period_s / kStepPerRadian);
  if (by_stiffness >= transmission_substeps_needed(plant, chain, period_s)) {
    return plant.transmission->stiffness_key + ": the cable's fastest mode, " + format_measurement(fastest_hz) + " Hz,";
  }
  return "plant.transmission.damping: the cable's damping, a decay at " + format_measurement(damping_rate(plant, chain)) + " 1/s,";
}

int transmission_substeps(const Plant& plant, const ChainState& chain, double period_s) {
  const double needed = transmission_substeps_needed(plant, chain, period_s);
  if (!(needed <= kMaxCableSubsteps)) {
    const double fastest_hz = transmission_frequencies_hz(plant, chain)[2];
    const double by_stiffness = std::ceil(2 * std::numbers::pi * fastest_hz * period_s / kStepPerRadian);
    if (!(by_stiffness <= kMaxCableSubsteps)) {
      const double highest_hz = kMaxCableSubsteps * kStepPerRadian / (2 * std::numbers::pi * period_s);
      throw InputError(plant.transmission->stiffness_key + ": the cable's fastest mode, " + format_measurement(fastest_hz) + " Hz, needs " +
                       format_measurement(by_stiffness) + " RK4 substeps a " + format_measurement(period_s) + " s control period; at most " +
                       format_measurement(kMaxCableSubsteps) + " (a mode up to " + format_measurement(highest_hz) +
                       " Hz; real cables are near 1 kHz): is the stiffness's unit or exponent a slip?");
    }
    throw InputError("plant.transmission.damping: the cable's damping makes a mode that decays at " +
                     format_measurement(damping_rate(plant, chain)) + " 1/s, which needs " + format_measurement(needed) +
                     " RK4 substeps a " + format_measurement(period_s) + " s control period; at most " +
                     format_measurement(kMaxCableSubsteps) + " (a rate up to " + format_measurement(kMaxCableSubsteps * kDecayPerStep / period_s) +
                     " 1/s; a real cable's damping ratio is a few per cent): is the damping's unit or exponent a slip?");
  }
  return std::max(plant.integrator.substeps, static_cast<int>(needed));
}

CableStepper::CableStepper(const Plant& plant, const PlantState& initial, double period_s)
    : joint_(plant), motor_(plant.actuator), transmission_(*plant.transmission) {
  joint_.actuator = ActuatorParameters{};  // the rotor and its friction are the motor's
  joint_.transmission.reset();
  joint_.actuator.torque_limit = plant.actuator.torque_limit;
  std::copy(initial.begin(), initial.end(), x_.begin());
  for (int i = 0; i < 3; ++i) {
    x_[static_cast<std::size_t>(6 + i)] = initial[static_cast<std::size_t>(i)];
    x_[static_cast<std::size_t>(9 + i)] = initial[static_cast<std::size_t>(3 + i)];
  }
  const Eigen::Vector3d theta(initial[0], initial[1], initial[2]);
  substeps_ = transmission_substeps(plant, evaluate_chain(plant.model.geometry, theta), period_s);
}

void CableStepper::set_motor(const Eigen::Vector3d& angle, const Eigen::Vector3d& rate) {
  for (int i = 0; i < 3; ++i) {
    x_[static_cast<std::size_t>(6 + i)] = angle[i];
    x_[static_cast<std::size_t>(9 + i)] = rate[i];
  }
}

namespace {

// τ_c [N·m] of state x with the slip s: spring and damper, held within ±grip.
Eigen::Vector3d transmitted(const Transmission& t, const double* x, const Eigen::Vector3d& slip) {
  Eigen::Vector3d tau;
  for (int i = 0; i < 3; ++i) {
    const std::size_t j = static_cast<std::size_t>(i);
    tau[i] = t.stiffness[i] * (x[6 + j] - x[j] - slip[i]) + t.damping[i] * (x[9 + j] - x[3 + j]);
    tau[i] = std::clamp(tau[i], -t.grip_torque_Nm, t.grip_torque_Nm);
  }
  return tau;
}

}  // namespace

Eigen::Vector3d CableStepper::cable_torque() const { return transmitted(transmission_, x_.data(), slip_); }

Eigen::Vector3d CableStepper::acceleration(const ChainState& chain, const Eigen::Vector3d& /*applied_torque*/, double t) {
  return forward_dynamics(joint_, chain, cable_torque(), t);
}

void CableStepper::derivative(const State& x, const Eigen::Vector3d& torque, double t, State& dx) {
  ++evaluations_;
  const Eigen::Vector3d theta(x[0], x[1], x[2]), dtheta(x[3], x[4], x[5]);
  const Eigen::Vector3d dphi(x[9], x[10], x[11]);
  const Eigen::Vector3d cable = transmitted(transmission_, x.data(), slip_);
  const ChainState chain = evaluate_chain(joint_.model.geometry, theta, dtheta);
  const Eigen::Vector3d ddtheta = forward_dynamics(joint_, chain, cable, t);
  const Eigen::Vector3d ddphi = (torque - cable - friction_torque(motor_, dphi)).cwiseQuotient(motor_.rotor_inertia);
  for (std::size_t i = 0; i < 3; ++i) {
    dx[i] = x[3 + i];
    dx[3 + i] = ddtheta[static_cast<int>(i)];
    dx[6 + i] = x[9 + i];
    dx[9 + i] = ddphi[static_cast<int>(i)];
  }
}

void CableStepper::advance(PlantState& state, const Eigen::Vector3d& applied_torque, double start_s, double period_s,
                           const PeriodStart& /*known*/) {
  std::copy(state.begin(), state.end(), x_.begin());
  const double h = period_s / substeps_;
  State k1, k2, k3, k4, stage;
  for (int s = 0; s < substeps_; ++s) {
    const double t = start_s + s * h;
    derivative(x_, applied_torque, t, k1);
    for (std::size_t i = 0; i < 12; ++i) stage[i] = x_[i] + 0.5 * h * k1[i];
    derivative(stage, applied_torque, t + 0.5 * h, k2);
    for (std::size_t i = 0; i < 12; ++i) stage[i] = x_[i] + 0.5 * h * k2[i];
    derivative(stage, applied_torque, t + 0.5 * h, k3);
    for (std::size_t i = 0; i < 12; ++i) stage[i] = x_[i] + h * k3[i];
    derivative(stage, applied_torque, t + h, k4);
    for (std::size_t i = 0; i < 12; ++i) x_[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    bool slipped = false;
    for (std::size_t i = 0; i < 3; ++i) {
      const int j = static_cast<int>(i);
      const double twist = x_[6 + i] - x_[i];
      max_twist_rad_ = std::max(max_twist_rad_, std::abs(twist));
      // The spring beyond the grip: the cable slips by the excess.
      const double spring = transmission_.stiffness[j] * (twist - slip_[j]);
      if (std::abs(spring) > transmission_.grip_torque_Nm) {
        slip_[j] = twist - std::copysign(transmission_.grip_torque_Nm, spring) / transmission_.stiffness[j];
        max_slip_rad_ = std::max(max_slip_rad_, std::abs(slip_[j]));
        slipped = true;
      }
    }
    if (slipped) {
      slip_time_s_ += h;
      if (std::isnan(first_slip_s_)) first_slip_s_ = t + h;
    }
  }
  std::copy(x_.begin(), x_.begin() + 6, state.begin());
}

}  // namespace delta
