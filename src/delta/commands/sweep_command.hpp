#pragma once
// `delta-sim sweep`: runs a sweep's points on worker threads, one folder per run (run-0007/ with
// its summary.json, and log.csv when keep_logs), and keeps results.csv (one row per point) valid
// at every moment; resumes by config hash; `--shard K/N` and `--merge` split it over machines.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "delta/io/output_files.hpp"
#include "delta/commands/config.hpp"
#include "delta/commands/sweep.hpp"
#include "delta/io/threads.hpp"

namespace delta {

/// How a sweep with a `transparency` request measures one point. The command line supplies it
/// (design/transparency.hpp: the measurement stands above the commands).
struct PointMeasurement {
  /// Measures into `folder`, writing its transparency.csv and transparency-summary.json (stating
  /// `hash` as its config_hash), and returns that summary.
  std::function<nlohmann::json(const LoadedConfig& config, const nlohmann::json& request, const std::filesystem::path& folder,
                               const std::string& hash)>
      write;
  /// What keeps the request from being measured on a point's config (a probe out of reach), each
  /// a line; the sweep's check of every point asks it before the first run.
  std::function<std::vector<std::string>(const LoadedConfig& config, const nlohmann::json& request)> problems;
  explicit operator bool() const { return static_cast<bool>(write); }
};

struct SweepOptions {
  PointMeasurement measure;  // needed by a sweep with `transparency`
  int jobs = 0;  // worker threads; 0: one per core
  Shard shard;
  std::filesystem::path out;  // the sweep's folder
  bool quiet = false;         // no progress on stderr
  LockWait wait = LockWait::fail;
};

struct SweepOutcome {
  std::size_t points = 0;   // this shard's
  std::size_t skipped = 0;  // complete from an earlier invocation, not run again
  std::size_t ok = 0, failed = 0, interrupted = 0, pending = 0;  // every point of the shard
  int interrupted_by = 0;                                          // a signal stopped the sweep
  double wall_time_s = 0;
  std::filesystem::path results_file;
};

/// The columns of results.csv: run, status, each swept path, the metrics, error.
std::vector<std::string> results_columns(const SweepDefinition& sweep);

/// Checks every point of the shard first (InputProblems, one line per bad point naming it and the
/// key; nothing run), locks the folder, skips points whose summary is complete with the same
/// config hash, runs the rest. IoError when outputs cannot be written (the sweep stops); Interrupted
/// when SIGINT/SIGTERM arrives before the first run (while the points are laid out or checked).
SweepOutcome run_sweep(const SweepDefinition& sweep, const SweepOptions& options);

/// Checks every point of a sweep as a sweep does before its first run, and runs nothing: the
/// number of points, or InputProblems (one line per bad point, at most 20, and a count). The points
/// are made and checked a block at a time on `jobs` threads (0: one per core): memory does not grow
/// with their number (a random design's coordinates aside: SweepPoints).
std::size_t check_sweep(const SweepDefinition& sweep, int jobs, bool quiet, const PointMeasurement& measure = {});

struct MergeOutcome {
  std::size_t points = 0, ok = 0, failed = 0, other = 0;  // other: missing, pending, interrupted
  std::size_t refused_count = 0;      // run folders not merged: links, or another point's config_hash
  std::vector<std::string> refused;   // the first 20 of them, each "<folder>: <why>"
  std::filesystem::path results_file;
};

/// Gathers the results of shards (each folder a `sweep --shard` output of the same sweep) into
/// `out`/results.csv, one row per point of the sweep; points no folder completed are "missing".
/// The manifests are checked like sweep files and must name the same sweep. A run folder counts
/// only if it is a real folder (symlinks are not followed) whose summary states its point's
/// config_hash (rebuilt from the manifest). Results only: the shards must state the same program
/// version and input files (contents' digests); a shard's row counts if it names a point and its
/// values are that point's (the hashes were checked when it ran), and a failed run's folder must
/// state its row's hash. Streams: memory does not grow with the points (a random design's
/// coordinates aside), and the output appears whole or not at all.
MergeOutcome merge_sweeps(const std::vector<std::filesystem::path>& folders, const std::filesystem::path& out,
                          LockWait wait);

struct PointOutcome {
  std::string run;     // its name in the sweep, "run-0007"
  std::string status;  // "ok", "failed", "interrupted"
  std::filesystem::path folder;
};

/// Point `index` (0-based, as results.csv's run-K numbers it) of a sweep, run alone into `out` as
/// the sweep writes its run folder: the same config, config_hash, summary and (with keep_logs)
/// log; only the timings differ. InputError when the sweep has no such point or it is invalid.
PointOutcome run_sweep_point(const SweepDefinition& sweep, std::size_t index, const std::filesystem::path& out,
                             const PointMeasurement& measure, LockWait wait);

/// "7" or "run-0007" as a point index; InputError otherwise.
std::size_t parse_point_index(const std::string& text);

/// The console's closing line for a sweep.
std::string sweep_summary_text(const SweepOutcome& outcome);

}  // namespace delta
