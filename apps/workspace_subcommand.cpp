// `delta-sim workspace`: map the workspace on a grid.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "delta/commands/config.hpp"
#include "delta/design/workspace.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/errors.hpp"
#include "delta/io/interrupt.hpp"

namespace cli {

namespace {

struct WorkspaceCliOptions {
  std::string config, out, slice;
  std::vector<std::string> overrides;
  double force = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> joint_range, low, high;
  double step = 0;
  bool quiet = false;
  delta::WorkspaceRequest request;
};

int workspace_command(WorkspaceCliOptions& cli) {
  const delta::LoadedConfig config = delta::load_config(cli.config, cli.overrides);
  print_warnings(config.warnings);
  if (!cli.slice.empty()) {
    const std::size_t equals = cli.slice.find('=');
    const std::string axis = cli.slice.substr(0, equals);
    if (equals == std::string::npos || (axis != "x" && axis != "y" && axis != "z")) {
      throw delta::InputError("workspace: --slice " + cli.slice + ": expected x=VALUE, y=VALUE or z=VALUE [m]");
    }
    char* end = nullptr;
    const std::string value = cli.slice.substr(equals + 1);
    const double number = std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0' || !std::isfinite(number)) {
      throw delta::InputError("workspace: --slice " + cli.slice + ": expected a number of metres after =");
    }
    cli.request.slice = std::make_pair(axis == "x" ? 0 : axis == "y" ? 1 : 2, number);
  }
  if (!std::isnan(cli.force)) cli.request.force_threshold = cli.force;
  if (cli.step != 0) cli.request.step_m = cli.step;
  if (cli.low.empty() != cli.high.empty()) throw delta::InputError("workspace: --low and --high go together (the box's corners [m])");
  if (!cli.low.empty()) {
    cli.request.bounds = std::make_pair(Eigen::Vector3d(cli.low[0], cli.low[1], cli.low[2]), Eigen::Vector3d(cli.high[0], cli.high[1], cli.high[2]));
  }
  if (!cli.joint_range.empty()) {
    cli.request.min_theta_deg = cli.joint_range[0];
    cli.request.max_theta_deg = cli.joint_range[1];
  }
  const std::filesystem::path out = !cli.out.empty() ? std::filesystem::path(cli.out)
                                                     : std::filesystem::path("out") /
                                                           (input_stem(cli.config) + "-workspace");
  delta::install_interrupt_handlers();  // Ctrl-C: the staging folder goes, the previous map stays
  const delta::WorkspaceOutcome outcome = delta::map_workspace(config, cli.request, out);
  if (!cli.quiet) {
    std::printf("delta-sim workspace: %ld points, %ld reachable, %s s\n  wrote %s and %s\n", outcome.points, outcome.reachable,
                delta::format_number(outcome.wall_time_s, 3).c_str(), outcome.csv_file.string().c_str(),
                outcome.summary_file.string().c_str());
  }
  return delta::kExitOk;
}

}  // namespace

Subcommand add_workspace(CLI::App& app) {
  const auto options = std::make_shared<WorkspaceCliOptions>();
  WorkspaceCliOptions& workspace = *options;
  CLI::App* workspace_app = app.add_subcommand(
      "workspace",
      "Map the workspace on a grid (the box the arms reach): reachability, singularity margins, Jacobian\n"
      "condition, the force the motors hold in every direction (needs plant.actuator.torque_limit), the mass the\n"
      "hand feels, position resolution and gravity torques; writes workspace.csv and workspace-summary.json.");
  workspace_app->add_option("CONFIG", workspace.config, "Config file (JSON); - reads it from standard input")->required();
  workspace_app->add_option("--set", workspace.overrides, "Override a value by dotted path, as for run (repeatable)");
  CLI::Option* grid = workspace_app->add_option("--grid", workspace.request.grid, "Points per axis")->capture_default_str();
  workspace_app->add_option("--step", workspace.step, "Grid spacing [m], the same on every axis (instead of --grid)")
      ->check(kPositive)->excludes(grid);
  workspace_app->add_option("--low", workspace.low, "X,Y,Z [m]: the box's lower corner (with --high; default: the box the arms reach)")
      ->expected(3)->delimiter(',')->check(kFinite);
  workspace_app->add_option("--high", workspace.high, "X,Y,Z [m]: the box's upper corner")->expected(3)->delimiter(',')->check(kFinite);
  workspace_app->add_option("--slice", workspace.slice, "One plane only: x=VALUE, y=VALUE or z=VALUE [m]");
  workspace_app->add_option("--force", workspace.force, "Report the volume where the isotropic force reaches FORCE [N], and the largest sphere where it does")
      ->check(kNonNegative);
  workspace_app->add_option("--joint-range", workspace.joint_range,
                            "MIN,MAX [deg]: the joints' range; poses outside it are out of reach (default -90,120)")
      ->expected(2)->delimiter(',')->check(kFinite);
  workspace_app->add_option("--jobs,-j", workspace.request.jobs, "Threads (default: one per CPU this process may use: its affinity mask and cgroup CPU quota; at most 256)")
      ->check(kPositiveWhole);
  workspace_app->add_option("--out", workspace.out, "Output folder (default: out/<config name>-workspace)")
      ->check(kNotEmpty)
      ->check(folder_not_stream("workspace.csv and workspace-summary.json"));
  workspace_app->add_flag("--quiet,-q", workspace.quiet, "Print nothing but errors");
  return {workspace_app, [options] { return workspace_command(*options); }};
}

}  // namespace cli
