// delta-sim: the command line (docs/model.md §4). The wiring only: the version, the subcommands
// (each in its own *_subcommand.cpp: its options and the call into the library), and the exit
// codes: 0 ok, 1 the run failed (after writing what it had), 2 bad usage or input, 3 the outputs
// could not be written, 128 + signal a run stopped by a signal.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "delta/errors.hpp"
#include "delta/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "delta-sim: closed-loop simulation and identification of the cable-driven, horizontally\n"
      "mounted modified delta manipulator (SI units throughout).\n"
      "Exit codes: 0 ok, 1 the run failed after writing what it had (a sweep: it was interrupted),\n"
      "2 bad usage or input, 3 the outputs could not be written (disk full, permissions),\n"
      "130/143 a run stopped by SIGINT/SIGTERM after writing what it had.\n"
      "delta-sim help SUBCOMMAND: a subcommand's options; delta-sim help keys: every config key (for --set).",
      "delta-sim"};  // the name in every usage line, however the program was started
  app.set_version_flag("--version", std::string("delta-sim ") + delta::kVersion);
  app.require_subcommand(1);
  const std::vector<cli::Subcommand> subcommands{cli::add_run(app),       cli::add_identify(app),  cli::add_validate(app),
                                                 cli::add_export_mjcf(app), cli::add_excite(app), cli::add_workspace(app),
                                                 cli::add_sweep(app),     cli::add_plot(app),     cli::add_transparency(app)};
  if (const std::optional<int> answered = cli::answer_help_or_unknown_subcommand(app, argc, argv)) return *answered;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    if (error.get_exit_code() == 0) return app.exit(error);  // --help, --version
    // Point to the help of the subcommand the user was typing, if any, and to its nearest option.
    std::string help = "delta-sim --help";
    std::string hints;
    for (const CLI::App* sub : app.get_subcommands()) {
      help = "delta-sim " + sub->get_name() + " --help";
      hints = cli::unknown_option_hints(*sub, argc, argv);
    }
    if (!hints.empty() && dynamic_cast<const CLI::ExtrasError*>(&error)) {
      std::cerr << "delta-sim: " << hints.substr(0, hints.find('\n')) << "\n";  // the first; one line
      return delta::kExitBadInput;
    }
    std::cerr << "delta-sim: " << error.what() << " (see " << help << ")\n";
    return delta::kExitBadInput;
  }
  try {
    int code = delta::kExitOk;
    for (const cli::Subcommand& subcommand : subcommands) {
      if (subcommand.app->parsed()) code = subcommand.run();
    }
    // What went to standard output must have arrived: a full or closed stdout is an error, not silence.
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
      std::fprintf(stderr, "delta-sim: standard output: cannot write: %s\n", std::strerror(errno));
      return code == delta::kExitOk ? delta::kExitIoError : code;
    }
    return code;
  } catch (...) {
    return cli::report_failure(std::current_exception());
  }
}
