// Which plant stepper a run uses: Odeint's (the native plant), or MuJoCo's in a build that has it.
// It lives above both (src/delta/README.md): the native plant knows nothing of MuJoCo.
#include "delta/loop/plant_stepper.hpp"

#include "delta/errors.hpp"
#ifdef DELTA_HAVE_MUJOCO
#include "delta/mujoco/mujoco_plant.hpp"
#endif

namespace delta {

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
