// make_plant_stepper: the native (Odeint) stepper, or MuJoCo's in a build that has it.
#include "delta/errors.hpp"
#include "delta/plant.hpp"
#ifdef DELTA_HAVE_MUJOCO
#include "delta/mujoco_plant.hpp"
#endif

namespace delta {

namespace {

class NativeStepper final : public PlantStepper {
 public:
  explicit NativeStepper(const Plant& plant) : plant_(plant), integrator_(plant) {}
  Eigen::Vector3d acceleration(const ChainState& chain, const Eigen::Vector3d& applied_torque) override {
    return forward_dynamics(plant_, chain, applied_torque);
  }
  void advance(PlantState& state, const Eigen::Vector3d& applied_torque, double period_s,
               const Eigen::Vector3d* initial_acceleration) override {
    integrator_.advance(state, applied_torque, period_s, initial_acceleration);
  }
  long right_hand_side_evaluations() const override { return integrator_.right_hand_side_evaluations(); }

 private:
  const Plant& plant_;
  PlantIntegrator integrator_;
};

}  // namespace

std::unique_ptr<PlantStepper> make_plant_stepper(const Plant& plant, const PlantState& initial) {
  if (!plant.mujoco) return std::make_unique<NativeStepper>(plant);
#ifdef DELTA_HAVE_MUJOCO
  return std::make_unique<MujocoStepper>(*plant.mujoco, initial);
#else
  (void)initial;
  throw InputError("plant.model = \"mujoco\": this build has no MuJoCo (install libmujoco-dev and rebuild)");
#endif
}

}  // namespace delta
