// `delta-sim identify`: fit the lumped model to logs and test the rod split.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "delta/commands/identify_command.hpp"
#include "delta/errors.hpp"
#include "delta/io/output_files.hpp"
#include "delta/io/escape.hpp"
#include "delta/io/interrupt.hpp"

namespace cli {

namespace {

struct IdentifyCliOptions {
  std::vector<std::string> logs;
  std::string config, validate, out, recording, loss = "none";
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
  delta::install_stop_at_once_handlers("identify");  // Ctrl-C while reading and fitting: stop now
  // A run's folder or summary.json stands for its log; a folder for its config.
  for (std::string& log : cli.logs) log = delta::identify_log_file(log).string();
  if (!cli.validate.empty()) cli.validate = delta::identify_log_file(cli.validate).string();
  if (!cli.config.empty()) cli.config = delta::identify_config_file(cli.config).string();
  {  // standard input is one stream: one of the inputs may be it
    std::vector<std::string> from_stdin;
    for (const std::string& log : cli.logs) {
      if (log == "-") from_stdin.push_back("LOG");
    }
    if (cli.config == "-") from_stdin.push_back("--config");
    if (cli.recording == "-") from_stdin.push_back("--recording");
    if (cli.validate == "-") from_stdin.push_back("--validate");
    if (from_stdin.size() > 1) {
      std::string names;
      for (std::size_t i = 0; i < from_stdin.size(); ++i) names += (i == 0 ? "" : i + 1 == from_stdin.size() ? " and " : ", ") + from_stdin[i];
      throw delta::InputError("identify: " + names + (from_stdin.size() == 2 ? " are both" : " are all") + " - (standard input), which is one stream: give at most one of them as -, "
                              "the others as files");
    }
  }
  delta::IdentifyRequest& request = cli.request;
  request.log = cli.logs.front();
  request.pooled_with.assign(cli.logs.begin() + 1, cli.logs.end());
  if (!cli.config.empty()) request.config = cli.config;
  if (!cli.recording.empty()) {
    request.read.recording = std::make_shared<const delta::RecordingMap>(delta::read_recording_map(cli.recording));
  }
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
  for (const std::string& warning : outcome.warnings) std::fprintf(stderr, "delta-sim identify: warning: %s\n", delta::visible_text(warning).c_str());
  const std::string report = outcome.report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  delta::install_interrupt_handlers();  // from here a signal waits: the report is written whole
  if (file == "-") {  // the report on stdout, the summary on stderr
    std::fputs(report.c_str(), stdout);
    if (!cli.quiet) std::fputs(delta::identify_summary_text(outcome).c_str(), stderr);
    return delta::kExitOk;
  }
  delta::write_file_in_locked_folder(file, report);
  if (!cli.quiet) {
    std::fputs(delta::identify_summary_text(outcome).c_str(), stdout);
    std::printf("  wrote %s\n", file.string().c_str());
  }
  return delta::kExitOk;
}

}  // namespace

Subcommand add_identify(CLI::App& app) {
  const auto options = std::make_shared<IdentifyCliOptions>();
  IdentifyCliOptions& identify = *options;
  CLI::App* identify_app = app.add_subcommand(
      "identify",
      "Fit the lumped model's masses and inertias to a log (Ceres least squares) and test the\n"
      "paper's 2/3-1/3 rod split; writes a report JSON (docs/model.md §4, §5).");
  identify_app->add_option("LOG", identify.logs,
                           "Log CSV with a header (or the same gzip-compressed, log.csv.gz), or a run's folder or summary.json "
                           "(its log): needs t, theta1..3, tau1..3 (with --recording, the map's columns); "
                           "dtheta1..3 and ddtheta1..3 are used when present, else estimated (the stamps may jitter "
                           "about one period; a dropped row is a gap, and the log is differentiated between gaps). Several logs "
                           "of one mechanism: each is fitted alone and all together, and the report says whether "
                           "each split is the same on every log (give --out)")
      ->required()
      ->check(file_not_stream("identify reads a log by name, more than once, and finds the run's config beside it; "
                              "save the stream to a file first (a .csv.gz is read as it is)"));
  identify_app->add_option("--set", identify.request.overrides,
                           "Override a value of the --config by dotted path, as for run (repeatable): "
                           "the mechanism the log was made with");
  identify_app->add_option("--config", identify.config,
                           "Config of the mechanism (geometry, gravity, plant masses), needed for the split test: a "
                           "config, or a run's folder, config.json or summary.json; - reads it from standard input; "
                           "default the run's config beside the log (config.json, else summary.json); with neither, identify "
                           "refuses unless --default-mechanism");
  identify_app->add_option("--validate", identify.validate,
                           "A second log, not used in the fit: report each model's torque error on it "
                           "(same window and differentiator)")
      ->check(file_not_stream("the --validate log is read by name; save the stream to a file first"));
  identify_app->add_option("--recording", identify.recording,
                           "MAP.json: the logs are recordings in a lab's own columns and units (time in s/ms/us or a "
                           "rate, angles in rad/deg/motor-side encoder counts, torques in N*m/mN*m/motor current), "
                           "converted by the map (docs/formats.md, \"Recording maps\"; walk-through: docs/identification.md, \"Identifying "
                           "your own device\")")
      ->check(kNotEmptyFile);
  identify_app->add_flag("--default-mechanism", identify.request.default_mechanism,
                         "With no --config and no run's config beside the log, fit against the default device of "
                         "docs/model.md §1 (without it, identify refuses: an answer needs the device's mechanism)");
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
  identify_app->add_option("--out", identify.out, "Report JSON (default: LOG's folder, <log name>-identify.json); - writes it to standard output (the summary then goes to standard error)")->check(kNotEmptyFile);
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
  return {identify_app, [options] { return identify_command(*options); }};
}

}  // namespace cli
