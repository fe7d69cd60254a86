#include "delta/commands/sweep_command.hpp"

#include <unistd.h>

#include <algorithm>
#include <map>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <mutex>
#include <memory>
#include <set>
#include <optional>
#include <thread>

#include "delta/errors.hpp"
#include "delta/io/hash.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/io/csv.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/commands/run.hpp"
#include "delta/version.hpp"

namespace delta {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

constexpr const char* kResultsName = "results.csv";
constexpr const char* kManifestName = "sweep-manifest.json";
constexpr int kStopRequested = -1;  // the stop flag's value when the sweep itself stops (I/O failure)

// ---- results.csv ------------------------------------------------------------------------------

// A value as results.csv holds it, before quoting: empty for null, a string as it is, else JSON.
std::string cell_text(const Json& value) {
  return value.is_null() ? "" : value.is_string() ? value.get<std::string>() : value.dump(-1, ' ', false, Json::error_handler_t::replace);
}

std::string csv_cell(const Json& value) {
  std::string text = cell_text(value);
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

// The contact metrics (docs/haptics.md) a sweep of a wall or a hand adds to results.csv; the
// yes-or-no ones as 1/0, an unknown one empty.
constexpr const char* kContactMetrics[] = {
    "energy_generated_J", "generated_net_energy",    "passive",         "colgate_stiffness_limit_N_per_m",
    "stable",             "oscillation_decay_per_s", "stability_limit_N_per_m", "bounces",
    "peak_penetration_m", "peak_wall_force_N"};

// A sweep whose base config renders a wall or has a hand.
bool sweep_has_contact(const SweepDefinition& sweep) {
  const Json& base = sweep.base;
  const bool wall = base.contains("controller") && base["controller"].is_object() &&
                    base["controller"].value("type", "") == "virtual_wall";
  const bool hand = base.contains("plant") && base["plant"].is_object() && base["plant"].contains("hand");
  return wall || hand;
}

std::string csv_line(const std::vector<Json>& cells) {
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) line += (i ? "," : "") + csv_cell(cells[i]);
  return line;
}

// What a row holds beyond the swept values: a run's metrics (with the contact's), or a
// transparency measurement's numbers per axis.
struct RowShape {
  bool contact = false;
  const Json* transparency = nullptr;  // the sweep's request, when it measures transparency
};

RowShape row_shape(const SweepDefinition& sweep) {
  return {sweep_has_contact(sweep), sweep.transparency.is_null() ? nullptr : &sweep.transparency};
}

// The per-axis keys of transparency-summary.json a row takes (with `uncompensated_` before them
// from its `uncompensated` block when the request compares).
constexpr const char* kTransparencyMetrics[] = {"felt_mass_kg", "felt_friction_N", "max_error_db_to_10hz", "max_error_deg_to_10hz"};

std::vector<std::string> transparency_columns(const Json& request) {
  std::vector<std::string> columns;
  for (const char* prefix : {"", "uncompensated_"}) {
    if (*prefix && !request["compare"].get<bool>()) break;
    for (const char* key : kTransparencyMetrics) {
      for (const Json& axis : request["axes"]) columns.push_back(prefix + std::string(key) + "_" + axis.get<std::string>());
    }
  }
  return columns;
}

// The summary file a point's folder holds.
const char* point_summary_name(const SweepDefinition& sweep) {
  return sweep.transparency.is_null() ? "summary.json" : "transparency-summary.json";
}

// One row: run, status, the swept values as given, the metrics (empty when undefined), error.
std::string results_line(const std::string& run, const std::string& status, const std::vector<Json>& values,
                         const Json* summary, const std::string& error, const RowShape& shape) {
  std::vector<Json> cells{run, status};
  cells.insert(cells.end(), values.begin(), values.end());
  const Json null;
  auto at = [&](const Json& object, const char* key) -> const Json& {
    return object.is_object() && object.contains(key) ? object[key] : null;
  };
  if (shape.transparency) {
    const Json& request = *shape.transparency;
    for (const char* block : {"", "uncompensated"}) {
      if (*block && !request["compare"].get<bool>()) break;
      const Json& numbers = summary ? (*block ? at(*summary, block) : *summary) : null;
      for (const char* key : kTransparencyMetrics) {
        const Json& per_axis = at(numbers, key);
        for (std::size_t a = 0; a < request["axes"].size(); ++a) cells.push_back(per_axis.is_array() && a < per_axis.size() ? per_axis[a] : null);
      }
    }
    cells.push_back(summary ? at(*summary, "wall_time_s") : null);
    cells.push_back(error.empty() && summary && at(*summary, "failures").is_array() && !at(*summary, "failures").empty()
                        ? at(*summary, "failures")[0]
                        : Json(error));
    return csv_line(cells);
  }
  const bool contact = shape.contact;
  const Json& tracking = summary ? at(*summary, "tracking_error_m") : null;
  for (const char* key : {"rms", "max", "settled_rms", "settled_max"}) cells.push_back(at(tracking, key));  // the *_m columns
  const Json& torque = summary ? at(*summary, "max_abs_torque_Nm") : null;
  for (std::size_t i = 0; i < 3; ++i) cells.push_back(torque.is_array() && torque.size() == 3 ? torque[i] : null);
  if (contact) {
    const Json& metrics = summary ? at(*summary, "contact") : null;
    for (const char* key : kContactMetrics) {
      const Json& value = at(metrics, key);
      cells.push_back(value.is_boolean() ? Json(value.get<bool>() ? 1 : 0) : value);
    }
  }
  cells.push_back(summary ? at(*summary, "wall_time_s") : null);
  cells.push_back(error.empty() && summary ? at(*summary, "error") : Json(error));
  return csv_line(cells);
}

// A results-only sweep's row also states its point's config_hash (its last column).
std::string with_hash(std::string line, const SweepDefinition& sweep, const std::string& hash) {
  return sweep.keep_runs ? line : line + "," + hash;
}

// "run-0007" of a sweep of `total` points as its index, if it is one (as run_name writes it).
std::optional<std::size_t> point_of_run(const std::string& name, std::size_t total) {
  if (name.rfind("run-", 0) != 0 || name.size() > 24 || name.find_first_not_of("0123456789", 4) != std::string::npos || name.size() == 4) {
    return std::nullopt;
  }
  const std::size_t index = static_cast<std::size_t>(std::stoull(name.substr(4)));
  if (index >= total || run_name(index, total) != name) return std::nullopt;
  return index;
}

// The rows of an earlier results.csv of a results-only sweep (from an earlier invocation, or a
// shard's for --merge), read alongside the points in order and in constant memory: a sweep writes
// its rows in point order, so a row out of that order, or not naming a point, is passed over. A
// file that is missing, has other columns (another sweep's) or turns out malformed gives no (more)
// rows: those points are run again, or missing from a merge.
class RecordedRows {
 public:
  RecordedRows(const fs::path& file, const std::vector<std::string>& columns, std::size_t total) : total_(total) {
    std::error_code error;
    if (columns.empty() || columns.back() != "config_hash" || !fs::is_regular_file(file, error)) return;
    try {
      reader_ = std::make_unique<CsvRecordReader>(file);
      if (reader_->header() != columns) {
        problem_ = header_problem(reader_->header(), columns);
        reader_.reset();
      }
    } catch (const std::exception& error) {  // unreadable: its points run again
      problem_ = error.what();
      reader_.reset();
    }
  }

  /// Why the file's rows are not read (a header that is not the sweep's, an unreadable file), or "".
  const std::string& problem() const { return problem_; }

  /// Point i's row (fields as read), if the file has one; i must increase from call to call.
  const std::vector<std::string>* find(std::size_t i) {
    while (reader_ && (!head_ || *head_ < i)) advance();
    return reader_ && head_ && *head_ == i ? &fields_ : nullptr;
  }

 private:
  void advance() {
    head_.reset();
    try {
      if (!reader_->next(fields_)) {
        reader_.reset();
        return;
      }
    } catch (const std::exception&) {  // malformed from here on: the rest run again
      reader_.reset();
      return;
    }
    const std::optional<std::size_t> index = point_of_run(fields_[0], total_);
    if (index && (!last_ || *index > *last_)) head_ = last_ = index;
  }

  // "its header lacks the column rms_m (header: run,status,...)", or has one more, or another order.
  static std::string header_problem(const std::vector<std::string>& header, const std::vector<std::string>& columns) {
    std::string shown;
    for (std::size_t c = 0; c < header.size(); ++c) shown += (c ? "," : "") + header[c];
    shown = shown_text(shown, 200);
    for (const std::string& column : columns) {
      if (std::find(header.begin(), header.end(), column) == header.end()) {
        return "its header lacks the column " + column + " (header: " + shown + ")";
      }
    }
    for (const std::string& column : header) {
      if (std::find(columns.begin(), columns.end(), column) == columns.end()) {
        return "its header has a column the sweep does not write, " + shown_text(column, 40) + " (header: " + shown + ")";
      }
    }
    return "its header's columns are not in the sweep's order (header: " + shown + ")";
  }

  std::string problem_;
  std::size_t total_;
  std::unique_ptr<CsvRecordReader> reader_;
  std::vector<std::string> fields_;
  std::optional<std::size_t> head_, last_;  // the point of fields_ (when it names one in order), the last such
};

// A recorded row as a results.csv line.
std::string recorded_line(const std::vector<std::string>& fields) { return csv_line(std::vector<Json>(fields.begin(), fields.end())); }

// The header line of results.csv.
std::string header_line(const std::vector<std::string>& columns) {
  std::string text;
  for (std::size_t i = 0; i < columns.size(); ++i) text += (i ? "," : "") + csv_cell(columns[i]);
  return text + "\n";
}

// A run folder's summary if that run is complete (ok or failed, same config hash, its log intact
// when logs are kept); else nothing, and the point is run (again).
std::optional<Json> complete_summary(const fs::path& folder, const std::string& hash, bool keep_logs,
                                     const char* summary_name = "summary.json") {
  std::error_code error;
  if (!fs::is_regular_file(folder / summary_name, error)) return std::nullopt;
  try {
    Json summary = read_json_file(folder / summary_name);
    const std::string status = summary.value("status", "");
    if (status != "ok" && status != "failed") return std::nullopt;
    if (summary.value("config_hash", "") != hash) return std::nullopt;
    if (keep_logs && summary.contains("log") && !log_mismatch(folder, summary).empty()) return std::nullopt;
    return summary;
  } catch (const std::exception&) {  // unreadable or malformed: run it again
    return std::nullopt;
  }
}

// ---- progress ---------------------------------------------------------------------------------

class Progress {
 public:
  Progress(bool quiet, std::size_t total, const char* command = "sweep")
      : quiet_(quiet), terminal_(isatty(STDERR_FILENO) == 1), total_(total), command_(command) {}

  void update(std::size_t done, std::size_t failed, std::size_t running, std::size_t ran, double elapsed_s,
              bool final = false) {
    if (quiet_) return;
    const auto now = Clock::now();
    const auto interval = terminal_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(5000);
    if (!final && now - last_ < interval) return;
    last_ = now;
    const std::size_t remaining = total_ - done;
    std::string eta = "--";
    if (ran > 0 && remaining > 0) eta = duration_text(elapsed_s / static_cast<double>(ran) * static_cast<double>(remaining));
    if (remaining == 0) eta = "0:00";
    char line[256];
    if (terminal_) {
      constexpr int kWidth = 28;
      const int filled = total_ ? static_cast<int>(kWidth * done / total_) : kWidth;
      std::snprintf(line, sizeof line, "\rdelta-sim sweep [%s%s] %zu/%zu done, %zu failed, %zu running, ETA %s  ",
                    std::string(static_cast<std::size_t>(filled), '#').c_str(),
                    std::string(static_cast<std::size_t>(kWidth - filled), '-').c_str(), done, total_, failed, running,
                    eta.c_str());
      std::fputs(line, stderr);
      if (final) std::fputs("\n", stderr);
    } else {
      std::snprintf(line, sizeof line, "delta-sim sweep: %zu/%zu runs done, %zu failed, %zu running, ETA %s\n", done,
                    total_, failed, running, eta.c_str());
      std::fputs(line, stderr);
    }
    std::fflush(stderr);
  }

  void message(const std::string& text) const {
    if (!quiet_) std::fprintf(stderr, "delta-sim %s: %s\n", command_, text.c_str());
  }

  /// While a large shard's points are checked: how many are, on a terminal (the line is cleared
  /// at the end), else a line every 5 s.
  void checking(std::size_t done, std::size_t total) const {
    if (quiet_ || total < 200) return;
    const auto now = Clock::now();
    if (done >= total) {
      if (terminal_ && check_shown_) std::fprintf(stderr, "\r%70s\r", "");
      return;
    }
    const auto interval = terminal_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(5000);
    if (now - last_check_ < interval) return;
    last_check_ = now;
    check_shown_ = true;
    std::fprintf(stderr, terminal_ ? "\rdelta-sim %s: checking configs, %zu of %zu  " : "delta-sim %s: checked %zu of %zu configs\n",
                 command_, done, total);
    std::fflush(stderr);
  }

 private:
  static std::string duration_text(double seconds) {
    const long s = std::lround(seconds);
    char text[32];
    if (s >= 3600) {
      std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
    } else {
      std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
    }
    return text;
  }
  bool quiet_, terminal_;
  std::size_t total_;
  const char* command_;  // "sweep", "validate": the lines' prefix
  Clock::time_point last_ = Clock::now();  // the first line after one interval, not at once
  mutable Clock::time_point last_check_ = Clock::now();
  mutable bool check_shown_ = false;
};

// ---- the sweep's state while it runs -------------------------------------------------------------

struct Tally {
  std::size_t ok = 0, failed = 0, interrupted = 0, pending = 0;
  void count(const std::string& status) {
    if (status == "ok") ++ok;
    else if (status == "failed") ++failed;
    else if (status == "interrupted") ++interrupted;
    else ++pending;
  }
};

// The config_hash a point's summary states. A measurement's is the config's and the request's, so
// that a new request measures again; InputError when the point cannot be measured.
std::string point_hash(const SweepDefinition& sweep, const LoadedConfig& config) {
  if (sweep.transparency.is_null()) return config_hash(config);
  const Scenario& scenario = config.scenario;
  if (scenario.controller.type != ControllerType::impedance || !scenario.plant.hand) {
    throw InputError(config.source + ": transparency measures the impedance controller with a hand "
                                     "(controller.type \"impedance\" and plant.hand)");
  }
  return Fnv1a().add(config_hash(config)).add(sweep.transparency.dump()).hex();
}

// What keeps a transparency sweep's point from being measured (a probe out of reach, a band past
// Nyquist), each line naming the point as the check does: "SWEEP run-K [values]: ...".
std::vector<std::string> measurement_problems(const SweepDefinition& sweep, const LoadedConfig& config, const std::vector<Json>& values,
                                              const PointMeasurement& measure) {
  if (sweep.transparency.is_null() || !measure.problems) return {};
  std::vector<std::string> problems = measure.problems(config, sweep.transparency);
  const std::string where = config.source + " [" + describe_point(sweep, values) + "]: ";
  for (std::string& line : problems) line = where + line;
  return problems;
}

// The points of a shard: i = first, first + step, ... below total, numbered k = 0, 1, ...
struct ShardPoints {
  std::size_t first = 0, step = 1, count = 0, total = 0;
  static ShardPoints of(const Shard& shard, std::size_t total) {
    const auto first = static_cast<std::size_t>(shard.index), step = static_cast<std::size_t>(shard.count);
    return {first, step, first < total ? (total - first + step - 1) / step : 0, total};
  }
  std::size_t at(std::size_t k) const { return first + k * step; }
};

// What the check of a shard keeps: each point's config_hash (8 bytes a point), and the input files
// its points read, with their contents' digests (a results-only shard's manifest states them).
struct CheckedPoints {
  explicit CheckedPoints(ShardPoints points) : set(points) {}
  ShardPoints set;
  std::vector<std::uint64_t> hashes;  // of point set.at(k)
  std::set<fs::path> input_files;
};

// Bad points' lines as a check finds them, in point order: the first 20 bad points, a problem
// every point shares (a misspelt parameter) once with a count (lines are grouped by what follows
// the point's "SWEEP run-K [values]: " prefix), then "<sweep>: B of N points <consequence>".
class PointProblems {
 public:
  void add(const std::vector<std::string>& point_problems) {
    if (point_problems.empty()) return;
    ++bad_;
    bool shown = false, repeated = false;
    for (const std::string& line : point_problems) {
      const std::size_t prefix = line.find("]: ");
      const std::string reason = prefix == std::string::npos ? line : line.substr(prefix + 3);
      if (const auto seen = line_of_reason_.find(reason); seen != line_of_reason_.end()) {
        ++repeats_[seen->second];
        repeated = true;
      } else if (bad_shown_ < kShown) {
        line_of_reason_.emplace(reason, lines_.size());
        lines_.push_back(line);
        repeats_.push_back(0);
        shown = true;
      }
    }
    bad_shown_ += shown ? 1 : 0;
    unshown_ += shown || repeated ? 0 : 1;
  }

  /// InputProblems if any point was bad.
  void throw_if_any(const std::string& source, std::size_t points, const std::string& consequence) {
    if (bad_ == 0) return;
    for (std::size_t k = 0; k < lines_.size(); ++k) {
      if (repeats_[k] > 0) lines_[k] += " (and the same at " + std::to_string(repeats_[k]) + " more point" + (repeats_[k] == 1 ? "" : "s") + ")";
    }
    if (unshown_ > 0) lines_.push_back("... and " + std::to_string(unshown_) + " more bad points");
    lines_.push_back(source + ": " + std::to_string(bad_) + " of " + std::to_string(points) + " points " + consequence);
    throw InputProblems(std::move(lines_));
  }

 private:
  static constexpr std::size_t kShown = 20;
  std::vector<std::string> lines_;
  std::vector<std::size_t> repeats_;  // per line: how many more points said the same
  std::map<std::string, std::size_t> line_of_reason_;
  std::size_t bad_ = 0, bad_shown_ = 0, unshown_ = 0;
};

/// Loads each point of `set` as `run` loads a config (with `check_scenario`, every tick checked
/// too) on `jobs` threads, a block at a time, so that nothing is held per point but what `keep`
/// keeps: keep(k, hash, input files) is called in point order for each good point. InputProblems
/// (PointProblems) when a point is bad; Interrupted on SIGINT/SIGTERM (nothing written yet).
using KeepPoint = std::function<void(std::size_t k, std::uint64_t hash, const std::vector<fs::path>& input_files)>;
void check_each(const SweepDefinition& sweep, const SweepPoints& points, const ShardPoints& set, int jobs,
                bool check_scenario, const std::string& consequence, const Progress& progress, const PointMeasurement& measure,
                const KeepPoint& keep) {
  constexpr std::size_t kBlock = 2048;
  const std::size_t block = std::min(kBlock, set.count);
  std::vector<std::uint64_t> hashes(block);
  std::vector<std::vector<fs::path>> inputs(block);
  std::vector<std::vector<std::string>> problems(block);
  PointProblems found;
  for (std::size_t begin = 0; begin < set.count; begin += kBlock) {
    const std::size_t n = std::min(kBlock, set.count - begin);
    parallel_for(n, jobs, [&](std::size_t b) {
      const std::size_t i = set.at(begin + b);
      problems[b].clear();
      try {
        const LoadedConfig config = load_point(sweep, i, points.size(), points[i], check_scenario);
        if (keep) {  // a check alone (validate) needs no hash
          hashes[b] = *Fnv1a::hash_value(point_hash(sweep, config));
          inputs[b] = config.input_files;
        } else if (!sweep.transparency.is_null()) {
          point_hash(sweep, config);  // it refuses a point transparency cannot measure
        }
        problems[b] = measurement_problems(sweep, config, points[i], measure);
      } catch (const InputProblems& error) {
        problems[b] = error.problems();
      } catch (const Interrupted&) {
        // The flag stays set: parallel_for stops and the caller says what was not done.
      } catch (const std::exception& error) {
        problems[b] = {error.what()};
      }
    });
    throw_if_interrupted("sweep, while checking the points");  // nothing written yet
    for (std::size_t b = 0; b < n; ++b) {
      found.add(problems[b]);
      if (problems[b].empty() && keep) keep(begin + b, hashes[b], inputs[b]);
    }
    progress.checking(begin + n, set.count);
  }
  found.throw_if_any(sweep.source, set.count, consequence);
}

CheckedPoints check_points(const SweepDefinition& sweep, const SweepPoints& points, const Shard& shard, int jobs,
                           const Progress& progress, const PointMeasurement& measure) {
  CheckedPoints checked(ShardPoints::of(shard, points.size()));
  if (checked.set.count >= 200) progress.message("checking " + std::to_string(checked.set.count) + " configs");
  checked.hashes.reserve(checked.set.count);
  check_each(sweep, points, checked.set, jobs, true, "cannot run; nothing was run", progress, measure,
             [&](std::size_t, std::uint64_t hash, const std::vector<fs::path>& input_files) {
               checked.hashes.push_back(hash);
               checked.input_files.insert(input_files.begin(), input_files.end());
             });
  return checked;
}

// A run folder's summary for the merge: nothing if there is none (or it is unfinished, half-written,
// foreign), and `refused` says why a folder that is there does not count: a symlink (not followed),
// or a config_hash other than its point's (the folder of another sweep, or another point).
std::optional<Json> merged_summary(const fs::path& run_folder, const std::string& hash, std::string& refused,
                                   const std::string& summary_name) {
  std::error_code error;
  const fs::file_status folder_status = fs::symlink_status(run_folder, error);
  if (!fs::exists(folder_status)) return std::nullopt;
  if (fs::is_symlink(folder_status)) {
    refused = "a symbolic link; links are not followed";
    return std::nullopt;
  }
  if (!fs::is_directory(folder_status)) return std::nullopt;
  const fs::path file = run_folder / summary_name;
  const fs::file_status file_status = fs::symlink_status(file, error);
  if (fs::is_symlink(file_status)) {
    refused = summary_name + " is a symbolic link; links are not followed";
    return std::nullopt;
  }
  if (!fs::is_regular_file(file_status)) return std::nullopt;
  Json summary;
  try {
    summary = read_json_file(file);
  } catch (const InputError&) {  // a half-written or foreign file: not a result
    return std::nullopt;
  }
  if (!summary.is_object()) return std::nullopt;
  const Json stated = summary.value("config_hash", Json());
  if (stated != hash) {
    refused = "its config_hash " + (stated.is_string() ? stated.get<std::string>() : stated.dump()) + " is not its point's " +
              hash + " (a run of another sweep or point)";
    return std::nullopt;
  }
  return summary;
}

// The shard's points that have an entry in the sweep's folder (a run folder from an earlier
// invocation: every one in folder mode, a failed run's results only), in point order, read from
// one listing of the folder rather than a look per point. A sweep's folder holds its own files: a
// run folder that is a symbolic link would send a run's outputs elsewhere, so the sweep refuses to
// start (InputProblems, one line each).
std::vector<std::size_t> run_folders_in(const fs::path& folder, const ShardPoints& set) {
  std::vector<std::size_t> present, bad;
  std::error_code error;
  for (fs::directory_iterator entry(folder, error), end; !error && entry != end; entry.increment(error)) {
    const std::optional<std::size_t> point = point_of_run(entry->path().filename().string(), set.total);
    if (!point || *point < set.first || (*point - set.first) % set.step != 0) continue;
    const fs::file_status status = fs::symlink_status(entry->path(), error);
    if (fs::is_symlink(status) || !fs::is_directory(status)) bad.push_back(*point);
    present.push_back(*point);
    error.clear();
  }
  if (error) throw IoError(system_reason(folder.string() + ": cannot list the folder", error.value()));
  std::sort(present.begin(), present.end());
  if (bad.empty()) return present;
  std::sort(bad.begin(), bad.end());
  std::vector<std::string> lines;
  for (std::size_t b = 0; b < bad.size() && b < 20; ++b) {
    const fs::path run_folder = folder / run_name(bad[b], set.total);
    lines.push_back(run_folder.string() + (fs::is_symlink(fs::symlink_status(run_folder, error)) ? ": is a symbolic link" : ": is not a folder") +
                    "; a sweep writes its runs into folders of its own and follows no links (remove it)");
  }
  if (bad.size() > 20) lines.push_back("... and " + std::to_string(bad.size() - 20) + " more");
  throw InputProblems(std::move(lines));
}

Json manifest(const SweepDefinition& sweep, std::size_t points, const Shard& shard) {
  return {{"sweep_file", sweep.source},
          {"sweep_hash", sweep_hash(sweep)},
          {"points", points},
          {"shard", {{"index", shard.index}, {"count", shard.count}}},
          {"definition", sweep.resolved},
          {"version", kVersion}};
}

// The input files a shard's points read, with their contents' digests: what a results-only
// shard's manifest states, so that --merge can tell shards that ran with other inputs apart
// without loading every point again.
Json input_digests(const std::set<fs::path>& files) {
  Json inputs = Json::array();
  for (const fs::path& file : files) {
    const FileDigest digest = digest_file(file);
    inputs.push_back({{"file", file.string()}, {"bytes", digest.bytes}, {"crc32", crc32_text(digest.crc32)}});
  }
  return inputs;
}

/// One invocation of a sweep while it runs: the table (a line per point of the shard), the queue
/// of points still to run, and what the workers share (under mutex_). The main thread waits in
/// run(), writing results.csv and the progress while the workers run points.
class SweepRun {
 public:
  SweepRun(const SweepDefinition& sweep, const SweepPoints& points, const CheckedPoints& checked, const fs::path& folder,
           bool quiet, const PointMeasurement& measure)
      : sweep_(sweep), points_(points), checked_(checked), folder_(folder), quiet_(quiet), measure_(measure),
        columns_(results_columns(sweep)), shape_(row_shape(sweep)), lines_(checked.set.count) {}

  /// Rows of runs complete from an earlier invocation (a results-only row, or one of `folders`,
  /// the points with a run folder); the rest "pending" and queued. Writes results.csv.
  void resume(const std::vector<std::size_t>& folders) {
    // A results-only sweep's runs that ended ok are rows of results.csv, not folders.
    RecordedRows recorded(sweep_.keep_runs ? fs::path() : folder_ / kResultsName, columns_, points_.size());
    for (std::size_t k = 0; k < checked_.set.count; ++k) {
      if (k % 4096 == 0) throw_if_interrupted("sweep");
      const std::size_t i = checked_.set.at(k);
      const std::string hash = Fnv1a::hash_text(checked_.hashes[k]);
      const std::vector<std::string>* row = sweep_.keep_runs ? nullptr : recorded.find(i);
      if (row && (*row)[1] == "ok" && row->back() == hash) {
        lines_[k] = recorded_line(*row);
        tally_.count("ok");
        ++skipped_;
      } else if (const auto summary = std::binary_search(folders.begin(), folders.end(), i)
                                          ? complete_summary(folder_ / name(i), hash, sweep_.keep_logs, point_summary_name(sweep_))
                                          : std::nullopt) {
        const std::string status = summary->value("status", "");
        lines_[k] = with_hash(results_line(name(i), status, points_[i], &*summary, "", shape_), sweep_, hash);
        tally_.count(status);
        ++skipped_;
      } else {
        lines_[k] = with_hash(results_line(name(i), "pending", points_[i], nullptr, "", shape_), sweep_, hash);
        queue_.push_back(k);
      }
    }
    if (skipped_ > 0) {
      Progress(quiet_, 0).message(std::to_string(skipped_) + " of " + std::to_string(lines_.size()) +
                                  " runs already complete (same config hash): not run again");
    }
    write_results();
  }

  /// Runs the queue on `jobs` threads until it is done or stopped (a signal, an I/O failure).
  /// results.csv is written again every 0.5 s while rows change, or less often when writing it
  /// takes long (a million rows): at most a twentieth of the time goes to writing it.
  void run(int jobs, Clock::time_point start) {
    Progress bar(quiet_, lines_.size());
    ParallelOptions parallel;
    parallel.stop = [this] { return stop_.load() != 0; };
    // This thread watches: the progress line, a signal, results.csv written now and then.
    parallel.monitor = [&](const std::atomic<bool>& workers_ended) {
      auto last_write = Clock::now();
      auto write_interval = std::chrono::duration<double>(0.5);
      std::unique_lock<std::mutex> guard(mutex_);
      while (!workers_ended.load()) {
        changed_.wait_for(guard, std::chrono::milliseconds(100));
        if (const int signal = interrupt_flag().load(); signal != 0 && stop_.load() == 0) stop_ = signal;
        bar.update(skipped_ + finished_, tally_.failed, running_, finished_, seconds_since(start));
        if (dirty_ && Clock::now() - last_write > write_interval) {  // valid at every moment
          dirty_ = false;
          guard.unlock();
          const auto begin = Clock::now();
          try {
            write_results();
          } catch (const IoError& error) {
            const std::lock_guard<std::mutex> failed(mutex_);
            if (io_failure_.empty()) io_failure_ = error.what();
            stop_ = kStopRequested;
          }
          last_write = Clock::now();
          write_interval = std::max(std::chrono::duration<double>(0.5), std::chrono::duration<double>(20 * (last_write - begin)));
          guard.lock();
        }
      }
    };
    try {
      parallel_for(queue_.size(), jobs, [this](std::size_t q) { work(q); }, parallel);
    } catch (...) {  // a worker's failure that is not a run's (memory): the rows stand as they are
      write_results();
      throw;
    }
    write_results();
    bar.update(skipped_ + finished_, tally_.failed, 0, finished_, seconds_since(start), true);
    if (!io_failure_.empty()) throw IoError(io_failure_);
  }

  SweepOutcome outcome(double wall_time_s) const {
    SweepOutcome outcome;
    outcome.points = lines_.size();
    outcome.skipped = skipped_;
    outcome.ok = tally_.ok;
    outcome.failed = tally_.failed;
    outcome.interrupted = tally_.interrupted;
    outcome.pending = tally_.pending + (queue_.size() - finished_);
    outcome.interrupted_by = stop_.load() > 0 ? stop_.load() : 0;
    outcome.wall_time_s = wall_time_s;
    outcome.results_file = folder_ / kResultsName;
    return outcome;
  }

 private:
  std::string name(std::size_t point) const { return run_name(point, points_.size()); }
  static double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
  }

  // results.csv as the rows stand, streamed a block of rows at a time under the lock (so that the
  // workers wait for a block, not for the file; each row is whole, from before or after its run).
  void write_results() {
    AtomicFile file(folder_ / kResultsName, Links::replace);
    file.write(header_line(columns_));
    std::string block;
    for (std::size_t k = 0; k < lines_.size();) {
      {
        const std::lock_guard<std::mutex> guard(mutex_);
        for (const std::size_t end = std::min(lines_.size(), k + 4096); k < end; ++k) block.append(lines_[k]).append("\n");
      }
      file.write(block);
      block.clear();
    }
    file.commit();
  }

  // A worker's item: the queue's q-th point, run, its row in place.
  void work(std::size_t q) {
    {
      const std::lock_guard<std::mutex> guard(mutex_);
      ++running_;
    }
    const std::size_t k = queue_[q];
    std::string status;
    std::string line;
    try {
      line = with_hash(run_point(k, status), sweep_, Fnv1a::hash_text(checked_.hashes[k]));
    } catch (...) {
      const std::lock_guard<std::mutex> guard(mutex_);
      --running_;
      changed_.notify_all();
      throw;
    }
    const std::lock_guard<std::mutex> guard(mutex_);
    --running_;
    ++finished_;
    lines_[k] = std::move(line);
    tally_.count(status);
    dirty_ = true;
    changed_.notify_all();
  }

  // The shard's point k: its run folder and its row. An I/O failure stops the sweep (its row stays pending).
  std::string run_point(std::size_t k, std::string& status) {
    const std::size_t i = checked_.set.at(k);
    const std::vector<Json> values = points_[i];
    try {
      const LoadedConfig config = load_point(sweep_, i, points_.size(), values, false);  // checked first
      if (!sweep_.transparency.is_null()) {
        if (!measure_) throw std::logic_error("sweep: a transparency sweep needs SweepOptions::measure");
        const Json summary = measure_.write(config, sweep_.transparency, folder_ / name(i), Fnv1a::hash_text(checked_.hashes[k]));
        status = summary.value("status", "failed");
        if (!sweep_.keep_runs && status == "ok") remove_run_folder(i);
        return results_line(name(i), status, values, &summary, "", shape_);
      }
      RunOutputOptions run_options;
      run_options.scenario_checked = true;
      run_options.keep_log = sweep_.keep_logs;
      run_options.stop = &stop_;
      run_options.refuse_link = true;
      if (!sweep_.keep_runs) {  // results only: the row is the record of a run that ends ok
        const RunReport report = run_without_files(config, run_options);
        status = report.outcome.status();
        if (status != "ok" && status != "interrupted") keep_failed_run(config, i, run_options);
        return results_line(name(i), status, values, &report.summary, "", shape_);
      }
      const RunReport report = run_to_directory(config, folder_ / name(i), {}, run_options);
      status = report.outcome.status();
      return results_line(name(i), status, values, &report.summary, "", shape_);
    } catch (const IoError& error) {
      status = "pending";
      const std::lock_guard<std::mutex> guard(mutex_);
      if (io_failure_.empty()) io_failure_ = error.what();
      stop_ = kStopRequested;
      return results_line(name(i), status, values, nullptr, error.what(), shape_);
    } catch (const Interrupted& error) {  // a measurement stopped by SIGINT/SIGTERM: nothing of it written
      status = "interrupted";
      if (stop_.load() == 0) stop_ = interrupt_flag().load();
      return results_line(name(i), status, values, nullptr, error.what(), shape_);
    } catch (const std::exception& error) {  // e.g. its folder held by another process
      status = "failed";
      return results_line(name(i), status, values, nullptr, error.what(), shape_);
    }
  }

  // Results only: a failed run gets its folder, run again with its log (the same point fails the
  // same way: every input is in its config hash), so that what went wrong can be looked at.
  void keep_failed_run(const LoadedConfig& config, std::size_t i, RunOutputOptions options) {
    options.keep_log = true;
    run_to_directory(config, folder_ / name(i), {}, options);
  }

  void remove_run_folder(std::size_t i) const {
    std::error_code error;
    fs::remove_all(folder_ / name(i), error);
    if (error) throw IoError(system_reason((folder_ / name(i)).string() + ": cannot remove the folder of a run that ended ok", error.value()));
  }

  const SweepDefinition& sweep_;
  const SweepPoints& points_;
  const CheckedPoints& checked_;
  const fs::path folder_;
  const bool quiet_;
  const PointMeasurement& measure_;
  const std::vector<std::string> columns_;
  const RowShape shape_;
  std::vector<std::string> lines_;  // results.csv's rows, one per point of the shard
  std::vector<std::size_t> queue_;  // the shard's points k still to run
  std::size_t skipped_ = 0;
  // Shared with the workers:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::atomic<int> stop_{0};  // a signal's number, or kStopRequested; the runs' stop flag
  std::size_t finished_ = 0, running_ = 0;
  bool dirty_ = false;
  Tally tally_;
  std::string io_failure_;
};

}  // namespace

std::size_t parse_point_index(const std::string& text) {
  const std::string digits = text.rfind("run-", 0) == 0 ? text.substr(4) : text;
  if (digits.empty() || digits.size() > 12 || digits.find_first_not_of("0123456789") != std::string::npos) {
    throw InputError("--point " + (text.empty() ? std::string("''") : shown_text(text, 40)) +
                     ": expected a point's number as results.csv names it, e.g. 7 or run-0007");
  }
  return static_cast<std::size_t>(std::stoull(digits));
}

namespace {

// --point's --out may be a new folder, or this point's own (its run folder in the sweep, or a
// folder an earlier --point of it wrote); never a sweep's folder, nor another run's, whose files
// it would mix with its own.
void refuse_foreign_folder(const fs::path& out, const std::string& run, const std::string& hash, const char* summary_name) {
  std::error_code error;
  if (!fs::is_directory(out, error)) return;
  if (fs::exists(out / kManifestName, error)) {
    throw InputError("--out " + out.string() + ": is a sweep's folder (it has " + kManifestName + "); --point writes one run's folder: give " +
                     (out / run).string() + " (the point's own) or a new folder");
  }
  if (!fs::is_regular_file(out / summary_name, error) || out.filename() == run) return;
  std::string theirs;
  try {
    theirs = read_json_file(out / summary_name).value("config_hash", "");
  } catch (const std::exception&) {
    theirs.clear();
  }
  if (theirs == hash) return;
  throw InputError("--out " + out.string() + ": is the folder of another run (its " + summary_name + " states config_hash " +
                   (theirs.empty() ? std::string("none") : "\"" + shown_text(theirs, 20) + "\"") + ", not " + run + "'s \"" + hash +
                   "\"): give a new folder, or remove that one");
}

}  // namespace

PointOutcome run_sweep_point(const SweepDefinition& sweep, std::size_t index, const fs::path& out,
                             const PointMeasurement& measure, LockWait wait) {
  const SweepPoints points(sweep);
  if (index >= points.size()) {
    throw InputError("--point " + std::to_string(index) + ": " + sweep.source + " has " + std::to_string(points.size()) +
                     " points, " + run_name(0, points.size()) + " to " + run_name(points.size() - 1, points.size()));
  }
  // Loaded, checked and run exactly as the sweep loads, checks and runs it.
  const LoadedConfig config = load_point(sweep, index, points.size(), points[index], true);
  refuse_foreign_folder(out, run_name(index, points.size()), point_hash(sweep, config), point_summary_name(sweep));
  PointOutcome outcome{run_name(index, points.size()), "", out};
  if (!sweep.transparency.is_null()) {
    if (!measure) throw std::logic_error("sweep --point: a transparency sweep needs a measurement");
    const std::vector<std::string> problems = measurement_problems(sweep, config, points[index], measure);
    if (problems.size() == 1) throw InputError(problems.front());
    if (!problems.empty()) throw InputProblems(problems);
    outcome.status = measure.write(config, sweep.transparency, out, point_hash(sweep, config)).value("status", "failed");
    return outcome;
  }
  RunOutputOptions run_options;
  run_options.scenario_checked = true;
  run_options.keep_log = sweep.keep_logs;
  run_options.stop = &interrupt_flag();
  run_options.wait = wait;
  const RunReport report = run_to_directory(config, out, {}, run_options);
  outcome.status = report.outcome.status();
  return outcome;
}

std::vector<std::string> results_columns(const SweepDefinition& sweep) {
  std::vector<std::string> columns{"run", "status"};
  for (const SweepParameter& p : sweep.parameters) columns.push_back(p.path);
  if (!sweep.transparency.is_null()) {
    for (std::string& column : transparency_columns(sweep.transparency)) columns.push_back(std::move(column));
    columns.emplace_back("wall_time_s");
    columns.emplace_back("error");
    if (!sweep.keep_runs) columns.emplace_back("config_hash");
    return columns;
  }
  for (const char* metric : {"rms_m", "max_m", "settled_rms_m", "settled_max_m", "max_abs_torque_Nm1", "max_abs_torque_Nm2",
                             "max_abs_torque_Nm3"}) {
    columns.emplace_back(metric);
  }
  if (sweep_has_contact(sweep)) columns.insert(columns.end(), std::begin(kContactMetrics), std::end(kContactMetrics));
  columns.emplace_back("wall_time_s");
  columns.emplace_back("error");
  if (!sweep.keep_runs) columns.emplace_back("config_hash");
  return columns;
}

SweepOutcome run_sweep(const SweepDefinition& sweep, const SweepOptions& options) {
  const auto start = Clock::now();
  const int jobs = options.jobs > 0 ? options.jobs : default_jobs();
  const SweepPoints points(sweep);
  const CheckedPoints checked = check_points(sweep, points, options.shard, jobs, Progress(options.quiet, 0), options.measure);
  throw_if_interrupted("sweep, while checking the points");  // nothing written yet
  const FolderLock lock(options.out, options.wait);
  const std::vector<std::size_t> folders = run_folders_in(lock.folder(), checked.set);
  Json record = manifest(sweep, points.size(), options.shard);
  if (!sweep.keep_runs) record["inputs"] = input_digests(checked.input_files);
  write_file_atomically(lock.folder() / kManifestName, record.dump(2) + "\n", Links::replace);
  SweepRun run(sweep, points, checked, lock.folder(), options.quiet, options.measure);
  run.resume(folders);
  run.run(jobs, start);
  return run.outcome(std::chrono::duration<double>(Clock::now() - start).count());
}

std::size_t check_sweep(const SweepDefinition& sweep, int jobs, bool quiet, const PointMeasurement& measure) {
  const SweepPoints points(sweep);
  const ShardPoints all = ShardPoints::of(Shard{}, points.size());
  const Progress progress(quiet, 0, "validate");
  if (all.count >= 200) progress.message("checking " + std::to_string(all.count) + " configs");
  check_each(sweep, points, all, jobs > 0 ? jobs : default_jobs(), true, "cannot run", progress, measure, nullptr);
  return all.count;
}

namespace {

// A shard's folder for --merge: its manifest, read and checked.
struct MergedShard {
  fs::path folder;
  Json manifest;
};

MergedShard read_shard(const fs::path& folder) {
  const fs::path file = folder / kManifestName;
  std::error_code error;
  if (!fs::is_regular_file(file, error)) {
    throw InputError(folder.string() + ": no " + kManifestName + " (not the output folder of a delta-sim sweep)");
  }
  Json manifest = read_json_file(file);
  if (!manifest.is_object() || !manifest.contains("definition") || !manifest.contains("sweep_hash")) {
    throw InputError(file.string() + ": not a sweep manifest written by delta-sim");
  }
  return {folder, std::move(manifest)};
}

// Results only: the merge takes each shard's rows as they are (their runs were checked when they
// ran), so the shards must have run the same program on the same inputs; InputError otherwise.
void require_same_inputs(const std::vector<MergedShard>& shards) {
  const MergedShard& first = shards.front();
  const Json none = Json::array();
  for (const MergedShard& shard : shards) {
    const fs::path file = shard.folder / kManifestName;
    if (shard.manifest.value("version", Json()) != first.manifest.value("version", Json())) {
      throw InputError(file.string() + ": run by delta-sim " + shard.manifest.value("version", Json()).dump() + ", " +
                       (first.folder / kManifestName).string() + " by " + first.manifest.value("version", Json()).dump() +
                       ": a results-only sweep's shards are merged only when one program ran them all (run the shard again)");
    }
    const Json& inputs = shard.manifest.contains("inputs") ? shard.manifest["inputs"] : none;
    const Json& expected = first.manifest.contains("inputs") ? first.manifest["inputs"] : none;
    if (inputs != expected) {
      throw InputError(file.string() + ": its runs read input files " + inputs.dump() + ", those of " +
                       (first.folder / kManifestName).string() + " read " + expected.dump() +
                       ": the shards ran with different inputs; run them again with the same files");
    }
  }
}

// A recorded row's swept values as the sweep writes them (results_line).
bool row_values_are(const std::vector<std::string>& row, const std::vector<Json>& values) {
  for (std::size_t p = 0; p < values.size(); ++p) {
    if (row[2 + p] != cell_text(values[p])) return false;
  }
  return true;
}

}  // namespace

MergeOutcome merge_sweeps(const std::vector<fs::path>& folders, const fs::path& out, LockWait wait) {
  if (folders.empty()) throw InputError("--merge: expected the folders of the shards to merge");
  std::vector<MergedShard> shards;
  for (const fs::path& folder : folders) shards.push_back(read_shard(folder));
  SweepDefinition sweep = sweep_from_resolved(shards.front().manifest["definition"], (folders.front() / kManifestName).string());
  if (shards.front().manifest.contains("sweep_file") && shards.front().manifest["sweep_file"].is_string()) {
    sweep.source = shards.front().manifest["sweep_file"].get<std::string>();
  }
  const std::string hash = sweep_hash(sweep);
  for (const MergedShard& shard : shards) {
    if (shard.manifest["sweep_hash"] != hash) {
      throw InputError((shard.folder / kManifestName).string() + ": a different sweep (hash " + shard.manifest["sweep_hash"].dump() +
                       ") from " + (folders.front() / kManifestName).string() + " (hash \"" + hash + "\"): not merged");
    }
  }
  if (!sweep.keep_runs) require_same_inputs(shards);
  const SweepPoints points(sweep);
  const RowShape contact = row_shape(sweep);
  const std::vector<std::string> columns = results_columns(sweep);
  MergeOutcome outcome;
  outcome.points = points.size();

  const FolderLock lock(out, wait);
  outcome.results_file = lock.folder() / kResultsName;
  for (const fs::path& folder : folders) {
    std::error_code error;
    if (fs::equivalent(folder, lock.folder(), error)) {
      throw InputError(out.string() + ": is one of the folders merged; give --out a folder of its own");
    }
  }
  AtomicFile results(outcome.results_file, Links::replace);
  results.write(header_line(columns));
  auto refuse = [&](const fs::path& where, const std::string& why) {
    if (outcome.refused.size() < 20) outcome.refused.push_back(where.string() + ": " + why);
    ++outcome.refused_count;
  };
  // A point's row: the first folder with a finished run of it. Results only: a shard's row of a
  // run that ended ok (no folder), read in step with the points; a failed run's folder must state
  // its row's hash. Folders: each run's summary must state its point's config_hash, rebuilt here
  // from the definition a block of points at a time.
  std::vector<RecordedRows> recorded;
  if (!sweep.keep_runs) {
    for (const fs::path& folder : folders) {
      recorded.emplace_back(folder / kResultsName, columns, points.size());
      if (!recorded.back().problem().empty()) refuse(folder / kResultsName, recorded.back().problem() + ": none of its rows is read");
    }
  }
  std::vector<std::uint64_t> block_hashes;
  constexpr std::size_t kBlock = 4096;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (i % kBlock == 0) {  // every point's hash, rebuilt a block at a time: nothing kept per point
      throw_if_interrupted("sweep --merge");
      block_hashes.clear();
      const ShardPoints part{i, 1, std::min(kBlock, points.size() - i), points.size()};
      check_each(sweep, points, part, default_jobs(), false,
                 "cannot be rebuilt here, so their runs' config_hash cannot be checked; nothing was merged", Progress(true, 0), {},
                 [&](std::size_t, std::uint64_t h, const std::vector<fs::path>&) { block_hashes.push_back(h); });
    }
    const std::string name = run_name(i, points.size());
    const std::vector<Json> values = points[i];
    std::optional<Json> found;
    std::string line;  // a results-only shard's row of this point that ended ok
    const std::string point_hash_text = Fnv1a::hash_text(block_hashes[i % kBlock]);
    std::string hash = point_hash_text;
    for (std::size_t f = 0; f < folders.size() && line.empty(); ++f) {
      const fs::path& folder = folders[f];
      if (!sweep.keep_runs) {
        const std::vector<std::string>* row = recorded[f].find(i);
        if (!row) continue;
        if (!row_values_are(*row, values)) {
          refuse(folder / kResultsName, name + ": its swept values are not its point's (a row of another sweep or point)");
          continue;
        }
        if (row->back() != point_hash_text) {
          refuse(folder / kResultsName, name + ": its config_hash " + shown_text(row->back(), 20) + " is not its point's, " +
                                            point_hash_text + " (an edited row, or a run of other inputs)");
          continue;
        }
        if ((*row)[1] == "ok") {
          line = recorded_line(*row);
          break;
        }
      }
      std::string refused;
      std::optional<Json> summary = merged_summary(folder / name, hash, refused, point_summary_name(sweep));
      if (!refused.empty()) {
        refuse(folder / name, refused);
        continue;
      }
      if (!summary) continue;
      const std::string status = summary->value("status", "");
      if (status == "ok" || status == "failed" || !found) found = std::move(summary);
      if (status == "ok" || status == "failed") break;
    }
    const std::string status = !line.empty() ? "ok" : found ? found->value("status", "missing") : "missing";
    if (status == "ok") ++outcome.ok;
    else if (status == "failed") ++outcome.failed;
    else ++outcome.other;
    if (line.empty()) line = with_hash(results_line(name, status, values, found ? &*found : nullptr, "", contact), sweep, hash);
    results.write(line.append("\n"));
  }
  Json merged = manifest(sweep, points.size(), Shard{});
  merged["shard"] = nullptr;
  merged["merged_from"] = Json::array();
  for (const fs::path& folder : folders) merged["merged_from"].push_back(fs::absolute(folder).lexically_normal().string());
  if (!sweep.keep_runs && shards.front().manifest.contains("inputs")) merged["inputs"] = shards.front().manifest["inputs"];
  write_file_atomically(lock.folder() / kManifestName, merged.dump(2) + "\n", Links::replace);
  results.commit();
  return outcome;
}

std::string sweep_summary_text(const SweepOutcome& outcome) {
  char text[512];
  std::snprintf(text, sizeof text, "delta-sim sweep: %zu runs: %zu ok, %zu failed", outcome.points, outcome.ok,
                outcome.failed);
  std::string line = text;
  if (outcome.interrupted + outcome.pending > 0) {
    line += ", " + std::to_string(outcome.interrupted + outcome.pending) + " not finished";
  }
  if (outcome.skipped > 0) line += " (" + std::to_string(outcome.skipped) + " already complete, not run again)";
  std::snprintf(text, sizeof text, " in %.3g s", outcome.wall_time_s);
  line += text;
  line += "\n  results: " + outcome.results_file.string() + "\n";
  return line;
}

}  // namespace delta
