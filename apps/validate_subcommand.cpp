// `delta-sim validate`: check a config and change nothing.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "delta/commands/config.hpp"
#include "delta/commands/identify_command.hpp"
#include "delta/commands/sweep_command.hpp"
#include "delta/errors.hpp"
#include "delta/io/escape.hpp"
#include "delta/io/input_files.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/loop/simulation.hpp"

namespace cli {

namespace {

struct ValidateOptions {
  std::string config;
  std::vector<std::string> overrides;
};

int validate_command(const ValidateOptions& options) {
  delta::install_stop_at_once_handlers("validate");  // it writes nothing: Ctrl-C stops it at once
  if (options.config != "-" && options.overrides.empty() &&
      delta::other_delta_sim_file(delta::read_json_file(options.config)).starts_with("a recording map")) {
    delta::read_recording_map(options.config);  // InputError or InputProblems, as for identify
    std::printf("%s: ok (a recording map for identify --recording: schema and values checked)\n",
                delta::input_name(options.config).c_str());
    return delta::kExitOk;
  }
  if (options.config != "-" && delta::other_delta_sim_file(delta::read_json_file(options.config)).starts_with("a sweep file")) {
    if (!options.overrides.empty()) {
      throw delta::InputError("--set: applies to a config; a sweep file's values are its base's and its parameters'");
    }
    const std::size_t points = delta::check_sweep(delta::read_sweep(options.config), 0, false, transparency_measurement());
    std::printf("%s: ok (a sweep of %zu point%s: each point's schema, geometry, models, initial pose and every "
                "trajectory tick checked)\n",
                delta::input_name(options.config).c_str(), points, points == 1 ? "" : "s");
    return delta::kExitOk;
  }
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
  print_warnings(delta::load_config(options.config, options.overrides).warnings);  // it loads: checked above
  std::printf("%s: ok (schema, geometry, models, initial pose and every trajectory tick checked)\n",
              delta::input_name(options.config).c_str());
  return delta::kExitOk;
}

}  // namespace

Subcommand add_validate(CLI::App& app) {
  const auto options = std::make_shared<ValidateOptions>();
  ValidateOptions& validate = *options;
  CLI::App* validate_app = app.add_subcommand(
      "validate",
      "Check a config and change nothing: print every problem (JSON path, value, rule), one line\n"
      "each, then exit 2; or say ok. The same checks run before `run` starts. A recording map\n"
      "(identify --recording MAP.json) is checked the same way, and so is a sweep file: each of\n"
      "its points, as `sweep` checks them before its first run.");
  validate_app->add_option("CONFIG", validate.config, "Config file (JSON), a recording map or a sweep file; - reads a config from standard input")->required();
  validate_app->add_option("--set", validate.overrides, "Override a value by dotted path, as for run (repeatable)");
  return {validate_app, [options] { return validate_command(*options); }};
}

}  // namespace cli
