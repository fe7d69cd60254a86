// delta-sim: the command line (docs/model.md §4). Parses arguments, calls the library, prints, and maps
// errors to exit codes: 0 ok, 1 the run failed (after writing what it had), 2 bad usage/input.
#include <chrono>
#include <cmath>
#include <limits>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <new>
#include <iostream>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "delta/commands/config.hpp"
#include "delta/io/csv.hpp"
#include "delta/errors.hpp"
#include "delta/io/escape.hpp"
#include "delta/design/excite.hpp"
#include "delta/commands/identify_command.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/io/output_files.hpp"
#include "delta/plot/plot_command.hpp"
#include "delta/mujoco/mujoco_model.hpp"
#include "delta/commands/run.hpp"
#include "delta/commands/sweep_command.hpp"
#include "delta/version.hpp"
#include "delta/design/workspace.hpp"

namespace {

// An output path given as "" is a slip (an unset shell variable), not the working folder.
const CLI::Validator kNotEmpty(
    [](const std::string& value) { return value.empty() ? std::string("expected a folder name, got an empty string") : std::string(); },
    "", "not empty");
const CLI::Validator kNotEmptyFile(
    [](const std::string& value) { return value.empty() ? std::string("expected a file name, got an empty string") : std::string(); },
    "", "not empty");

// Numbers on the command line: finite, and positive where the option says so. CLI11's own range
// checks print the whole double range; these say what is expected in a few words.
double option_number(const std::string& text, bool& ok) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  ok = !text.empty() && end != nullptr && *end == '\0';
  return value;
}

// A number that passes `accept`, else "<expectation>, got VALUE".
CLI::Validator number_check(bool (*accept)(double), const char* expectation, const char* name) {
  return CLI::Validator(
      [accept, expectation](const std::string& value) {
        bool ok = false;
        const double number = option_number(value, ok);
        if (!ok) return std::string("expected a number, got ") + delta::shown_text(value, 40);
        return accept(number) ? std::string() : std::string(expectation) + ", got " + value;
      },
      "NUMBER", name);
}

const CLI::Validator kFinite = number_check([](double x) { return std::isfinite(x); }, "expected a finite number", "finite");
const CLI::Validator kPositive =
    number_check([](double x) { return std::isfinite(x) && x > 0; }, "must be a positive finite number", "positive");
const CLI::Validator kNonNegative =
    number_check([](double x) { return std::isfinite(x) && x >= 0; }, "must be a finite number >= 0", "non-negative");

// A whole number >= 1 (--jobs).
const CLI::Validator kPositiveWhole(
    [](const std::string& value) {
      char* end = nullptr;
      errno = 0;
      const long number = std::strtol(value.c_str(), &end, 10);
      if (!value.empty() && *end == '\0' && errno == 0 && number >= 1) return std::string();
      return "must be a positive whole number, got " + delta::shown_text(value, 40);
    },
    "INT", "whole number");

struct RunOptions {
  std::string config;
  std::vector<std::string> overrides;
  std::string out;
  bool quiet = false;
  bool wait = false;
};

std::filesystem::path output_directory(const RunOptions& options, const delta::LoadedConfig& config) {
  if (!options.out.empty()) return options.out;
  if (config.output.directory) return *config.output.directory;
  return std::filesystem::path("out") / std::filesystem::path(options.config).stem();
}

// "0.341 s", "20 s", "600 s (10 min)", "3600 s (1 h 0 min)": readable at a glance.
std::string duration_text(double seconds) {
  char text[64];
  if (seconds < 100) {
    std::snprintf(text, sizeof text, "%.3g s", seconds);
  } else if (seconds < 3600) {
    std::snprintf(text, sizeof text, "%.0f s (%d min %d s)", seconds, static_cast<int>(seconds / 60),
                  static_cast<int>(std::fmod(seconds, 60)));
  } else {
    std::snprintf(text, sizeof text, "%.0f s (%d h %d min)", seconds, static_cast<int>(seconds / 3600),
                  static_cast<int>(std::fmod(seconds, 3600) / 60));
  }
  return text;
}

// "925x real time", "2.3x real time", "0.45x real time (slower than real time)".
std::string speed_text(double ratio) {
  char text[64];
  if (ratio >= 10) {
    std::snprintf(text, sizeof text, "%.0fx real time", ratio);
  } else if (ratio >= 1) {
    std::snprintf(text, sizeof text, "%.1fx real time", ratio);
  } else {
    std::snprintf(text, sizeof text, "%.2gx real time, slower than real time", ratio);
  }
  return text;
}

std::string millimetres(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g mm", 1e3 * metres);
  return text;
}

// The wall's three lines: the contact, passivity (theory, and what this run's energy did),
// stability (what this run's holds did, and the linearised loop).
void print_wall_report(const delta::LoadedConfig& config, const delta::ContactMetrics& c) {
  const delta::VirtualWall& wall = config.scenario.controller.wall;
  std::printf("  wall: %ld contact(s), %ld rebound(s), peak depth %s, peak force %.4g N\n", c.contacts, c.bounces,
              millimetres(c.peak_penetration_m).c_str(), c.peak_wall_force_N);
  const std::string net = c.generated_net_energy() ? "generated net energy" : "generated no net energy";
  if (c.passive) {
    std::printf("  passivity: K = %.4g N/m is %s Colgate's limit %.4g N/m here: %s; this run %s (%.3g J)\n",
                wall.stiffness_N_per_m, *c.passive ? "below" : "not below", c.colgate_stiffness_limit_N_per_m,
                *c.passive ? "passive" : "NOT passive", net.c_str(), c.energy_generated_J);
  } else {
    std::printf("  passivity: unknown (the wall's point is out of reach); this run %s (%.3g J)\n", net.c_str(),
                c.energy_generated_J);
  }
  const delta::HoldJudge::Verdict& hold = c.oscillation;
  std::string verdict = config.scenario.sensors.theta_noise_std > 0
                            ? "not judged (angle noise keeps the handle vibrating)"
                            : "not judged (no hold of the push long enough to show four swings)";
  if (hold.judged) {
    char rate[96] = "it no longer oscillates";
    if (!std::isnan(hold.decay_per_s)) std::snprintf(rate, sizeof rate, "its oscillation decays at %.3g/s", hold.decay_per_s);
    if (hold.stable) {
      verdict = std::string("stable (late in the hand's hold ") + rate + ")";
    } else if (hold.left_wall) {
      verdict = std::string("NOT stable (late in the hand's hold the handle still leaves the wall; ") + rate + ")";
    } else {
      verdict = std::string("NOT stable (late in the hand's hold ") + rate + ": not a decay)";
    }
  }
  std::string theory = "linearised: not known here";
  if (std::isfinite(c.predicted_decay_per_s)) {
    char text[160];
    if (std::isfinite(c.stability_limit_N_per_m)) {
      std::snprintf(text, sizeof text, "linearised: decays at %.3g/s, stable up to K = %.4g N/m", c.predicted_decay_per_s,
                    c.stability_limit_N_per_m);
    } else {
      std::snprintf(text, sizeof text, "linearised: decays at %.3g/s, stable for every K", c.predicted_decay_per_s);
    }
    theory = text;
  }
  std::printf("  stability: %s; %s\n", verdict.c_str(), theory.c_str());
}

void print_run_report(const delta::LoadedConfig& config, const delta::RunReport& report) {
  const delta::RunOutcome& outcome = report.outcome;
  const delta::TrackingMetrics& m = outcome.metrics;
  std::printf("delta-sim run: %s, %s simulated in %s wall (%s)\n", outcome.status(), duration_text(outcome.simulated_s).c_str(),
              duration_text(report.wall_time_s).c_str(),
              speed_text(report.wall_time_s > 0 ? outcome.simulated_s / report.wall_time_s : 0.0).c_str());
  const std::string settled =
      m.settled() ? "rms " + millimetres(m.settled_rms) + ", max " + millimetres(m.settled_max)
                  : "none (no sample reached it: settled_rms and settled_max are null)";
  std::printf("  tracking error |X - X_d|: rms %s, max %s; after t = %g s: %s\n", millimetres(m.rms).c_str(),
              millimetres(m.max).c_str(), config.scenario.settle_time_s, settled.c_str());
  std::printf("  peak |torque|: %.4g %.4g %.4g N*m\n", m.max_abs_torque[0], m.max_abs_torque[1],
              m.max_abs_torque[2]);
  if (config.scenario.controller.type == delta::ControllerType::virtual_wall) print_wall_report(config, outcome.contact);
  std::printf("  wrote %s, summary.json and config.json beside it\n", report.log_file.string().c_str());
}

int run_command(const RunOptions& options) {
  delta::install_interrupt_handlers();
  const delta::LoadedConfig config = delta::load_config(options.config, options.overrides);
  const std::filesystem::path directory = output_directory(options, config);
  if (const int signal = delta::interrupt_flag().load()) {
    std::fprintf(stderr, "delta-sim run: interrupted by %s before the run started; nothing written\n",
                 delta::signal_name(signal).c_str());
    return delta::kExitInterruptedBase + signal;
  }
  const auto start = std::chrono::steady_clock::now();
  auto last_report = start;
  const double duration = config.scenario.duration_s;
  auto progress = [&](double t) {
    if (options.quiet) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_report < std::chrono::seconds(1)) return;
    last_report = now;
    std::fprintf(stderr, "delta-sim run: t = %.1f of %.1f s (%.0f%%)\n", t, duration, 100.0 * t / duration);
  };
  delta::RunOutputOptions output;
  output.wait = options.wait ? delta::LockWait::wait : delta::LockWait::fail;
  output.stop = &delta::interrupt_flag();
  const delta::RunReport report = delta::run_to_directory(config, directory, progress, output);
  const delta::RunOutcome& outcome = report.outcome;
  if (!options.quiet) print_run_report(config, report);
  if (outcome.interrupted_by) {
    std::fprintf(stderr, "delta-sim run: %s (log and summary kept, status \"interrupted\")\n",
                 outcome.error.c_str());
    return delta::kExitInterruptedBase + outcome.interrupted_by;
  }
  if (!outcome.ok) {
    std::fprintf(stderr, "delta-sim run: the run failed: %s (log kept up to the failure)\n",
                 outcome.error.c_str());
    return delta::kExitRunFailed;
  }
  return delta::kExitOk;
}

struct IdentifyCliOptions {
  std::vector<std::string> logs;
  std::string config, validate, out, loss = "none";
  double from = std::numeric_limits<double>::quiet_NaN();
  double to = std::numeric_limits<double>::quiet_NaN();
  double coulomb_velocity = std::numeric_limits<double>::quiet_NaN();
  bool quiet = false;
  delta::IdentifyRequest request;
};

std::filesystem::path report_path(const IdentifyCliOptions& cli) {
  if (!cli.out.empty()) return cli.out;
  if (cli.logs.size() > 1) {
    throw delta::InputError("identify: " + std::to_string(cli.logs.size()) +
                            " logs are fitted together into one report: give --out REPORT.json");
  }
  const std::filesystem::path log(cli.logs.front());
  // log.csv and log.csv.gz both give log-identify.json.
  std::filesystem::path name = log.filename();
  if (name.extension() == ".gz") name = name.stem();
  return log.parent_path() / (name.stem().string() + "-identify.json");
}

int identify_command(IdentifyCliOptions& cli) {
  delta::IdentifyRequest& request = cli.request;
  request.log = cli.logs.front();
  request.pooled_with.assign(cli.logs.begin() + 1, cli.logs.end());
  if (!cli.config.empty()) request.config = cli.config;
  if (!cli.validate.empty()) request.validate = cli.validate;
  if (!std::isnan(cli.from)) request.read.from_s = cli.from;
  if (!std::isnan(cli.to)) request.read.to_s = cli.to;
  if (!std::isnan(cli.coulomb_velocity)) request.coulomb_velocity = cli.coulomb_velocity;
  request.options.loss = delta::parse_loss(cli.loss);
  const std::filesystem::path file = report_path(cli);
  std::vector<std::pair<std::filesystem::path, std::string>> inputs;
  for (const std::string& log : cli.logs) inputs.emplace_back(log, cli.logs.size() == 1 ? "the log" : "a log");
  if (!cli.validate.empty()) inputs.emplace_back(cli.validate, "the --validate log");
  if (!cli.config.empty()) inputs.emplace_back(cli.config, "the --config");
  delta::refuse_output_that_is_an_input(file, inputs);
  const delta::IdentifyOutcome outcome = delta::run_identification(request);
  for (const std::string& warning : outcome.warnings) std::fprintf(stderr, "delta-sim identify: warning: %s\n", warning.c_str());
  delta::write_file_in_locked_folder(file, outcome.report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  if (!cli.quiet) {
    std::fputs(delta::identify_summary_text(outcome).c_str(), stdout);
    std::printf("  wrote %s\n", file.string().c_str());
  }
  return delta::kExitOk;
}

struct SweepCliOptions {
  std::vector<std::string> inputs;  // the sweep file, or with --merge the folders to merge
  bool merge = false, quiet = false, wait = false;
  int jobs = 0;
  std::string shard = "0/1", out;
};

int sweep_command(const SweepCliOptions& cli) {
  delta::install_interrupt_handlers();
  const delta::LockWait wait = cli.wait ? delta::LockWait::wait : delta::LockWait::fail;
  if (cli.merge) {
    if (cli.out.empty()) throw delta::InputError("sweep --merge: --out DIR is required (where the merged results.csv goes)");
    std::vector<std::filesystem::path> folders(cli.inputs.begin(), cli.inputs.end());
    const delta::MergeOutcome merged = delta::merge_sweeps(folders, cli.out, wait);
    if (!cli.quiet) {
      std::printf("delta-sim sweep --merge: %zu folders, %zu points: %zu ok, %zu failed, %zu missing or unfinished\n"
                  "  results: %s\n",
                  folders.size(), merged.points, merged.ok, merged.failed, merged.other,
                  merged.results_file.string().c_str());
    }
    for (const std::string& line : merged.refused) std::fprintf(stderr, "delta-sim sweep --merge: not merged: %s\n", line.c_str());
    if (merged.refused_count > merged.refused.size()) {
      std::fprintf(stderr, "delta-sim sweep --merge: ... and %zu more run folders not merged\n", merged.refused_count - merged.refused.size());
    }
    if (merged.other > 0) {
      std::fprintf(stderr, "delta-sim sweep --merge: %zu of %zu points have no finished run in these folders "
                   "(status \"missing\" in results.csv)\n", merged.other, merged.points);
      return delta::kExitRunFailed;
    }
    return delta::kExitOk;
  }
  if (cli.inputs.size() != 1) {
    throw delta::InputError("sweep: expected one sweep file (or --merge DIR... --out DIR), got " +
                            std::to_string(cli.inputs.size()) + " arguments");
  }
  const delta::SweepDefinition sweep = delta::read_sweep(cli.inputs.front());
  delta::SweepOptions options;
  options.jobs = cli.jobs;
  options.shard = delta::parse_shard(cli.shard);
  options.out = !cli.out.empty() ? std::filesystem::path(cli.out)
                                 : std::filesystem::path("out") / std::filesystem::path(cli.inputs.front()).stem();
  options.quiet = cli.quiet;
  options.wait = wait;
  const delta::SweepOutcome outcome = delta::run_sweep(sweep, options);
  if (!cli.quiet) std::fputs(delta::sweep_summary_text(outcome).c_str(), stdout);
  if (outcome.interrupted_by) {
    std::fprintf(stderr, "delta-sim sweep: interrupted by %s; run the same command again to continue where it stopped\n",
                 delta::signal_name(outcome.interrupted_by).c_str());
    return delta::kExitRunFailed;
  }
  return delta::kExitOk;
}

struct ExciteCliOptions {
  std::string config, out, criterion = "cond";
  std::vector<std::string> overrides;
  bool quiet = false;
  delta::ExciteOptions options;
};

int excite_command(ExciteCliOptions& cli) {
  const delta::LoadedConfig config = delta::load_config(cli.config, cli.overrides);
  if (cli.criterion == "cond") {
    cli.options.criterion = delta::ExcitationCriterion::condition;
  } else if (cli.criterion == "logdet") {
    cli.options.criterion = delta::ExcitationCriterion::log_determinant;
  } else if (cli.criterion == "split") {
    cli.options.criterion = delta::ExcitationCriterion::split;
  } else {
    throw delta::InputError("excite: --criterion " + cli.criterion + ": expected cond, logdet or split");
  }
  const std::filesystem::path out = !cli.out.empty() ? std::filesystem::path(cli.out)
                                                     : std::filesystem::path("out") /
                                                           (std::filesystem::path(cli.config).stem().string() + "-excitation.json");
  delta::refuse_output_that_is_an_input(out, {{cli.config, "the config"}});
  if (!cli.quiet && isatty(STDERR_FILENO)) {
    cli.options.progress = [](int done, int all, double best) {
      std::fprintf(stderr, "\rdelta-sim excite: start %d of %d, best criterion %s   ", done, all,
                   std::isnan(best) ? "none within the limits yet" : delta::format_number(best, 4).c_str());
      if (done == all) std::fputc('\n', stderr);
    };
  }
  const delta::ExciteOutcome outcome = delta::excite(config, cli.options);
  std::filesystem::create_directories(out.parent_path().empty() ? std::filesystem::path(".") : out.parent_path());
  delta::write_file_atomically(out, outcome.config.dump(2) + "\n");
  if (!cli.quiet) {
    std::printf("delta-sim excite: %d harmonics, period %s s, %d starts (%d within the limits, %d at the best), %s s\n",
                cli.options.harmonics, delta::format_number(cli.options.period_s).c_str(), outcome.starts,
                outcome.feasible_starts, outcome.starts_at_best, delta::format_number(outcome.wall_time_s, 3).c_str());
    if (outcome.before) std::printf("  before (the config's trajectory): %s\n", delta::describe_excitation(*outcome.before).c_str());
    std::printf("  after: %s%s\n", delta::describe_excitation(outcome.after).c_str(),
                outcome.from_config ? " (from the config's own trajectory)" : "");
    const delta::ExcitationLimits& l = config.excitation;
    std::printf("  limits (config excitation): |dtheta| <= %s rad/s, |tau| <= %s N*m, cond J <= %s, theta in [%s, %s] deg%s\n",
                delta::format_number(l.max_joint_speed).c_str(), delta::format_number(l.max_torque).c_str(),
                delta::format_number(l.max_jacobian_condition).c_str(), delta::format_number(l.min_theta_deg).c_str(),
                delta::format_number(l.max_theta_deg).c_str(),
                l.max_regressor_condition < 1e6 ? (", regressor condition <= " + delta::format_number(l.max_regressor_condition)).c_str() : "");
    std::printf("  wrote %s (delta-sim run %s)\n", out.string().c_str(), out.string().c_str());
  }
  return delta::kExitOk;
}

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
                                                           (std::filesystem::path(cli.config).stem().string() + "-workspace");
  delta::install_interrupt_handlers();  // Ctrl-C: the staging folder goes, the previous map stays
  const delta::WorkspaceOutcome outcome = delta::map_workspace(config, cli.request, out);
  if (!cli.quiet) {
    std::printf("delta-sim workspace: %ld points, %ld reachable, %s s\n  wrote %s and %s\n", outcome.points, outcome.reachable,
                delta::format_number(outcome.wall_time_s, 3).c_str(), outcome.csv_file.string().c_str(),
                outcome.summary_file.string().c_str());
  }
  return delta::kExitOk;
}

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
  const delta::Scenario& scenario = config.scenario;
  delta::MujocoMechanism mechanism = scenario.plant.mujoco.value_or(delta::MujocoMechanism{
      scenario.plant.model.geometry, scenario.plant.model.gravity, config.plant_masses, config.plant_disk,
      scenario.plant.actuator, delta::MujocoSettings{}});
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
  if (options.out.empty() || options.out == "-") {
    std::fputs(xml.c_str(), stdout);
  } else {
    delta::refuse_output_that_is_an_input(options.out, {{options.config, "the config"}});
    delta::write_file_atomically(options.out, xml);
    std::fprintf(stderr, "delta-sim export-mjcf: wrote %s\n", options.out.c_str());
  }
  return delta::kExitOk;
}

struct ValidateOptions {
  std::string config;
  std::vector<std::string> overrides;
};

int validate_command(const ValidateOptions& options) {
  // A long trajectory takes a while to check tick by tick: say how far it is, on a terminal.
  const bool terminal = isatty(STDERR_FILENO) != 0;
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  auto progress = [&](double fraction) {
    const auto now = std::chrono::steady_clock::now();
    if (!terminal || now - last < std::chrono::seconds(1)) return;
    last = now;
    std::fprintf(stderr, "\rdelta-sim validate: checking the trajectory, %3.0f %% of the ticks", 100 * fraction);
  };
  const std::vector<std::string> problems = delta::config_problems(options.config, options.overrides, progress);
  if (terminal && last != start) std::fprintf(stderr, "\r%60s\r", "");
  for (const std::string& problem : problems) std::cerr << "delta-sim: " << problem << "\n";
  if (!problems.empty()) return delta::kExitBadInput;
  std::printf("%s: ok (schema, geometry, models, initial pose and every trajectory tick checked)\n",
              options.config.c_str());
  return delta::kExitOk;
}

}  // namespace

struct PlotCliOptions {
  std::vector<std::string> inputs;
  std::string out, format = "png", size, metric = "settled_max", x, y, log;
  bool quiet = false;
};

int plot_command(const PlotCliOptions& cli) {
  delta::PlotRequest request;
  request.inputs.assign(cli.inputs.begin(), cli.inputs.end());
  if (!cli.out.empty()) request.out = cli.out;
  request.style.format = delta::parse_image_format(cli.format);
  if (!cli.size.empty()) delta::parse_image_size(cli.size, request.style);
  request.sweep.metric = cli.metric;
  request.sweep.x = cli.x;
  request.sweep.y = cli.y;
  if (!cli.log.empty()) {
    if (cli.log != "x" && cli.log != "y" && cli.log != "xy") throw delta::InputError("--log " + cli.log + ": expected x, y or xy");
    request.sweep.log_x = cli.log.find('x') != std::string::npos;
    request.sweep.log_y = cli.log.find('y') != std::string::npos;
  }
  delta::install_interrupt_handlers();  // Ctrl-C ends gnuplot and removes the temporary folder
  const delta::PlotOutcome outcome = delta::run_plot(request);
  if (!cli.quiet) std::fputs(delta::plot_summary_text(outcome).c_str(), stdout);
  return delta::kExitOk;
}

int main(int argc, char** argv) {
  CLI::App app{
      "delta-sim: closed-loop simulation and identification of the cable-driven, horizontally\n"
      "mounted modified delta manipulator (SI units throughout).\n"
      "Exit codes: 0 ok, 1 the run failed after writing what it had (a sweep: it was interrupted),\n"
      "2 bad usage or input, 3 the outputs could not be written (disk full, permissions),\n"
      "130/143 a run stopped by SIGINT/SIGTERM after writing what it had.",
      "delta-sim"};  // the name in every usage line, however the program was started
  app.set_version_flag("--version", std::string("delta-sim ") + delta::kVersion);
  app.require_subcommand(1);

  RunOptions run;
  CLI::App* run_app = app.add_subcommand(
      "run", "Simulate a config: writes log.csv (one row per control tick; log.csv.gz with output.format \"csv.gz\"),\n"
             "summary.json and config.json (the resolved config).");
  run_app->add_option("CONFIG", run.config, "Config file (JSON), e.g. data/paper.json")->required();
  run_app->add_option("--set", run.overrides,
                      "Override a config value by dotted path, VALUE as JSON: --set controller.kp=2500 "
                      "--set controller.kd=[10,10,12] --set plant.model=lumped (repeatable)");
  run_app->add_option("--out", run.out,
                      "Output folder (default: output.directory from the config, else out/<config name>)")->check(kNotEmpty);
  run_app->add_flag("--quiet,-q", run.quiet, "Print nothing but errors");
  run_app->add_flag("--wait", run.wait,
                    "If another delta-sim is writing the same output folder, wait for it instead of "
                    "failing (exit 2)");

  IdentifyCliOptions identify;
  CLI::App* identify_app = app.add_subcommand(
      "identify",
      "Fit the lumped model's masses and inertias to a log (Ceres least squares) and test the\n"
      "paper's 2/3-1/3 rod split; writes a report JSON (docs/model.md §4, §5).");
  identify_app->add_option("LOG", identify.logs,
                           "Log CSV with a header (or the same gzip-compressed, log.csv.gz): needs t, theta1..3, "
                           "tau1..3; dtheta1..3 and ddtheta1..3 are used when present, else estimated. Several logs "
                           "of one mechanism: each is fitted alone and all together, and the report says whether "
                           "each split is the same on every log (give --out)")
      ->required();
  identify_app->add_option("--set", identify.request.overrides,
                           "Override a value of the --config by dotted path, as for run (repeatable): "
                           "the mechanism the log was made with");
  identify_app->add_option("--config", identify.config,
                           "Config of the mechanism (geometry, gravity, plant masses), needed for the split test: a "
                           "config, or a run's config.json or summary.json; default the run's config beside the log, "
                           "else the default mechanism of docs/model.md §1");
  identify_app->add_option("--validate", identify.validate,
                           "A second log, not used in the fit: report each model's torque error on it "
                           "(same window and differentiator)");
  identify_app->add_flag("--friction", identify.request.options.friction,
                         "Also fit viscous b_i and Coulomb f_c,i per joint");
  identify_app->add_option("--from", identify.from, "Use samples with t >= FROM [s] (skip a start-up transient)")->check(kFinite);
  identify_app->add_option("--to", identify.to, "Use samples with t <= TO [s]")->check(kFinite);
  identify_app->add_option("--split-tolerance", identify.request.options.split_tolerance,
                           "A split within max(1.96 sigma, TOL) of 2/3 is 'consistent'")
      ->check(kPositive)
      ->capture_default_str();
  identify_app->add_option("--loss", identify.loss,
                           "Robust loss per sample: none, huber:DELTA or cauchy:DELTA (DELTA in N*m); a robust loss holds every sample in memory (least squares streams the log)")
      ->capture_default_str();
  identify_app->add_option("--out", identify.out, "Report JSON (default: LOG's folder, <log name>-identify.json)")->check(kNotEmptyFile);
  identify_app->add_flag("--strict", identify.request.read.strict,
                         "Refuse (exit 2) a log whose dtheta/ddtheta columns disagree with the derivatives of its theta "
                         "(by default a warning, and the report's derivatives.check)");
  identify_app->add_flag("--estimate-derivatives", identify.request.read.estimate_derivatives,
                         "Estimate dtheta/ddtheta with the differentiator even if the log has them");
  identify_app->add_option("--sg-half-width", identify.request.read.differentiator.half_width,
                           "Savitzky-Golay half window M [samples] (window 2M+1); larger M = lower cut-off "
                           "(default: 40 ms of rows, M = 40 at 1 kHz, 20 at 500 Hz)")
      ->check(CLI::Range(1, 1000000));
  identify_app->add_option("--torque-hold", identify.request.read.torque_hold_s,
                           "How long each logged torque was applied [s] (the control period), at most two row spacings; "
                           "pairs the torque with estimated derivatives (default: the config's controller.period when it "
                           "states one, else one row spacing: a row per control tick)")
      ->check(kPositive);
  identify_app->add_option("--sg-order", identify.request.read.differentiator.order,
                           "Savitzky-Golay polynomial degree (2 to 10); higher = higher cut-off")
      ->capture_default_str();
  identify_app->add_option("--coulomb-velocity", identify.coulomb_velocity,
                           "omega_s [rad/s] of the Coulomb columns f_c tanh(dtheta/omega_s) "
                           "(default: the config's plant.actuator.coulomb_velocity, else 0.01)")
      ->check(kPositive);
  identify_app->add_flag("--quiet,-q", identify.quiet, "Print nothing but errors");

  ValidateOptions validate;
  CLI::App* validate_app = app.add_subcommand(
      "validate",
      "Check a config and change nothing: print every problem (JSON path, value, rule), one line\n"
      "each, then exit 2; or say ok. The same checks run before `run` starts.");
  validate_app->add_option("CONFIG", validate.config, "Config file (JSON)")->required();
  validate_app->add_option("--set", validate.overrides, "Override a value by dotted path, as for run (repeatable)");

  ExportOptions export_options;
  CLI::App* export_app = app.add_subcommand(
      "export-mjcf",
      "Write the config's mechanism as a MuJoCo model (MJCF): the bodies, joints and loop-closure\n"
      "constraints the mujoco plant simulates, with the config's initial state as keyframe \"initial\".\n"
      "Open it in MuJoCo's viewer (simulate FILE) to look at it.");
  export_app->add_option("CONFIG", export_options.config, "Config file (JSON)")->required();
  export_app->add_option("-o,--out", export_options.out, "MJCF file to write (default: standard output)")->check(kNotEmptyFile);
  export_app->add_option("--set", export_options.overrides, "Override a value by dotted path, as for run (repeatable)");

  ExciteCliOptions excite;
  CLI::App* excite_app = app.add_subcommand(
      "excite",
      "Design an excitation for identification: a joint-space Fourier trajectory that starts at rest at the\n"
      "config's initial pose and minimises the condition number of the lumped regressor (or maximises its\n"
      "log det, or narrows the rod-split estimates), within the config's excitation limits (joint speed, model\n"
      "torque, Jacobian condition, joint range). NLopt COBYLA from seeded starts. Writes the config with the new\n"
      "trajectory: run it, then identify.\n"
      "See docs/identification.md.");
  excite_app->add_option("CONFIG", excite.config, "Config file (JSON): the mechanism, the controller model, the initial pose, the limits")
      ->required();
  excite_app->add_option("--set", excite.overrides, "Override a value by dotted path, as for run (repeatable)");
  excite_app->add_option("--harmonics", excite.options.harmonics, "Harmonics of the Fourier series")->capture_default_str();
  excite_app->add_option("--period", excite.options.period_s, "Period of the series [s]")->capture_default_str()->check(kPositive);
  excite_app->add_option("--criterion", excite.criterion, "cond (condition number of the scaled regressor), logdet (log det of the information, D-optimal) or "
                         "split (the product of the split estimates' variances)")
      ->capture_default_str();
  excite_app->add_option("--seed", excite.options.seed, "Seed of the random starts")->capture_default_str();
  excite_app->add_option("--starts", excite.options.starts, "Random starts (plus the config's own Fourier trajectory)")
      ->capture_default_str();
  excite_app->add_option("--evaluations", excite.options.evaluations, "Criterion evaluations per start")->capture_default_str();
  excite_app->add_option("--out", excite.out, "The config to write (default: out/<config name>-excitation.json)")->check(kNotEmptyFile);
  excite_app->add_flag("--quiet,-q", excite.quiet, "Print nothing but errors");

  WorkspaceCliOptions workspace;
  CLI::App* workspace_app = app.add_subcommand(
      "workspace",
      "Map the workspace on a grid (the box the arms reach): reachability, singularity margins, Jacobian\n"
      "condition, the force the motors hold in every direction (needs plant.actuator.torque_limit), the mass the\n"
      "hand feels, position resolution and gravity torques; writes workspace.csv and workspace-summary.json.");
  workspace_app->add_option("CONFIG", workspace.config, "Config file (JSON)")->required();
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
  workspace_app->add_option("--jobs,-j", workspace.request.jobs, "Threads (default: one per core, at most 256)")
      ->check(kPositiveWhole);
  workspace_app->add_option("--out", workspace.out, "Output folder (default: out/<config name>-workspace)")->check(kNotEmpty);
  workspace_app->add_flag("--quiet,-q", workspace.quiet, "Print nothing but errors");

  SweepCliOptions sweep;
  CLI::App* sweep_app = app.add_subcommand(
      "sweep",
      "Run a study: a base config and parameters by dotted path (grid, zip or random), one folder\n"
      "per run (run-0007/summary.json) and results.csv, one row per run, valid at every moment.\n"
      "Every point is checked before the first run. Running it again skips complete runs whose\n"
      "config is unchanged, so an interrupted sweep continues where it stopped.\n"
      "Exit codes: 0 every run finished (ok or failed: see results.csv), 1 interrupted (or, with\n"
      "--merge, points missing), 2 bad input, 3 outputs could not be written.");
  sweep_app->add_option("SWEEP", sweep.inputs,
                        "Sweep file (JSON, schemas/sweep.schema.json); with --merge: the shards' folders")
      ->required();
  sweep_app->add_option("--jobs,-j", sweep.jobs, "Worker threads (default: one per core; never more than the points, nor 256)")
      ->check(kPositiveWhole);
  sweep_app->add_option("--shard", sweep.shard,
                        "K/N: run only the points i with i mod N = K (0 <= K < N), e.g. one Slurm array task "
                        "each; gather them with --merge")
      ->capture_default_str();
  sweep_app->add_option("--out", sweep.out, "Output folder (default: out/<sweep file name>)")->check(kNotEmpty);
  sweep_app->add_flag("--merge", sweep.merge,
                      "Gather the results of shards: delta-sim sweep --merge DIR... --out DIR");
  sweep_app->add_flag("--quiet,-q", sweep.quiet, "No progress and no closing line, only errors");
  sweep_app->add_flag("--wait", sweep.wait, "If another delta-sim holds the output folder, wait instead of failing");

  PlotCliOptions plot;
  CLI::App* plot_app = app.add_subcommand(
      "plot",
      "Draw figures with gnuplot (Debian: gnuplot-nox). What INPUT is decides what is drawn.\n"
      "A run's log.csv, its folder or its summary.json: the paper's Figs. 4-8 (x tracking, y-z path,\n"
      "Cartesian errors, joint angles and errors, joint torques); several runs overlay on the same axes.\n"
      "An identification report (identify --out): measured vs predicted torques, residuals, and the\n"
      "rod-split estimates against 2/3 and 1/2 (and the validation log's, if it has one).\n"
      "A sweep's results.csv or its folder: --metric against one swept parameter, or a heat map of two.\n"
      "Long logs are decimated for drawing (min and max of each bucket), and the figure says so.\n"
      "See docs/plotting.md.");
  plot_app->add_option("INPUT", plot.inputs, "log.csv | run folder | summary.json | report.json | results.csv | sweep folder")
      ->required();
  plot_app->add_option("--out", plot.out, "Folder for the images (default: the input's folder; required for several inputs)")
      ->check(kNotEmpty);
  plot_app->add_option("--format", plot.format, "png, svg or pdf")->capture_default_str();
  plot_app->add_option("--size", plot.size, "Image size WxH in pixels (pdf: 100 px per inch), default 1000x750");
  plot_app->add_option("--metric", plot.metric,
                       "Sweeps: the results.csv column to draw (rms, max, settled_rms, settled_max, "
                       "max_abs_torque_Nm1..3, wall_time_s)")
      ->capture_default_str();
  plot_app->add_option("--x", plot.x, "Sweeps: the swept parameter on the horizontal axis (default: the first)");
  plot_app->add_option("--y", plot.y, "Sweeps: a second swept parameter, for a heat map (default: the second, if any)");
  plot_app->add_option("--log", plot.log, "Sweeps: logarithmic axes, x, y (the metric) or xy");
  plot_app->add_flag("--quiet,-q", plot.quiet, "Print nothing but errors");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    if (error.get_exit_code() == 0) return app.exit(error);  // --help, --version
    // Point to the help of the subcommand the user was typing, if any.
    std::string help = "delta-sim --help";
    for (const CLI::App* sub : app.get_subcommands()) help = "delta-sim " + sub->get_name() + " --help";
    std::cerr << "delta-sim: " << error.what() << " (see " << help << ")\n";
    return delta::kExitBadInput;
  }

  try {
    int code = delta::kExitOk;
    if (run_app->parsed()) code = run_command(run);
    if (identify_app->parsed()) code = identify_command(identify);
    if (validate_app->parsed()) code = validate_command(validate);
    if (sweep_app->parsed()) code = sweep_command(sweep);
    if (export_app->parsed()) code = export_mjcf_command(export_options);
    if (excite_app->parsed()) code = excite_command(excite);
    if (workspace_app->parsed()) code = workspace_command(workspace);
    if (plot_app->parsed()) code = plot_command(plot);
    // What went to standard output must have arrived: a full or closed stdout is an error, not silence.
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
      std::fprintf(stderr, "delta-sim: standard output: cannot write: %s\n", std::strerror(errno));
      return code == delta::kExitOk ? delta::kExitIoError : code;
    }
    return code;
  } catch (const delta::InputProblems& error) {
    for (const std::string& problem : error.problems()) std::cerr << "delta-sim: " << delta::visible_text(problem) << "\n";
    return delta::kExitBadInput;
  } catch (const delta::InputError& error) {
    std::cerr << "delta-sim: " << delta::visible_text(error.what()) << "\n";
    return delta::kExitBadInput;
  } catch (const delta::IoError& error) {
    std::cerr << "delta-sim: " << delta::visible_text(error.what()) << (error.previous_outputs_unchanged() ? " (the previous outputs are unchanged)" : "") << "\n";
    return delta::kExitIoError;
  } catch (const delta::Interrupted& error) {
    std::cerr << "delta-sim: " << delta::visible_text(error.what()) << "\n";
    return delta::kExitInterruptedBase + error.signal_number();
  } catch (const std::filesystem::filesystem_error& error) {
    // A file-system call the code did not wrap: still the outputs' problem, with its path and reason.
    std::cerr << "delta-sim: " << delta::visible_text(error.path1().string()) << ": " << error.code().message() << "\n";
    return delta::kExitIoError;
  } catch (const std::bad_alloc&) {
    std::cerr << "delta-sim: out of memory: an input asks for more than this machine has (nothing more was written)\n";
    return delta::kExitRunFailed;
  } catch (const delta::RunError& error) {
    std::cerr << "delta-sim: " << delta::visible_text(error.what()) << "\n";
    return delta::kExitRunFailed;
  } catch (const std::exception& error) {
    std::cerr << "delta-sim: internal error: " << delta::visible_text(error.what()) << "\n";
    return delta::kExitRunFailed;
  }
  return delta::kExitOk;
}
