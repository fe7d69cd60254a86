#pragma once
// The MuJoCo plant (plant.model = "mujoco"): the MJCF of mujoco_model.hpp loaded into MuJoCo
// and stepped between control ticks with the torque held, as the native plant is. Built only
// when CMake finds MuJoCo (DELTA_HAVE_MUJOCO).
#include <string>

#include "delta/sim/plant.hpp"

struct mjModel_;
struct mjData_;

namespace delta {

class MujocoStepper final : public PlantStepper {
 public:
  /// Loads the model from memory and sets the initial state (consistent with the loops).
  /// Throws InputError when MuJoCo refuses the model.
  MujocoStepper(const MujocoMechanism& mechanism, const PlantState& initial);
  ~MujocoStepper() override;
  MujocoStepper(const MujocoStepper&) = delete;
  MujocoStepper& operator=(const MujocoStepper&) = delete;

  Eigen::Vector3d acceleration(const ChainState& chain, const Eigen::Vector3d& applied_torque, double t) override;
  /// Steps MuJoCo period / timestep times; RunError if MuJoCo reports a bad state.
  void advance(PlantState& state, const Eigen::Vector3d& applied_torque, double start_s, double period_s,
               const PeriodStart& known) override;
  long right_hand_side_evaluations() const override { return steps_; }
  double constraint_violation_m() const override { return max_violation_; }
  bool motor_state(Eigen::Vector3d& angle, Eigen::Vector3d& rate) const override;
  double max_twist_rad() const override { return max_twist_rad_; }

  /// The current loop-closure error: max_i |rod i's far end - C_i| [m].
  double loop_closure_error() const;
  /// The platform's position from MuJoCo's own bodies [m], W (FK(θ) up to the closure error).
  Eigen::Vector3d platform_position() const;

 private:
  void apply(const Eigen::Vector3d& applied_torque);
  const MujocoMechanism& mechanism_;
  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
  int hinge_qpos_[3]{}, hinge_dof_[3]{}, rod_end_site_[3]{}, platform_site_[3]{}, platform_body_ = 0;
  int motor_qpos_[3]{}, motor_dof_[3]{};  // the rotors' hinges, with a cable; else the arms'
  long steps_ = 0;
  double max_twist_rad_ = 0;
  double max_violation_ = 0;
};

}  // namespace delta
