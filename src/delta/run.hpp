#pragma once
// `delta-sim run`: a loaded config → log.csv and summary.json in an output folder (SPEC §4).
#include <filesystem>
#include <functional>

#include <nlohmann/json.hpp>

#include "delta/config.hpp"
#include "delta/simulation.hpp"

namespace delta {

struct RunReport {
  RunOutcome outcome;
  double wall_time_s = 0;
  std::filesystem::path log_file, summary_file;
  nlohmann::json summary;
};

/// The summary.json document for a finished (or failed) run.
nlohmann::json make_summary(const LoadedConfig& config, const RunOutcome& outcome, double wall_time_s);

/// Checks the scenario (InputError before anything is written), creates `directory`, streams
/// the log to `directory/log.csv` and writes `directory/summary.json`, both through temporary
/// names. A run that fails midway still writes both; report.outcome.ok tells.
RunReport run_to_directory(const LoadedConfig& config, const std::filesystem::path& directory,
                           const std::function<void(double)>& progress = {});

}  // namespace delta
