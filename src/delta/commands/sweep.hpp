#pragma once
// A sweep file (schemas/sweep.schema.json): a base config and parameters by dotted path, combined
// as a grid, side by side (zip) or drawn at random (uniform or Latin hypercube, seeded). This
// file turns it into points and points into configs; sweep_command runs them.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "delta/commands/config.hpp"

namespace delta {

enum class SweepMode { grid, zip, random };

struct SweepParameter {
  std::string path;                    // dotted config path, as for --set
  std::vector<nlohmann::json> values;  // grid and zip: the values, in order
  double from = 0, to = 0;             // random: the interval drawn from
};

struct SweepDefinition {
  std::string source;                    // the sweep file, for messages
  std::filesystem::path base_directory;  // the base config's relative file names resolve here
  nlohmann::json base;                   // the base config document
  SweepMode mode = SweepMode::grid;
  std::vector<SweepParameter> parameters;  // in the file's order
  long samples = 0;                        // random mode
  std::uint64_t seed = 1;
  bool latin_hypercube = false;
  bool keep_logs = false;
  bool keep_runs = true;  // false: results only, no folder for a run that ends ok (its row holds its config_hash)
  /// The sweep file's `transparency` request (null: each point is run): each point is measured
  /// by SweepOptions::measure instead (docs/studies.md).
  nlohmann::json transparency;
  /// The sweep with its base inlined and its parameters in order: what a sweep's folder records
  /// (sweep-manifest.json) so that `--merge` can rebuild the points; its hash names the sweep.
  nlohmann::json resolved;
};

/// Reads and checks a sweep file (its schema, then the rules the schema cannot say: steps needed
/// in grid/zip, lists equally long in zip, {from, to} only in random mode). InputError naming the
/// file and the JSON path.
SweepDefinition read_sweep(const std::filesystem::path& file);

/// The same from a `resolved` document (a manifest's), without re-reading the base file.
SweepDefinition sweep_from_resolved(const nlohmann::json& resolved, const std::string& source);

/// 16 hex digits naming the sweep: equal for the same base, parameters and mode.
std::string sweep_hash(const SweepDefinition& sweep);

/// Every point: points[i][p] is parameter p's value at point i. Grid: the first parameter varies
/// slowest. Random: the same seed gives the same points on every platform. Interrupted (errors.hpp)
/// when SIGINT/SIGTERM arrives while a large sweep is laid out.
std::vector<std::vector<nlohmann::json>> sweep_points(const SweepDefinition& sweep);

/// "run-0007": the point's folder name (at least 4 digits, more if the sweep needs them).
std::string run_name(std::size_t index, std::size_t total);

/// "controller.kp=1900, plant.masses.long_rod=0.03"
std::string describe_point(const SweepDefinition& sweep, const std::vector<nlohmann::json>& values);

/// The config of one point: the base with the values set, loaded and checked like `run`'s
/// (with `check_scenario`, also the initial pose and every trajectory tick: scenario_problems).
/// Messages start with "<sweep file> run-0007 [controller.kp=...]".
LoadedConfig load_point(const SweepDefinition& sweep, std::size_t index, std::size_t total,
                        const std::vector<nlohmann::json>& values, bool check_scenario = true);

/// `--shard K/N`: this process runs the points i with i mod N = K (0 <= K < N).
struct Shard {
  long index = 0, count = 1;
  bool contains(std::size_t point) const { return static_cast<long>(point % static_cast<std::size_t>(count)) == index; }
};
/// Parses "K/N"; InputError "--shard X: expected K/N with 0 <= K < N".
Shard parse_shard(const std::string& text);

}  // namespace delta
