// The plant steppers: Odeint's (the native plant), or MuJoCo's in a build that has it.
#include "delta/errors.hpp"
#include "delta/plant.hpp"
#ifdef DELTA_HAVE_MUJOCO
#include "delta/mujoco_plant.hpp"
#endif

namespace delta {

OdeintStepper::OdeintStepper(const Plant& plant) : plant_(plant), integrator_(plant) {}

Eigen::Vector3d OdeintStepper::acceleration(const ChainState& chain, const Eigen::Vector3d& applied_torque, double t) {
  return forward_dynamics(plant_, chain, applied_torque, t);
}

void OdeintStepper::advance(PlantState& state, const Eigen::Vector3d& applied_torque, double start_s, double period_s,
                            const PeriodStart& known) {
  integrator_.advance(state, applied_torque, start_s, period_s, known);
}

std::unique_ptr<PlantStepper> make_plant_stepper(const Plant& plant, const PlantState& initial) {
  if (!plant.mujoco) return std::make_unique<OdeintStepper>(plant);
#ifdef DELTA_HAVE_MUJOCO
  return std::make_unique<MujocoStepper>(*plant.mujoco, initial);
#else
  (void)initial;
  throw InputError("plant.model = \"mujoco\": this build has no MuJoCo (install libmujoco-dev and rebuild)");
#endif
}

}  // namespace delta
