#include "delta/sim/plant.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Cholesky>
// Odeint's steppers trip GCC's -Wmaybe-uninitialized in their own copy constructors.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <boost/numeric/odeint.hpp>

#include "delta/errors.hpp"
#include "delta/number_text.hpp"

namespace delta {

namespace odeint = boost::numeric::odeint;

Eigen::Vector3d saturate_torque(const ActuatorParameters& actuator, const Eigen::Vector3d& torque) {
  return torque.cwiseMax(-actuator.torque_limit).cwiseMin(actuator.torque_limit);
}

Eigen::Vector3d friction_torque(const ActuatorParameters& actuator, const Eigen::Vector3d& dtheta) {
  Eigen::Vector3d friction = actuator.viscous_friction.cwiseProduct(dtheta);
  for (int joint = 0; joint < 3; ++joint) {
    if (actuator.coulomb_friction[joint] != 0.0) {
      friction[joint] +=
          actuator.coulomb_friction[joint] * std::tanh(dtheta[joint] / actuator.coulomb_velocity);
    }
  }
  return friction;
}

Eigen::Vector3d hand_force(const Hand& hand, const Geometry& geometry, const ChainState& chain, double t) {
  const CartesianSample reference = hand.reference->cartesian_at(geometry, t);
  return hand.stiffness_N_per_m * (reference.position - chain.position) +
         hand.damping_Ns_per_m * (reference.velocity - chain.velocity);
}

Eigen::Vector3d forward_dynamics(const Plant& plant, const ChainState& chain,
                                 const Eigen::Vector3d& applied_torque, double t) {
  Eigen::Matrix3d mass = mass_matrix(plant.model, chain);
  mass.diagonal() += plant.actuator.rotor_inertia;
  Eigen::Vector3d net = applied_torque - friction_torque(plant.actuator, chain.dtheta) -
                        bias_torque(plant.model, chain);
  if (plant.hand) {
    const Hand& hand = *plant.hand;
    mass.noalias() += hand.mass_kg * chain.jacobian.transpose() * chain.jacobian;
    net.noalias() += chain.jacobian.transpose() *
                     (hand_force(hand, plant.model.geometry, chain, t) - hand.mass_kg * chain.jacobian_dot_dtheta);
  }
  // 3×3 symmetric solve by cofactors (one division); M is positive definite in the workspace.
  const Eigen::Vector3d m0 = mass.col(0), m1 = mass.col(1), m2 = mass.col(2);
  const Eigen::Vector3d c12 = m1.cross(m2), c20 = m2.cross(m0), c01 = m0.cross(m1);
  const double determinant = m0.dot(c12);
  if (!(determinant > 0.0)) {
    throw RunError("the plant's mass matrix is not positive definite (det = " +
                   format_measurement(determinant) + ")");
  }
  return Eigen::Vector3d(c12.dot(net), c20.dot(net), c01.dot(net)) / determinant;
}

namespace {

// dx/dt for the ODE state under a held torque.
struct PlantSystem {
  const Plant& plant;
  const PlantKernel& kernel;
  const Eigen::Vector3d& torque;
  long& evaluations;
  double start_time;  // [s], the period's start (Odeint's t counts from it)
  Eigen::Vector3d reference, cos_reference, sin_reference;  // θ at the period's start

  PlantSystem(const Plant& plant_, const PlantKernel& kernel_, const Eigen::Vector3d& torque_, long& evaluations_,
              const PlantState& start, double start_s, const ChainState* start_chain)
      : plant(plant_), kernel(kernel_), torque(torque_), evaluations(evaluations_), start_time(start_s) {
    for (int i = 0; i < 3; ++i) {
      reference[i] = start[i];
      cos_reference[i] = start_chain ? start_chain->cos_theta[i] : std::cos(start[i]);
      sin_reference[i] = start_chain ? start_chain->sin_theta[i] : std::sin(start[i]);
    }
  }

  void operator()(const PlantState& x, PlantState& dxdt, double t) const {
    ++evaluations;
    const Eigen::Vector3d theta(x[0], x[1], x[2]);
    const Eigen::Vector3d dtheta(x[3], x[4], x[5]);
    Eigen::Vector3d cos_theta, sin_theta;
    trig_near(theta, reference, cos_reference, sin_reference, cos_theta, sin_theta);
    Eigen::Vector3d ddtheta;
    if (!kernel.applies() || !kernel.acceleration(dtheta, cos_theta, sin_theta, torque, ddtheta)) {
      ChainState chain = evaluate_chain(plant.model.geometry, theta, cos_theta, sin_theta);  // throws where it failed
      set_chain_velocity(plant.model.geometry, dtheta, chain);
      ddtheta = forward_dynamics(plant, chain, torque, start_time + t);
    }
    for (int i = 0; i < 3; ++i) {
      dxdt[i] = dtheta[i];
      dxdt[i + 3] = ddtheta[i];
    }
  }
};

// Adaptive stepping over [0, period] (the held torque makes the system autonomous).
// `attempt(t, dt)` tries one step and returns true on success, updating t and dt like Odeint.
template <class Attempt>
void advance_adaptive(Attempt&& attempt, double period_s, double& step_s) {
  constexpr int kMaxRejections = 10000;
  const double end_tolerance = 1e-12 * period_s;
  double t = 0.0;
  double dt = (step_s > 0.0) ? std::min(step_s, period_s) : period_s;
  int rejections = 0;
  while (period_s - t > end_tolerance) {
    const bool clamped = dt > period_s - t;
    double trial = clamped ? period_s - t : dt;
    if (attempt(t, trial)) {
      // `trial` now holds the proposed next step; keep the natural one across the clamp.
      dt = std::min(clamped ? std::max(dt, trial) : trial, period_s);
    } else {
      dt = trial;
      if (++rejections > kMaxRejections || !(trial > 1e-14 * period_s)) {
        throw RunError("integrator: step size collapsed to " + format_measurement(trial) +
                       " s (stiff or diverging dynamics)");
      }
    }
  }
  step_s = dt;
}

}  // namespace

PlantIntegrator::PlantIntegrator(const Plant& plant) : plant_(plant), kernel_(plant) {}

void PlantIntegrator::advance(PlantState& state, const Eigen::Vector3d& applied_torque, double start_s,
                              double period_s, const PeriodStart& known) {
  const IntegratorSettings& settings = plant_.integrator;
  const PlantSystem system(plant_, kernel_, applied_torque, evaluations_, state, start_s, known.chain);
  const Eigen::Vector3d* initial_acceleration = known.acceleration;
  switch (settings.method) {
    case IntegratorMethod::dopri5: {
      // First same as last, with the derivative passed explicitly: the one at the start of the
      // period is the tick's own θ̈ (the torque just changed, so the previous one is stale).
      auto stepper = odeint::make_controlled(settings.absolute_tolerance,
                                             settings.relative_tolerance,
                                             odeint::runge_kutta_dopri5<PlantState>());
      PlantState derivative;
      if (initial_acceleration) {
        for (int i = 0; i < 3; ++i) {
          derivative[i] = state[i + 3];
          derivative[i + 3] = (*initial_acceleration)[i];
        }
      } else {
        system(state, derivative, 0.0);
      }
      advance_adaptive(
          [&](double& t, double& dt) {
            return stepper.try_step(system, state, derivative, t, dt) == odeint::success;
          },
          period_s, step_s_);
      return;
    }
    case IntegratorMethod::rkf78: {
      auto stepper = odeint::make_controlled(settings.absolute_tolerance,
                                             settings.relative_tolerance,
                                             odeint::runge_kutta_fehlberg78<PlantState>());
      advance_adaptive(
          [&](double& t, double& dt) {
            return stepper.try_step(system, state, t, dt) == odeint::success;
          },
          period_s, step_s_);
      return;
    }
    case IntegratorMethod::rk4: {
      // Classical RK4 written out: the arithmetic of Odeint's runge_kutta4 (stage factors a·h and
      // b·h, sums left to right; its 0·k terms dropped, which changes at most the sign of a zero)
      // without its generic algebra, which cost more than the sums themselves.
      const double h = period_s / settings.substeps;
      const double half = 0.5 * h, sixth = (1.0 / 6.0) * h, third = (1.0 / 3.0) * h;
      for (int k = 0; k < settings.substeps; ++k) {
        const double t0 = k * h;
        PlantState k1, k2, k3, k4, x;
        if (k == 0 && initial_acceleration) {  // the first stage is the tick's own θ̈
          for (int i = 0; i < 3; ++i) {
            k1[i] = state[i + 3];
            k1[i + 3] = (*initial_acceleration)[i];
          }
        } else {
          system(state, k1, t0);
        }
        for (int i = 0; i < 6; ++i) x[i] = state[i] + half * k1[i];
        system(x, k2, t0 + half);
        for (int i = 0; i < 6; ++i) x[i] = state[i] + half * k2[i];
        system(x, k3, t0 + half);
        for (int i = 0; i < 6; ++i) x[i] = state[i] + h * k3[i];
        system(x, k4, t0 + h);
        for (int i = 0; i < 6; ++i) state[i] = state[i] + sixth * k1[i] + third * k2[i] + third * k3[i] + sixth * k4[i];
      }
      return;
    }
  }
}

OdeintStepper::OdeintStepper(const Plant& plant) : plant_(plant), integrator_(plant) {}

Eigen::Vector3d OdeintStepper::acceleration(const ChainState& chain, const Eigen::Vector3d& applied_torque, double t) {
  return forward_dynamics(plant_, chain, applied_torque, t);
}

void OdeintStepper::advance(PlantState& state, const Eigen::Vector3d& applied_torque, double start_s, double period_s,
                            const PeriodStart& known) {
  integrator_.advance(state, applied_torque, start_s, period_s, known);
}

}  // namespace delta

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
