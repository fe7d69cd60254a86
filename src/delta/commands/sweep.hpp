#pragma once
// A sweep file (schemas/sweep.schema.json): a base config and parameters by dotted path, combined
// as a grid, side by side (zip) or drawn at random (uniform or Latin hypercube, seeded). This
// file turns it into points and points into configs; sweep_command runs them.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "delta/commands/config.hpp"
#include "delta/io/schemas.hpp"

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
  /// Validates a point's config by the subtrees the parameters change (the base is validated once).
  std::shared_ptr<const SubtreeValidator> point_schema;
};

/// Reads and checks a sweep file (its schema, then the rules the schema cannot say: steps needed
/// in grid/zip, lists equally long in zip, {from, to} only in random mode). InputError naming the
/// file and the JSON path.
SweepDefinition read_sweep(const std::filesystem::path& file);

/// The same from a `resolved` document (a manifest's), without re-reading the base file.
SweepDefinition sweep_from_resolved(const nlohmann::json& resolved, const std::string& source);

/// 16 hex digits naming the sweep: equal for the same base, parameters and mode.
std::string sweep_hash(const SweepDefinition& sweep);

/// The points of a sweep, each made when asked: points[i][p] is parameter p's value at point i.
/// Grid: the first parameter varies slowest; grid and zip points are computed from their index and
/// nothing is held per point. Random: the same seed gives the same points on every platform; the
/// design's unit coordinates are held, 8 bytes per parameter per point (48 MB for 10^6 points of 6
/// parameters; a Latin hypercube also needs 8 bytes per point while it is laid out). Interrupted
/// (errors.hpp) when SIGINT/SIGTERM arrives while a large design is laid out. The sweep must
/// outlive it.
class SweepPoints {
 public:
  explicit SweepPoints(const SweepDefinition& sweep);
  std::size_t size() const { return size_; }
  std::vector<nlohmann::json> operator[](std::size_t i) const;
  /// The bytes held for the design (random mode's coordinates).
  std::size_t bytes() const { return unit_.size() * sizeof(double); }

 private:
  const SweepDefinition* sweep_;
  std::size_t size_ = 0;
  std::vector<double> unit_;  // random: point i's coordinate d in [0, 1) at i * dimensions + d
};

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
