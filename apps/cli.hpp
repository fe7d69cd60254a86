#pragma once
// What the subcommands of delta-sim share: the option checks, readable durations, and the shape of
// a subcommand (its CLI11 options, and what to run when it is the one given).
#include <exception>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace delta {
struct PointMeasurement;
}

namespace cli {

/// An output path given as "" is a slip (an unset shell variable), not the working folder.
extern const CLI::Validator kNotEmpty, kNotEmptyFile;
/// Numbers on the command line: finite, positive, >= 0, a whole number >= 1.
extern const CLI::Validator kFinite, kPositive, kNonNegative, kPositiveWhole;

/// `-` on the command line is standard input or output where one stream makes sense (a config
/// read, a report or config written) and refused where it does not: these say why ("--out -: run
/// writes a folder (...), not one stream; give a folder name, ./- for one called -").
CLI::Validator folder_not_stream(const std::string& what_is_written);
CLI::Validator file_not_stream(const std::string& why);
/// The name default outputs take from an input: its stem, `stdin` for `-`.
std::string input_stem(const std::string& file);

/// The config's plausibility warnings on stderr ("delta-sim: warning: FILE: controller.period = 1 s
/// is far outside ..."), before any work.
void print_warnings(const std::vector<std::string>& warnings);

/// "0.341 s", "20 s", "600 s (10 min)", "3600 s (1 h 0 min)".
std::string duration_text(double seconds);
/// "925x real time", "0.45x real time (slower than real time)".
std::string speed_text(double ratio);
/// "3.501 mm".
std::string millimetres(double metres);

/// What a transparency sweep measures of each point, and its check of every point before the first
/// run: `delta-sim transparency`'s measurement (sweep, validate).
delta::PointMeasurement transparency_measurement();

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
Subcommand add_transparency(CLI::App& app);
Subcommand add_sweep(CLI::App& app);
Subcommand add_plot(CLI::App& app);

/// Before parsing: `delta-sim help [SUBCOMMAND]` prints that help (exit 0), and a first word that
/// is no subcommand (`delta-sim rn`, `delta-sim version`) is answered with the nearest one and the
/// list (exit 2). Otherwise nullopt: parse as usual.
std::optional<int> answer_help_or_unknown_subcommand(CLI::App& app, int argc, char** argv);

/// After a parse error: a line for each `--option` the subcommand does not have, with the nearest
/// it does have ("run: unknown option --outt (did you mean --out?)"); empty when none.
std::string unknown_option_hints(const CLI::App& subcommand, int argc, char** argv);

/// The message on stderr and the exit code for an exception a subcommand threw (docs: exit codes).
int report_failure(const std::exception_ptr& failure);

}  // namespace cli
