#pragma once
// `delta-sim run`: a loaded config → log.csv and summary.json in an output folder (docs/model.md §4),
// written as a pair that stays whole (output_files.hpp): the folder holds the previous complete
// pair or the new one, never a mix, whatever fails or whoever else writes there.
#include <atomic>
#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "delta/commands/config.hpp"
#include "delta/io/output_files.hpp"
#include "delta/loop/simulation.hpp"

namespace delta {

struct RunOutputOptions {
  bool keep_log = true;                   // false: summary.json only (sweeps)
  LockWait wait = LockWait::fail;         // another process writing the same folder
  const std::atomic<int>* stop = nullptr;  // see simulate(); usually &interrupt_flag()
  bool scenario_checked = false;          // scenario_problems() already ran (a sweep checks first)
  bool refuse_link = false;               // a `directory` that is a symlink is refused, not followed (a sweep's run folders)
};

struct RunReport {
  RunOutcome outcome;
  double wall_time_s = 0;
  std::filesystem::path folder;        // absolute
  std::filesystem::path log_file;      // empty when the log is not kept
  std::filesystem::path summary_file;
  nlohmann::json summary;
};

/// A hash of everything that decides a run's result: the resolved config, the contents of the
/// files it reads (trajectory or torque CSV) and the program's version; 16 hex digits
/// (FNV-1a, 64 bits). Equal hashes: the same run. A sweep resumes by it.
std::string config_hash(const LoadedConfig& config);

/// The summary.json document for a finished, failed or interrupted run. `log` is the log's
/// digest when one was written (its row count, bytes and CRC-32 go into the summary).
nlohmann::json make_summary(const LoadedConfig& config, const RunOutcome& outcome, double wall_time_s,
                            const FileDigest* log, long log_rows);

/// Checks the scenario (InputError before anything is written), locks the folder (InputError
/// naming the holder if another process has it), streams the log and writes the summary into a
/// staging folder, and swaps the pair in. A run that fails midway or is interrupted still gets its
/// pair (report.outcome says how it ended). IoError (nothing changed) when writing fails.
RunReport run_to_directory(const LoadedConfig& config, const std::filesystem::path& directory,
                           const std::function<void(double)>& progress = {},
                           const RunOutputOptions& options = {});

/// The log's file name in a run's folder: log.csv, or log.csv.gz (output.format "csv.gz").
const char* log_file_name(const OutputSettings& output);
/// A run folder's log: log.csv, else log.csv.gz if only that exists (else log.csv, for the message).
std::filesystem::path run_log_in(const std::filesystem::path& folder);
/// True for log.csv and log.csv.gz, the names a run gives its log.
bool is_run_log_name(const std::filesystem::path& file);

/// Empty if the log in `folder` is the one its summary describes (bytes and CRC-32), else why not.
/// The run run_to_directory makes, without its files: the outcome and the summary it would write
/// (with no log). A results-only sweep's runs (their rows are their record). The scenario must be
/// checked already (options.scenario_checked), as a sweep checks every point first.
RunReport run_without_files(const LoadedConfig& config, const RunOutputOptions& options = {});

std::string log_mismatch(const std::filesystem::path& folder, const nlohmann::json& summary);

}  // namespace delta
