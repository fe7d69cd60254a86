#include "delta/mujoco/mujoco_plant.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <vector>

#include <mujoco/mujoco.h>

#include "delta/errors.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/mujoco/mujoco_model.hpp"

namespace delta {

namespace {

// mj_loadXML reads from a virtual file system: the MJCF never touches the disk.
mjModel* load_from_memory(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();  // large (fixed arrays): on the heap
  mj_defaultVFS(vfs.get());
  const char* name = "delta-sim.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    throw InputError("MuJoCo: cannot make the in-memory model file");
  }
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), name)], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* model = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!model) throw InputError(std::string("MuJoCo refused the generated model: ") + error);
  return model;
}

// MuJoCo prints its warnings on stdout; ours go to stderr, one line each, named.
extern "C" void warn_on_stderr(const char* message) { std::fprintf(stderr, "delta-sim: MuJoCo warning: %s\n", message); }

int id_of(const mjModel* model, int type, const std::string& name) {
  const int id = mj_name2id(model, type, name.c_str());
  if (id < 0) throw InputError("MuJoCo model: no " + name);  // the generator names them all
  return id;
}

}  // namespace

MujocoStepper::MujocoStepper(const MujocoMechanism& mechanism, const PlantState& initial)
    : mechanism_(mechanism) {
  static std::once_flag warnings;
  std::call_once(warnings, [] { mju_user_warning = warn_on_stderr; });
  const Eigen::Vector3d theta(initial[0], initial[1], initial[2]);
  const Eigen::Vector3d dtheta(initial[3], initial[4], initial[5]);
  model_ = load_from_memory(make_mjcf(mechanism, theta, dtheta, "a config"));
  data_ = mj_makeData(model_);
  for (int i = 0; i < 3; ++i) {
    const std::string n = std::to_string(i + 1);
    const int joint = id_of(model_, mjOBJ_JOINT, "theta" + n);
    hinge_qpos_[i] = model_->jnt_qposadr[joint];
    hinge_dof_[i] = model_->jnt_dofadr[joint];
    rod_end_site_[i] = id_of(model_, mjOBJ_SITE, "rod" + n + "_end");
    const int motor = mechanism.transmission ? id_of(model_, mjOBJ_JOINT, "motor" + n) : joint;
    motor_qpos_[i] = model_->jnt_qposadr[motor];
    motor_dof_[i] = model_->jnt_dofadr[motor];
    platform_site_[i] = id_of(model_, mjOBJ_SITE, "platform" + n);
  }
  platform_body_ = id_of(model_, mjOBJ_BODY, "platform");
  mj_resetDataKeyframe(model_, data_, 0);  // the consistent initial pose and velocities
  mj_forward(model_, data_);
  max_violation_ = loop_closure_error();
}

MujocoStepper::~MujocoStepper() {
  if (data_) mj_deleteData(data_);
  if (model_) mj_deleteModel(model_);
}

void MujocoStepper::apply(const Eigen::Vector3d& applied_torque) {
  // Smoothed Coulomb friction is not MuJoCo's frictionloss: applied here, at each step's velocity.
  // (Viscous friction is the joints' damping, rotor inertia their armature.)
  // With a cable the torque and the friction are the rotor's (motor_dof_ is the arm's without one).
  const ActuatorParameters& actuator = mechanism_.actuator;
  for (int i = 0; i < 3; ++i) {
    double torque = applied_torque[i];
    if (actuator.coulomb_friction[i] != 0.0) {
      torque -= actuator.coulomb_friction[i] * std::tanh(data_->qvel[motor_dof_[i]] / actuator.coulomb_velocity);
    }
    data_->qfrc_applied[motor_dof_[i]] = torque;
  }
}

Eigen::Vector3d MujocoStepper::acceleration(const ChainState& /*chain*/, const Eigen::Vector3d& applied_torque,
                                            double /*t*/) {
  apply(applied_torque);
  mj_forward(model_, data_);
  return {data_->qacc[hinge_dof_[0]], data_->qacc[hinge_dof_[1]], data_->qacc[hinge_dof_[2]]};
}

void MujocoStepper::advance(PlantState& state, const Eigen::Vector3d& applied_torque, double /*start_s*/, double period_s,
                            const PeriodStart& /*known*/) {
  const long steps = std::lround(period_s / model_->opt.timestep);
  for (long k = 0; k < steps; ++k) {
    apply(applied_torque);
    mj_step(model_, data_);
    if (mechanism_.transmission) {  // the twist at every step, as the native plant's at every substep
      for (int i = 0; i < 3; ++i) {
        max_twist_rad_ = std::max(max_twist_rad_, std::abs(data_->qpos[motor_qpos_[i]] - data_->qpos[hinge_qpos_[i]]));
      }
    }
  }
  steps_ += steps;
  if (data_->warning[mjWARN_BADQACC].number > 0 || data_->warning[mjWARN_BADQPOS].number > 0 ||
      data_->warning[mjWARN_BADQVEL].number > 0) {
    throw RunError("diverged: MuJoCo reports a non-finite state (try a smaller plant.mujoco.timestep)");
  }
  max_violation_ = std::max(max_violation_, loop_closure_error());
  for (int i = 0; i < 3; ++i) {
    state[i] = data_->qpos[hinge_qpos_[i]];
    state[i + 3] = data_->qvel[hinge_dof_[i]];
  }
}

bool MujocoStepper::motor_state(Eigen::Vector3d& angle, Eigen::Vector3d& rate) const {
  if (!mechanism_.transmission) return false;
  for (int i = 0; i < 3; ++i) {
    angle[i] = data_->qpos[motor_qpos_[i]];
    rate[i] = data_->qvel[motor_dof_[i]];
  }
  return true;
}

double MujocoStepper::loop_closure_error() const {
  double worst = 0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Map<const Eigen::Vector3d> end(data_->site_xpos + 3 * rod_end_site_[i]);
    const Eigen::Map<const Eigen::Vector3d> attachment(data_->site_xpos + 3 * platform_site_[i]);
    worst = std::max(worst, (end - attachment).norm());
  }
  return worst;
}

Eigen::Vector3d MujocoStepper::platform_position() const {
  return Eigen::Map<const Eigen::Vector3d>(data_->xpos + 3 * platform_body_);
}

}  // namespace delta
