// `delta-sim run`: simulate a config and report the run on the console.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "delta/commands/config.hpp"
#include "delta/commands/run.hpp"
#include "delta/errors.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/loop/simulation.hpp"

namespace cli {

namespace {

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
  return std::filesystem::path("out") / input_stem(options.config);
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
  if (const auto& t = outcome.transmission) {
    std::printf("  cable: modes %.4g, %.4g, %.4g Hz at the start (%d RK4 substeps a tick), largest twist %.3g rad\n",
                t->natural_frequencies_hz[0], t->natural_frequencies_hz[1], t->natural_frequencies_hz[2], t->substeps,
                t->max_twist_rad);
    const delta::ContactMetrics& c = outcome.contact;
    if (std::isfinite(c.cable_stiffness_N_per_m)) {
      const bool motor = config.scenario.sensors.encoder_side == delta::EncoderSide::motor;
      std::printf("  cable at the wall: %.4g N/m along its normal; the hand feels K = %.4g N/m as %.4g N/m (%s)\n",
                  c.cable_stiffness_N_per_m, config.scenario.controller.wall.stiffness_N_per_m, c.felt_stiffness_N_per_m,
                  motor ? "read on the motor: the cable in series with the wall" : "read on the arm: the wall itself");
    }
    if (t->slip_time_s > 0) {
      std::printf("  warning: the cable slipped on the pinion from t = %.4g s, for %.4g s in all, by up to %.3g rad at the joint "
                  "(grip %.4g N*m: raise plant.transmission.pretension or wraps)\n",
                  t->first_slip_s, t->slip_time_s, t->max_slip_rad, t->grip_torque_Nm);
    }
  }
  std::printf("  wrote %s, summary.json and config.json beside it\n", report.log_file.string().c_str());
}

int run_command(const RunOptions& options) {
  delta::install_interrupt_handlers();
  const delta::LoadedConfig config = delta::load_config(options.config, options.overrides);
  print_warnings(config.warnings);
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

}  // namespace

Subcommand add_run(CLI::App& app) {
  const auto options = std::make_shared<RunOptions>();
  RunOptions& run = *options;
  CLI::App* run_app = app.add_subcommand(
      "run", "Simulate a config: writes log.csv (one row per control tick; log.csv.gz with output.format \"csv.gz\"),\n"
             "summary.json and config.json (the resolved config).");
  run_app->add_option("CONFIG", run.config, "Config file (JSON), e.g. data/paper.json; - reads it from standard input (file names in it are then relative to the working folder)")->required();
  run_app->add_option("--set", run.overrides,
                      "Override a config value by dotted path, VALUE as JSON: --set controller.kp=2500 "
                      "--set controller.kd=[10,10,12] --set plant.model=lumped (repeatable)");
  run_app->add_option("--out", run.out,
                      "Output folder (default: output.directory from the config, else out/<config name>, out/stdin for -)")
      ->check(kNotEmpty)
      ->check(folder_not_stream("log.csv, summary.json and config.json"));
  run_app->add_flag("--quiet,-q", run.quiet, "Print nothing but errors");
  run_app->add_flag("--wait", run.wait,
                    "If another delta-sim is writing the same output folder, wait for it instead of "
                    "failing (exit 2)");
  return {run_app, [options] { return run_command(*options); }};
}

}  // namespace cli
