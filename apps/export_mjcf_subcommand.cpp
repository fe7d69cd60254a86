// `delta-sim export-mjcf`: write the mechanism as a MuJoCo model.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "delta/commands/config.hpp"
#include "delta/errors.hpp"
#include "delta/io/output_files.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/mujoco/mujoco_model.hpp"

namespace cli {

namespace {

struct ExportOptions {
  std::string config, out;
  std::vector<std::string> overrides;
};

// "0.02" when the three joints agree, else "[0.02, 0.03, 0.02]".
std::string joint_values(const Eigen::Vector3d& values) {
  if (values[0] == values[1] && values[1] == values[2]) return delta::format_number(values[0], 6);
  return "[" + delta::format_number(values[0], 6) + ", " + delta::format_number(values[1], 6) + ", " +
         delta::format_number(values[2], 6) + "]";
}

int export_mjcf_command(const ExportOptions& options) {
  const delta::LoadedConfig config = delta::load_config(options.config, options.overrides);
  print_warnings(config.warnings);
  const delta::Scenario& scenario = config.scenario;
  delta::MujocoMechanism mechanism = scenario.plant.mujoco.value_or(delta::MujocoMechanism{
      scenario.plant.model.geometry, scenario.plant.model.gravity, config.plant_masses, config.plant_disk,
      scenario.plant.actuator, delta::MujocoSettings{}, scenario.plant.transmission});
  const std::string xml = delta::make_mjcf(mechanism, scenario.initial.theta, scenario.initial.dtheta, config.source);
  // What the file leaves out: delta-sim applies these itself, around MuJoCo, so the exported model
  // is the one its mujoco plant steps; a viewer shows the device without them.
  const delta::ActuatorParameters& actuator = mechanism.actuator;
  if ((actuator.coulomb_friction.array() != 0).any()) {
    std::fprintf(stderr,
                 "delta-sim export-mjcf: note: the file leaves out plant.actuator.coulomb_friction = %s N*m (delta-sim adds "
                 "f_c tanh(dtheta/omega_s) to the joint torques itself); MuJoCo's viewer shows the joints without it\n",
                 joint_values(actuator.coulomb_friction).c_str());
  }
  if (actuator.torque_limit.allFinite()) {
    std::fprintf(stderr,
                 "delta-sim export-mjcf: note: the file leaves out plant.actuator.torque_limit = %s N*m (delta-sim's "
                 "controllers saturate the torque before MuJoCo sees it); the model has no actuators\n",
                 joint_values(actuator.torque_limit).c_str());
  }
  if (scenario.plant.transmission && std::isfinite(scenario.plant.transmission->grip_torque_Nm)) {
    std::fprintf(stderr,
                 "delta-sim export-mjcf: note: the file's cable (rotor bodies and fixed tendons, k = %s N*m/rad) leaves "
                 "out the capstan's grip (%s N*m): a MuJoCo tendon does not slip\n",
                 joint_values(scenario.plant.transmission->stiffness).c_str(),
                 delta::format_number(scenario.plant.transmission->grip_torque_Nm, 4).c_str());
  }
  if (options.out.empty() || options.out == "-") {
    std::fputs(xml.c_str(), stdout);
  } else {
    delta::refuse_output_that_is_an_input(options.out, {{options.config, "the config"}});
    delta::write_file_atomically(options.out, xml);
    std::fprintf(stderr, "delta-sim export-mjcf: wrote %s\n", options.out.c_str());
  }
  return delta::kExitOk;
}

}  // namespace

Subcommand add_export_mjcf(CLI::App& app) {
  const auto options = std::make_shared<ExportOptions>();
  ExportOptions& export_options = *options;
  CLI::App* export_app = app.add_subcommand(
      "export-mjcf",
      "Write the config's mechanism as a MuJoCo model (MJCF): the bodies, joints and loop-closure\n"
      "constraints the mujoco plant simulates, with the config's initial state as keyframe \"initial\".\n"
      "Open it in MuJoCo's viewer (simulate FILE) to look at it.");
  export_app->add_option("CONFIG", export_options.config, "Config file (JSON); - reads it from standard input")->required();
  export_app->add_option("-o,--out", export_options.out, "MJCF file to write (default, or -: standard output)")->check(kNotEmptyFile);
  export_app->add_option("--set", export_options.overrides, "Override a value by dotted path, as for run (repeatable)");
  return {export_app, [options] { return export_mjcf_command(*options); }};
}

}  // namespace cli
