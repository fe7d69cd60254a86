#include "delta/sim/controller.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <utility>

#include <Eigen/Cholesky>

#include "delta/sim/plant.hpp"

namespace delta {

namespace {
constexpr std::array<std::pair<ControllerType, const char*>, 8> kControllerNames{{
    {ControllerType::computed_torque, "computed_torque"},
    {ControllerType::pd, "pd"},
    {ControllerType::pd_gravity, "pd_gravity"},
    {ControllerType::feedforward, "feedforward"},
    {ControllerType::none, "none"},
    {ControllerType::open_loop, "open_loop"},
    {ControllerType::virtual_wall, "virtual_wall"},
    {ControllerType::impedance, "impedance"},
}};
}  // namespace

bool parse_controller_type(const std::string& name, ControllerType& type) {
  for (const auto& [value, text] : kControllerNames) {
    if (name == text) {
      type = value;
      return true;
    }
  }
  return false;
}

const char* controller_type_name(ControllerType type) {
  for (const auto& [value, text] : kControllerNames) {
    if (value == type) return text;
  }
  return "?";
}

const Eigen::Vector3d& TorqueTable::at(double t) const {
  const double slack = 1e-9;
  const auto next = std::upper_bound(times_s.begin(), times_s.end(), t + slack);
  const auto index = static_cast<std::size_t>(std::max<std::ptrdiff_t>(next - times_s.begin() - 1, 0));
  return torques_Nm[index];
}

WallContact wall_contact(const VirtualWall& wall, const Eigen::Vector3d& position, const Eigen::Vector3d& velocity) {
  WallContact contact;
  contact.penetration_m = (wall.point - position).dot(wall.normal);
  if (contact.penetration_m > 0) {
    contact.force_N = std::max(0.0, wall.stiffness_N_per_m * contact.penetration_m -
                                        wall.damping_Ns_per_m * velocity.dot(wall.normal));
  }
  return contact;
}

Eigen::Vector3d environment_force(const Environment& environment, const Eigen::Vector3d& position,
                                  const Eigen::Vector3d& velocity) {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  if (environment.has_spring) {
    const VirtualSpring& s = environment.spring;
    force += s.stiffness.cwiseProduct(s.point - position) - s.damping.cwiseProduct(velocity);
  }
  for (const VirtualWall& wall : environment.walls) force += wall_contact(wall, position, velocity).force_N * wall.normal;
  return force;
}

namespace {

// The passivity observer and controller on the rendered force F [N] at the handle (Passivity):
// updates the observer with the last period's energy, returns F with the controller's damping.
Eigen::Vector3d passive_force(const ControllerSettings& controller, const ChainState& measured, Eigen::Vector3d force,
                              ControllerState& state) {
  const Passivity& passivity = *controller.passivity;
  if (state.started) state.observed_energy -= state.previous_rendered_torque.dot(measured.theta - state.previous_theta);
  state.passivity_damping = 0;
  const Eigen::Vector3d& v = measured.velocity;
  const double speed_squared = v.squaredNorm(), power = force.dot(v), period = controller.period_s;
  if (passivity.control && speed_squared > 0) {
    const double excess = power * period - state.observed_energy;  // [J] the next period would leave E below 0
    if (excess > 0) {
      // At most what stops the handle's own mass along Ṗ in one period (m_v / T, m_v from the
      // controller's model): more would reverse the motion within the tick and overshoot.
      const Eigen::Vector3d lever = measured.jacobian.transpose() * v;
      const double mass = speed_squared / lever.dot(mass_matrix(controller.model, measured).ldlt().solve(lever));
      state.passivity_damping = std::min({excess / (speed_squared * period), passivity.max_damping_Ns_per_m, mass / period});
      force -= state.passivity_damping * v;
    }
  }
  state.previous_rendered_torque = measured.jacobian.transpose() * force;
  state.previous_theta = measured.theta;
  return force;
}

}  // namespace

Eigen::Vector3d control_torque(const ControllerSettings& controller, double t, const ChainState& measured,
                               const DesiredMotion& desired, ControllerState& state) {
  const Eigen::Vector3d error = desired.joint.theta - measured.theta;         // e [rad]
  const Eigen::Vector3d error_rate = desired.joint.dtheta - measured.dtheta;  // ė [rad/s]
  const Eigen::Vector3d feedback =
      controller.kp.cwiseProduct(error) + controller.kd.cwiseProduct(error_rate);
  switch (controller.type) {
    case ControllerType::computed_torque:
      return inverse_dynamics(controller.model, measured, desired.joint.ddtheta + feedback);
    case ControllerType::pd:
      return feedback;
    case ControllerType::pd_gravity:
      return feedback + gravity_torque(controller.model, measured);
    case ControllerType::feedforward:
      return inverse_dynamics(controller.model,
                              desired.chain ? *desired.chain
                                            : evaluate_chain(controller.model.geometry, desired.joint.theta, desired.joint.dtheta),
                              desired.joint.ddtheta) +
             feedback;
    case ControllerType::none:
      return Eigen::Vector3d::Zero();
    case ControllerType::open_loop:
      return controller.open_loop.at(t);
    case ControllerType::virtual_wall: {
      const WallContact contact = wall_contact(controller.wall, measured.position, measured.velocity);
      Eigen::Vector3d force = contact.force_N * controller.wall.normal;
      if (controller.passivity) {
        force = passive_force(controller, measured, force, state);
        state.started = true;
      }
      return measured.jacobian.transpose() * force + gravity_torque(controller.model, measured);
    }
    case ControllerType::impedance: {
      const Compensation& compensation = controller.compensation;
      const DynamicModel& model = compensation.model ? *compensation.model : controller.model;
      Eigen::Vector3d rendered = environment_force(controller.environment, measured.position, measured.velocity);
      if (controller.passivity) rendered = passive_force(controller, measured, rendered, state);
      Eigen::Vector3d torque = measured.jacobian.transpose() *
                               (compensation.force_feedback > 0 ? Eigen::Vector3d(rendered + compensation.force_feedback * (rendered + state.handle_force))
                                                                : rendered);
      const Eigen::Vector3d gravity =
          compensation.gravity || compensation.inertia ? gravity_torque(model, measured) : Eigen::Vector3d::Zero();
      if (compensation.gravity) torque += gravity;
      if (compensation.friction) torque += friction_torque(compensation.friction_model, measured.dtheta);
      if (compensation.inertia) {
        if (state.started) {
          const Eigen::Vector3d raw = (measured.dtheta - state.previous_rate) / controller.period_s;
          const double blend = -std::expm1(-2 * std::numbers::pi * compensation.acceleration_cutoff_hz * controller.period_s);
          state.acceleration += blend * (raw - state.acceleration);
        }
        torque += mass_matrix(model, measured) * state.acceleration + (bias_torque(model, measured) - gravity);
      }
      state.previous_rate = measured.dtheta;
      state.started = true;
      return torque;
    }
  }
  return Eigen::Vector3d::Zero();
}

}  // namespace delta
