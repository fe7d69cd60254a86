#include "delta/plant.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Cholesky>
// Odeint's steppers trip GCC's -Wmaybe-uninitialized in their own copy constructors.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/numeric/odeint.hpp>

#include "delta/errors.hpp"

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

Eigen::Vector3d forward_dynamics(const Plant& plant, const ChainState& chain,
                                 const Eigen::Vector3d& applied_torque) {
  Eigen::Matrix3d mass = mass_matrix(plant.model, chain);
  mass.diagonal() += plant.actuator.rotor_inertia;
  const Eigen::Vector3d net = applied_torque - friction_torque(plant.actuator, chain.dtheta) -
                              bias_torque(plant.model, chain);
  return mass.llt().solve(net);
}

namespace {

// dx/dt for the ODE state under a held torque.
struct PlantSystem {
  const Plant& plant;
  const Eigen::Vector3d& torque;
  long& evaluations;
  void operator()(const PlantState& x, PlantState& dxdt, double /*t*/) const {
    ++evaluations;
    const Eigen::Vector3d theta(x[0], x[1], x[2]);
    const Eigen::Vector3d dtheta(x[3], x[4], x[5]);
    const ChainState chain = evaluate_chain(plant.model.geometry, theta, dtheta);
    const Eigen::Vector3d ddtheta = forward_dynamics(plant, chain, torque);
    for (int i = 0; i < 3; ++i) {
      dxdt[i] = dtheta[i];
      dxdt[i + 3] = ddtheta[i];
    }
  }
};

template <class Controlled>
void advance_adaptive(Controlled& stepper, PlantSystem system, PlantState& state, double period_s,
                      double& step_s) {
  constexpr int kMaxRejections = 10000;
  const double end = period_s;
  const double end_tolerance = 1e-12 * period_s;
  double t = 0.0;
  double dt = (step_s > 0.0) ? std::min(step_s, period_s) : period_s;
  int rejections = 0;
  while (end - t > end_tolerance) {
    const bool clamped = dt > end - t;
    double attempt = clamped ? end - t : dt;
    if (stepper.try_step(system, state, t, attempt) == odeint::success) {
      // `attempt` now holds the proposed next step; keep the natural one across the clamp.
      dt = clamped ? std::max(dt, attempt) : attempt;
      dt = std::min(dt, period_s);
    } else {
      dt = attempt;
      if (++rejections > kMaxRejections || !(attempt > 1e-14 * period_s)) {
        throw RunError("integrator: step size collapsed to " + std::to_string(attempt) +
                       " s (stiff or diverging dynamics)");
      }
    }
  }
  step_s = dt;
}

}  // namespace

PlantIntegrator::PlantIntegrator(const Plant& plant) : plant_(plant) {}

void PlantIntegrator::advance(PlantState& state, const Eigen::Vector3d& applied_torque,
                              double period_s) {
  const IntegratorSettings& settings = plant_.integrator;
  PlantSystem system{plant_, applied_torque, evaluations_};
  switch (settings.method) {
    case IntegratorMethod::dopri5: {
      // A fresh stepper per period: its first-same-as-last derivative belongs to the old torque.
      auto stepper = odeint::make_controlled(settings.absolute_tolerance,
                                             settings.relative_tolerance,
                                             odeint::runge_kutta_dopri5<PlantState>());
      advance_adaptive(stepper, system, state, period_s, step_s_);
      return;
    }
    case IntegratorMethod::rkf78: {
      auto stepper = odeint::make_controlled(settings.absolute_tolerance,
                                             settings.relative_tolerance,
                                             odeint::runge_kutta_fehlberg78<PlantState>());
      advance_adaptive(stepper, system, state, period_s, step_s_);
      return;
    }
    case IntegratorMethod::rk4: {
      odeint::runge_kutta4<PlantState> stepper;
      const double dt = period_s / settings.substeps;
      for (int k = 0; k < settings.substeps; ++k) stepper.do_step(system, state, k * dt, dt);
      return;
    }
  }
}

}  // namespace delta

#pragma GCC diagnostic pop
