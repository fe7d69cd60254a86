#pragma once
// Loading a run's config (docs/model.md §4): JSON → Scenario, with `--set` overrides, every value
// checked (type, range, unknown keys with "did you mean"), and the fully resolved config
// (defaults filled in) kept for summary.json.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "delta/loop/simulation.hpp"

namespace delta {

struct OutputSettings {
  std::optional<std::string> directory;  // output.directory (relative to the working directory)
  bool check_free_space = true;          // output.check_free_space
  int precision = 0;                     // output.precision: significant digits, 0 = shortest exact
  bool gzip = false;                     // output.format "csv.gz": the log is log.csv.gz
  std::vector<std::string> columns;      // output.columns: the log's columns, in order; empty: all
};

/// The columns output.columns "identify" keeps: what `identify` reads, derivatives included.
const std::vector<std::string>& identify_log_columns();

/// Limits a designed excitation keeps to (config `excitation`; `delta-sim excite`).
struct ExcitationLimits {
  double max_joint_speed = 3.0;         // |θ̇_i| [rad/s]
  double max_torque = 0.5;              // |τ_i| of the controller's model along the motion [N·m]
  double max_jacobian_condition = 3.5;  // cond(∂X/∂θ): away from serial and parallel singularities
  double min_theta_deg = -25.0, max_theta_deg = 80.0;  // joint range [deg]
  double max_regressor_condition = 1e6;  // of the column-scaled lumped regressor (criterion split)
};

struct LoadedConfig {
  Scenario scenario;
  OutputSettings output;
  ExcitationLimits excitation;
  MassProperties plant_masses;  // plant.masses, as resolved (identify's split test needs them)
  DiskOverrides plant_disk;     // plant.disk_centroid / disk_inertia, if given
  nlohmann::json resolved;  // the config as used, defaults included
  std::string source;       // the config file's name
  std::vector<std::filesystem::path> input_files;  // CSV files the config reads (trajectory, torques)
  std::vector<std::string> warnings;  // "SOURCE: key = value ...": likely unit slips (plausibility.hpp)
};

/// Deepest nesting of objects and arrays accepted in a JSON input (a config is 4 deep).
inline constexpr std::size_t kMaxJsonDepth = 64;

/// Parses a JSON file (a regular file of at most 64 MiB); InputError "FILE: malformed JSON at line
/// L, column C: ...", or for nesting deeper than kMaxJsonDepth, or a key given twice in an object.
nlohmann::json read_json_file(const std::filesystem::path& file);
/// The same for text already in memory; `source` names it in messages.
nlohmann::json parse_json_text(const std::string& text, const std::string& source);

/// Applies one "dotted.path=VALUE" override. VALUE is JSON (`2500`, `[1,2,3]`, `"rigid"`) or,
/// if it does not parse as JSON, a bare string. It is applied as a JSON Merge Patch (RFC 7396):
/// an object merges key by key into the object there, `null` removes the key (its default
/// applies), any other value (arrays included) replaces it; so does an object whose `type` is not
/// the `type` of the object there (`trajectory={"type":"hold",...}`). Missing intermediate objects are
/// created; whether the key is known is decided when the config is read.
void apply_override(nlohmann::json& document, const std::string& assignment);

/// Merges `value` at a dotted path ("controller.kp") as apply_override does (RFC 7396), creating
/// missing objects; InputError
/// starting with `where` when a part of the path is not an object.
void set_config_value(nlohmann::json& document, const std::string& path, const nlohmann::json& value,
                      const std::string& where);

/// Whether read_config validates the document against the config schema (every key, type and
/// range the schema states), or the caller has (a sweep's point, whose changed subtrees
/// SubtreeValidator found valid).
enum class SchemaCheck { whole, done_by_caller };

/// Reads a config document. Relative file names inside it resolve against `base_directory`.
LoadedConfig read_config(const nlohmann::json& document, const std::string& source,
                         const std::filesystem::path& base_directory, SchemaCheck schema = SchemaCheck::whole);

/// What a JSON document is when it is one of delta-sim's outputs rather than a config ("an
/// identification report (delta-sim identify --out)", "a sweep's manifest ...", "a workspace map's
/// summary ...", "a sweep file ...", "a run's summary.json"), else "". For messages that say what
/// was given and what is expected.
std::string other_delta_sim_file(const nlohmann::json& document);

/// other_delta_sim_file, or "a config (delta-sim run CONFIG)" for a document with a config's
/// top-level keys, or "": for messages about a file given where another kind was expected.
std::string delta_sim_file_kind(const nlohmann::json& document);

/// read_json_file + apply_override for each + read_config. The document is first validated
/// against schemas/config.schema.json: InputProblems lists every violation.
LoadedConfig load_config(const std::filesystem::path& file,
                         const std::vector<std::string>& overrides = {});

/// Everything wrong with a config (`delta-sim validate`): JSON syntax, every schema violation,
/// then the loader's checks (geometry, models), then the scenario's (initial pose, trajectory).
/// Each line names the file and the place. Empty when the config can run. `progress` gets the
/// fraction of the trajectory's ticks checked.
std::vector<std::string> config_problems(const std::filesystem::path& file,
                                         const std::vector<std::string>& overrides = {},
                                         const std::function<void(double)>& progress = {});

}  // namespace delta
