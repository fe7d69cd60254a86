// `delta-sim sweep`: run or merge a study.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "delta/design/transparency.hpp"
#include "delta/commands/sweep_command.hpp"
#include "delta/errors.hpp"
#include "delta/io/escape.hpp"
#include "delta/io/interrupt.hpp"

namespace cli {

// The measurement a transparency sweep makes of each point, as `delta-sim transparency` would.
delta::PointMeasurement transparency_measurement() {
  delta::PointMeasurement measurement;
  measurement.write = [](const delta::LoadedConfig& config, const nlohmann::json& request, const std::filesystem::path& folder,
                         const std::string& hash) {
    return delta::write_transparency(config, delta::transparency_request(request), folder, {}, {{"config_hash", hash}}).summary;
  };
  measurement.problems = [](const delta::LoadedConfig& config, const nlohmann::json& request) {
    return delta::transparency_problems(config, delta::transparency_request(request),
                                        {"transparency.amplitude", "transparency.free_amplitude", "transparency.band"});
  };
  return measurement;
}

namespace {

struct SweepCliOptions {
  std::vector<std::string> inputs;  // the sweep file, or with --merge the folders to merge
  bool merge = false, quiet = false, wait = false;
  int jobs = 0;
  std::string shard = "0/1", out;
  std::optional<std::string> point;  // given (even as ''), or not
};

int sweep_command(const SweepCliOptions& cli) {
  delta::install_interrupt_handlers();
  const delta::LockWait wait = cli.wait ? delta::LockWait::wait : delta::LockWait::fail;
  if (cli.merge && cli.point) throw delta::InputError("sweep: --point and --merge: give one of them");
  if (cli.merge) {
    if (cli.out.empty()) throw delta::InputError("sweep --merge: --out DIR is required (where the merged results.csv goes)");
    std::vector<std::filesystem::path> folders(cli.inputs.begin(), cli.inputs.end());
    const delta::MergeOutcome merged = delta::merge_sweeps(folders, cli.out, wait);
    if (!cli.quiet) {
      std::printf("delta-sim sweep --merge: %zu folders, %zu points: %zu ok, %zu failed, %zu missing or unfinished\n"
                  "  results: %s\n",
                  folders.size(), merged.points, merged.ok, merged.failed, merged.other,
                  merged.results_file.string().c_str());
    }
    for (const std::string& line : merged.refused) std::fprintf(stderr, "delta-sim sweep --merge: not merged: %s\n", delta::visible_text(line).c_str());
    if (merged.refused_count > merged.refused.size()) {
      std::fprintf(stderr, "delta-sim sweep --merge: ... and %zu more run folders not merged\n", merged.refused_count - merged.refused.size());
    }
    if (merged.other > 0) {
      std::fprintf(stderr, "delta-sim sweep --merge: %zu of %zu points have no finished run in these folders "
                   "(status \"missing\" in results.csv)\n", merged.other, merged.points);
      return delta::kExitRunFailed;
    }
    return delta::kExitOk;
  }
  if (cli.inputs.size() != 1) {
    throw delta::InputError("sweep: expected one sweep file (or --merge DIR... --out DIR), got " +
                            std::to_string(cli.inputs.size()) + " arguments");
  }
  const delta::SweepDefinition sweep = delta::read_sweep(cli.inputs.front());
  if (cli.point) {  // one point alone, into its own folder
    if (cli.out.empty()) throw delta::InputError("sweep --point: --out DIR is required (the run's folder)");
    if (cli.shard != "0/1") throw delta::InputError("sweep --point: runs one point; it does not go with --shard");
    const delta::PointOutcome point =
        delta::run_sweep_point(sweep, delta::parse_point_index(*cli.point), cli.out, transparency_measurement(), wait);
    if (!cli.quiet) std::printf("delta-sim sweep --point: %s %s, in %s\n", point.run.c_str(), point.status.c_str(), point.folder.string().c_str());
    return point.status == "ok" ? delta::kExitOk : delta::kExitRunFailed;
  }
  delta::SweepOptions options;
  options.jobs = cli.jobs;
  options.shard = delta::parse_shard(cli.shard);
  options.out = !cli.out.empty() ? std::filesystem::path(cli.out)
                                 : std::filesystem::path("out") / std::filesystem::path(cli.inputs.front()).stem();
  options.quiet = cli.quiet;
  options.wait = wait;
  options.measure = transparency_measurement();
  const delta::SweepOutcome outcome = delta::run_sweep(sweep, options);
  if (!cli.quiet) std::fputs(delta::sweep_summary_text(outcome).c_str(), stdout);
  if (outcome.interrupted_by) {
    std::fprintf(stderr, "delta-sim sweep: interrupted by %s; run the same command again to continue where it stopped\n",
                 delta::signal_name(outcome.interrupted_by).c_str());
    return delta::kExitRunFailed;
  }
  return delta::kExitOk;
}

}  // namespace

Subcommand add_sweep(CLI::App& app) {
  const auto options = std::make_shared<SweepCliOptions>();
  SweepCliOptions& sweep = *options;
  CLI::App* sweep_app = app.add_subcommand(
      "sweep",
      "Run a study: a base config and parameters by dotted path (grid, zip or random), one folder\n"
      "per run (run-0007/summary.json) and results.csv, one row per run, valid at every moment.\n"
      "\"keep_runs\": false in the sweep file keeps results only: no folder for a run that ends ok\n"
      "(its row states its config_hash); --point N --out DIR runs one point alone, as the sweep would.\n"
      "Every point is checked before the first run (delta-sim validate SWEEP.json checks them and\n"
      "runs nothing). Running it again skips complete runs whose config is unchanged, so an\n"
      "interrupted sweep continues where it stopped.\n"
      "Exit codes: 0 every run finished (ok or failed: see results.csv), 1 interrupted (or, with\n"
      "--merge, points missing), 2 bad input, 3 outputs could not be written.");
  sweep_app->add_option("SWEEP", sweep.inputs,
                        "Sweep file (JSON, schemas/sweep.schema.json); with --merge: the shards' folders")
      ->required()
      ->check(file_not_stream("a sweep file is read by name (its base config is found relative to it, and a resumed sweep reads it again)"));
  sweep_app->add_option("--jobs,-j", sweep.jobs, "Worker threads (default: one per CPU this process may use: its affinity mask, e.g. a Slurm step's allocation or taskset, and its cgroup CPU quota; never more than the points, nor 256)")
      ->check(kPositiveWhole);
  sweep_app->add_option("--shard", sweep.shard,
                        "K/N: run only the points i with i mod N = K (0 <= K < N), e.g. one Slurm array task "
                        "each; gather them with --merge")
      ->capture_default_str();
  sweep_app->add_option("--out", sweep.out, "Output folder (default: out/<sweep file name>)")
      ->check(kNotEmpty)
      ->check(folder_not_stream("a folder per run and results.csv"));
  sweep_app->add_option("--point", sweep.point,
                        "N or run-000N: run that one point alone into --out DIR, as the sweep writes its run folder "
                        "(to look at or reproduce one point)");
  sweep_app->add_flag("--merge", sweep.merge,
                      "Gather the results of shards: delta-sim sweep --merge DIR... --out DIR");
  sweep_app->add_flag("--quiet,-q", sweep.quiet, "No progress and no closing line, only errors");
  sweep_app->add_flag("--wait", sweep.wait, "If another delta-sim holds the output folder, wait instead of failing");
  return {sweep_app, [options] { return sweep_command(*options); }};
}

}  // namespace cli
