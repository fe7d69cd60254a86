#pragma once
// What the subcommands of delta-sim share: the option checks, readable durations, and the shape of
// a subcommand (its CLI11 options, and what to run when it is the one given).
#include <exception>
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace cli {

/// An output path given as "" is a slip (an unset shell variable), not the working folder.
extern const CLI::Validator kNotEmpty, kNotEmptyFile;
/// Numbers on the command line: finite, positive, >= 0, a whole number >= 1.
extern const CLI::Validator kFinite, kPositive, kNonNegative, kPositiveWhole;

/// "0.341 s", "20 s", "600 s (10 min)", "3600 s (1 h 0 min)".
std::string duration_text(double seconds);
/// "925x real time", "0.45x real time (slower than real time)".
std::string speed_text(double ratio);
/// "3.501 mm".
std::string millimetres(double metres);

/// A subcommand: its CLI11 app (options bound to storage the callback owns) and what it does,
/// returning the exit code.
struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Subcommand add_run(CLI::App& app);
Subcommand add_identify(CLI::App& app);
Subcommand add_validate(CLI::App& app);
Subcommand add_export_mjcf(CLI::App& app);
Subcommand add_excite(CLI::App& app);
Subcommand add_workspace(CLI::App& app);
Subcommand add_sweep(CLI::App& app);
Subcommand add_plot(CLI::App& app);

/// The message on stderr and the exit code for an exception a subcommand threw (docs: exit codes).
int report_failure(const std::exception_ptr& failure);

}  // namespace cli
