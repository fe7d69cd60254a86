// `delta-sim excite`: design an identification excitation.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "delta/commands/config.hpp"
#include "delta/design/excite.hpp"
#include "delta/errors.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/io/output_files.hpp"

namespace cli {

namespace {

struct ExciteCliOptions {
  std::string config, out, criterion = "cond";
  std::vector<std::string> overrides;
  bool quiet = false;
  delta::ExciteOptions options;
};

int excite_command(ExciteCliOptions& cli) {
  delta::install_stop_at_once_handlers("excite");  // Ctrl-C during the search: stop now
  const delta::LoadedConfig config = delta::load_config(cli.config, cli.overrides);
  print_warnings(config.warnings);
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
                                                           (input_stem(cli.config) + "-excitation.json");
  delta::refuse_output_that_is_an_input(out, {{cli.config, "the config"}});
  if (!cli.quiet && isatty(STDERR_FILENO)) {
    cli.options.progress = [](int done, int all, double best) {
      std::fprintf(stderr, "\rdelta-sim excite: start %d of %d, best criterion %s   ", done, all,
                   std::isnan(best) ? "none within the limits yet" : delta::format_number(best, 4).c_str());
      if (done == all) std::fputc('\n', stderr);
    };
  }
  const delta::ExciteOutcome outcome = delta::excite(config, cli.options);
  delta::install_interrupt_handlers();  // from here a signal waits: the config is written whole
  const bool to_stdout = cli.out == "-";  // the config on stdout, the report on stderr
  if (to_stdout) {
    std::fputs((outcome.config.dump(2) + "\n").c_str(), stdout);
  } else {
    std::filesystem::create_directories(out.parent_path().empty() ? std::filesystem::path(".") : out.parent_path());
    delta::write_file_atomically(out, outcome.config.dump(2) + "\n");
  }
  FILE* report = to_stdout ? stderr : stdout;
  if (!cli.quiet) {
    std::fprintf(report, "delta-sim excite: %d harmonics, period %s s, %d starts (%d within the limits, %d at the best), %s s\n",
                cli.options.harmonics, delta::format_number(cli.options.period_s).c_str(), outcome.starts,
                outcome.feasible_starts, outcome.starts_at_best, delta::format_number(outcome.wall_time_s, 3).c_str());
    if (outcome.before) std::fprintf(report, "  before (the config's trajectory): %s\n", delta::describe_excitation(*outcome.before).c_str());
    std::fprintf(report, "  after: %s%s\n", delta::describe_excitation(outcome.after).c_str(),
                outcome.from_config ? " (from the config's own trajectory)" : "");
    const delta::ExcitationLimits& l = config.excitation;
    std::fprintf(report, "  limits (config excitation): |dtheta| <= %s rad/s, |tau| <= %s N*m, cond J <= %s, theta in [%s, %s] deg%s\n",
                delta::format_number(l.max_joint_speed).c_str(), delta::format_number(l.max_torque).c_str(),
                delta::format_number(l.max_jacobian_condition).c_str(), delta::format_number(l.min_theta_deg).c_str(),
                delta::format_number(l.max_theta_deg).c_str(),
                l.max_regressor_condition < 1e6 ? (", regressor condition <= " + delta::format_number(l.max_regressor_condition)).c_str() : "");
    if (!to_stdout) std::fprintf(report, "  wrote %s (delta-sim run %s)\n", out.string().c_str(), out.string().c_str());
  }
  return delta::kExitOk;
}

}  // namespace

Subcommand add_excite(CLI::App& app) {
  const auto options = std::make_shared<ExciteCliOptions>();
  ExciteCliOptions& excite = *options;
  CLI::App* excite_app = app.add_subcommand(
      "excite",
      "Design an excitation for identification: a joint-space Fourier trajectory that starts at rest at the\n"
      "config's initial pose and minimises the condition number of the lumped regressor (or maximises its\n"
      "log det, or narrows the rod-split estimates), within the config's excitation limits (joint speed, model\n"
      "torque, Jacobian condition, joint range). NLopt COBYLA from seeded starts. Writes the config with the new\n"
      "trajectory: run it, then identify.\n"
      "See docs/identification.md.");
  excite_app->add_option("CONFIG", excite.config, "Config file (JSON): the mechanism, the controller model, the initial pose, the limits; - reads it from standard input")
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
  excite_app->add_option("--out", excite.out, "The config to write (default: out/<config name>-excitation.json); - writes it to standard output (the report then goes to standard error)")->check(kNotEmptyFile);
  excite_app->add_flag("--quiet,-q", excite.quiet, "Print nothing but errors");
  return {excite_app, [options] { return excite_command(*options); }};
}

}  // namespace cli
