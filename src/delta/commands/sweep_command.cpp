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
#include <optional>
#include <thread>

#include "delta/errors.hpp"
#include "delta/io/hash.hpp"
#include "delta/io/interrupt.hpp"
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

std::string csv_cell(const Json& value) {
  std::string text = value.is_null() ? "" : value.is_string() ? value.get<std::string>()
                                                                : value.dump(-1, ' ', false, Json::error_handler_t::replace);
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

// A row of an earlier results.csv: its status, its config_hash and the row as it was written.
struct RecordedRow {
  std::string status, hash, line;
};

// The rows a results-only sweep's results.csv holds (from an earlier invocation, or a shard's for
// --merge), by run name. Empty when there is no such file or its columns are not `columns`
// (another sweep's): then every point is looked for in its folder, or run.
std::map<std::string, RecordedRow> recorded_rows(const fs::path& file, const std::vector<std::string>& columns) {
  std::map<std::string, RecordedRow> rows;
  std::error_code error;
  if (columns.empty() || columns.back() != "config_hash" || !fs::is_regular_file(file, error)) return rows;
  try {
    const CsvRecords records = read_csv_records(file);
    if (records.header != columns) return rows;
    for (const std::vector<std::string>& record : records.rows) {
      if (record.size() != columns.size()) continue;
      std::vector<Json> cells(record.begin(), record.end());
      rows[record[0]] = {record[1], record.back(), csv_line(cells)};
    }
  } catch (const std::exception&) {  // unreadable or malformed: its points run again
    rows.clear();
  }
  return rows;
}

std::string results_text(const std::vector<std::string>& columns, const std::vector<std::string>& lines) {
  std::string text;
  for (std::size_t i = 0; i < columns.size(); ++i) text += (i ? "," : "") + csv_cell(columns[i]);
  text += "\n";
  for (const std::string& line : lines) text += line + "\n";
  return text;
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

/// Runs body(i) for i in [0, n) on up to `jobs` threads; stops taking items once SIGINT/SIGTERM
/// arrived (the caller checks the flag).
void parallel_for(std::size_t n, int jobs, const std::function<void(std::size_t)>& body) {
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i = next++; i < n && interrupt_flag().load() == 0; i = next++) body(i);
  };
  std::vector<std::thread> threads;
  start_threads(threads, worker_count(jobs, n) - 1, [&](int) { work(); });
  work();
  for (std::thread& thread : threads) thread.join();
}


// ---- progress ---------------------------------------------------------------------------------

class Progress {
 public:
  Progress(bool quiet, std::size_t total) : quiet_(quiet), terminal_(isatty(STDERR_FILENO) == 1), total_(total) {}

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
    if (!quiet_) std::fprintf(stderr, "delta-sim sweep: %s\n", text.c_str());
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
  Clock::time_point last_ = Clock::now();  // the first line after one interval, not at once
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

// The shard's points, checked: their hashes, or every problem (one line per bad point).
struct CheckedPoints {
  std::vector<std::size_t> indices;  // global point indices in this shard
  std::vector<std::string> hashes;   // config_hash of each
};

// The config_hash of each point in `indices`, loaded as `run` loads a config (with
// `check_scenario`, every tick checked too), on `jobs` threads; or InputProblems: the first 20 bad
// points' lines, then "<sweep>: B of N points <consequence>". Stops early on SIGINT/SIGTERM (the
// caller checks the flag).
std::vector<std::string> hashes_of(const SweepDefinition& sweep, const std::vector<std::vector<Json>>& points,
                                   const std::vector<std::size_t>& indices, int jobs, bool check_scenario,
                                   const std::string& consequence) {
  std::vector<std::string> hashes(indices.size());
  std::vector<std::vector<std::string>> problems(indices.size());
  parallel_for(indices.size(), jobs, [&](std::size_t k) {
    const std::size_t i = indices[k];
    try {
      hashes[k] = point_hash(sweep, load_point(sweep, i, points.size(), points[i], check_scenario));
    } catch (const InputProblems& error) {
      problems[k] = error.problems();
    } catch (const Interrupted&) {
      // The flag stays set: parallel_for stops and the caller says what was not done.
    } catch (const std::exception& error) {
      problems[k] = {error.what()};
    }
  });
  throw_if_interrupted("sweep, while checking the points");  // nothing written yet
  // A problem every point shares (a misspelt parameter) is one line, not one per point: lines are
  // grouped by what follows the point's "SWEEP run-K [values]: " prefix.
  std::vector<std::string> lines;
  std::vector<std::size_t> repeats;  // per line: how many more points said the same
  std::map<std::string, std::size_t> line_of_reason;
  std::size_t bad = 0, bad_shown = 0, unshown = 0;
  constexpr std::size_t kShown = 20;
  for (const std::vector<std::string>& point_problems : problems) {
    if (point_problems.empty()) continue;
    ++bad;
    bool shown = false, repeated = false;
    for (const std::string& line : point_problems) {
      const std::size_t prefix = line.find("]: ");
      const std::string reason = prefix == std::string::npos ? line : line.substr(prefix + 3);
      if (const auto seen = line_of_reason.find(reason); seen != line_of_reason.end()) {
        ++repeats[seen->second];
        repeated = true;
      } else if (bad_shown < kShown) {
        line_of_reason.emplace(reason, lines.size());
        lines.push_back(line);
        repeats.push_back(0);
        shown = true;
      }
    }
    bad_shown += shown ? 1 : 0;
    unshown += shown || repeated ? 0 : 1;
  }
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (repeats[k] > 0) lines[k] += " (and the same at " + std::to_string(repeats[k]) + " more point" + (repeats[k] == 1 ? "" : "s") + ")";
  }
  if (bad > 0) {
    if (unshown > 0) lines.push_back("... and " + std::to_string(unshown) + " more bad points");
    lines.push_back(sweep.source + ": " + std::to_string(bad) + " of " + std::to_string(indices.size()) + " points " + consequence);
    throw InputProblems(std::move(lines));
  }
  return hashes;
}

CheckedPoints check_points(const SweepDefinition& sweep, const std::vector<std::vector<Json>>& points,
                           const Shard& shard, int jobs, const Progress& progress) {
  CheckedPoints checked;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (shard.contains(i)) checked.indices.push_back(i);
  }
  if (checked.indices.size() >= 200) progress.message("checking " + std::to_string(checked.indices.size()) + " configs");
  checked.hashes = hashes_of(sweep, points, checked.indices, jobs, true, "cannot run; nothing was run");
  return checked;
}

// Each point's config_hash, as its run folder's summary must state it: the point's config rebuilt
// from the sweep.
std::vector<std::string> point_hashes(const SweepDefinition& sweep, const std::vector<std::vector<Json>>& points) {
  std::vector<std::size_t> all(points.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  std::vector<std::string> hashes =
      hashes_of(sweep, points, all, default_jobs(), false,
                "cannot be rebuilt here, so their runs' config_hash cannot be checked; nothing was merged");
  throw_if_interrupted("sweep --merge");
  return hashes;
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

// A sweep's folder holds its own files: a run folder that is a symbolic link would send a run's
// outputs elsewhere, so the sweep refuses to start (InputProblems, one line each).
void refuse_links_in(const fs::path& folder, const std::vector<std::size_t>& indices, std::size_t total) {
  std::vector<std::string> lines;
  std::size_t links = 0;
  for (const std::size_t i : indices) {
    const fs::path run_folder = folder / run_name(i, total);
    std::error_code error;
    const fs::file_status status = fs::symlink_status(run_folder, error);
    if (!fs::is_symlink(status) && (!fs::exists(status) || fs::is_directory(status))) continue;
    if (++links <= 20) {
      lines.push_back(run_folder.string() + (fs::is_symlink(status) ? ": is a symbolic link" : ": is not a folder") +
                      "; a sweep writes its runs into folders of its own and follows no links (remove it)");
    }
  }
  if (links == 0) return;
  if (links > 20) lines.push_back("... and " + std::to_string(links - 20) + " more");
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

/// One invocation of a sweep while it runs: the table (a line per point of the shard), the queue
/// of points still to run, and what the workers share (under mutex_). The main thread waits in
/// run(), writing results.csv and the progress while the workers run points.
class SweepRun {
 public:
  SweepRun(const SweepDefinition& sweep, const std::vector<std::vector<Json>>& points, const CheckedPoints& checked,
           const fs::path& folder, bool quiet, const PointMeasurement& measure)
      : sweep_(sweep), points_(points), checked_(checked), folder_(folder), quiet_(quiet), measure_(measure),
        columns_(results_columns(sweep)), shape_(row_shape(sweep)), lines_(checked.indices.size()) {}

  /// Rows of runs complete from an earlier invocation; the rest "pending" and queued. Writes results.csv.
  void resume() {
    // A results-only sweep's runs that ended ok are rows of results.csv, not folders.
    const std::map<std::string, RecordedRow> recorded =
        sweep_.keep_runs ? std::map<std::string, RecordedRow>() : recorded_rows(folder_ / kResultsName, columns_);
    for (std::size_t k = 0; k < checked_.indices.size(); ++k) {
      if (k % 4096 == 0) throw_if_interrupted("sweep");
      const std::size_t i = checked_.indices[k];
      const auto row = recorded.find(name(i));
      if (row != recorded.end() && row->second.status == "ok" && row->second.hash == checked_.hashes[k]) {
        lines_[k] = row->second.line;
        tally_.count("ok");
        ++skipped_;
      } else if (const auto summary = complete_summary(folder_ / name(i), checked_.hashes[k], sweep_.keep_logs, point_summary_name(sweep_))) {
        const std::string status = summary->value("status", "");
        lines_[k] = with_hash(results_line(name(i), status, points_[i], &*summary, "", shape_), sweep_, checked_.hashes[k]);
        tally_.count(status);
        ++skipped_;
      } else {
        lines_[k] = with_hash(results_line(name(i), "pending", points_[i], nullptr, "", shape_), sweep_, checked_.hashes[k]);
        queue_.push_back(k);
      }
    }
    if (skipped_ > 0) {
      Progress(quiet_, 0).message(std::to_string(skipped_) + " of " + std::to_string(lines_.size()) +
                                  " runs already complete (same config hash): not run again");
    }
    write_results(results_text(columns_, lines_));
  }

  /// Runs the queue on `jobs` threads until it is done or stopped (a signal, an I/O failure).
  void run(int jobs, Clock::time_point start) {
    Progress bar(quiet_, lines_.size());
    std::vector<std::thread> threads;
    if (start_threads(threads, worker_count(jobs, queue_.size()), [this](int) { work(); }) == 0) {
      throw RunError("sweep: the system refused every worker thread; nothing was run (results.csv lists the points as pending)");
    }
    auto last_write = Clock::now();
    std::unique_lock<std::mutex> guard(mutex_);
    while (finished_ < queue_.size() && !(stop_.load() != 0 && running_ == 0 && finished_ >= next_.load())) {
      changed_.wait_for(guard, std::chrono::milliseconds(100));
      if (const int signal = interrupt_flag().load(); signal != 0 && stop_.load() == 0) stop_ = signal;
      bar.update(skipped_ + finished_, tally_.failed, running_, finished_, seconds_since(start));
      if (dirty_ && Clock::now() - last_write > std::chrono::milliseconds(500)) {  // valid at every moment
        const std::string text = results_text(columns_, lines_);
        dirty_ = false;
        guard.unlock();
        write_results(text);
        guard.lock();
        last_write = Clock::now();
      }
    }
    guard.unlock();
    for (std::thread& thread : threads) thread.join();
    write_results(results_text(columns_, lines_));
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
  void write_results(const std::string& text) const { write_file_atomically(folder_ / kResultsName, text, Links::replace); }

  // A worker: takes points from the queue until it is empty or the sweep stops.
  void work() {
    while (stop_.load() == 0) {
      const std::size_t q = next_++;
      if (q >= queue_.size()) break;
      {
        const std::lock_guard<std::mutex> guard(mutex_);
        ++running_;
      }
      const std::size_t k = queue_[q];
      std::string status;
      std::string line = with_hash(run_point(checked_.indices[k], status), sweep_, checked_.hashes[k]);
      const std::lock_guard<std::mutex> guard(mutex_);
      --running_;
      ++finished_;
      lines_[k] = std::move(line);
      tally_.count(status);
      dirty_ = true;
      changed_.notify_all();
    }
  }

  // One point: its run folder and its row. An I/O failure stops the sweep (its row stays pending).
  std::string run_point(std::size_t i, std::string& status) {
    try {
      const LoadedConfig config = load_point(sweep_, i, points_.size(), points_[i], false);  // checked first
      if (!sweep_.transparency.is_null()) {
        if (!measure_) throw std::logic_error("sweep: a transparency sweep needs SweepOptions::measure");
        const auto k = static_cast<std::size_t>(std::lower_bound(checked_.indices.begin(), checked_.indices.end(), i) - checked_.indices.begin());
        const Json summary = measure_(config, sweep_.transparency, folder_ / name(i), checked_.hashes[k]);
        status = summary.value("status", "failed");
        if (!sweep_.keep_runs && status == "ok") remove_run_folder(i);
        return results_line(name(i), status, points_[i], &summary, "", shape_);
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
        return results_line(name(i), status, points_[i], &report.summary, "", shape_);
      }
      const RunReport report = run_to_directory(config, folder_ / name(i), {}, run_options);
      status = report.outcome.status();
      return results_line(name(i), status, points_[i], &report.summary, "", shape_);
    } catch (const IoError& error) {
      status = "pending";
      const std::lock_guard<std::mutex> guard(mutex_);
      if (io_failure_.empty()) io_failure_ = error.what();
      stop_ = kStopRequested;
      return results_line(name(i), status, points_[i], nullptr, error.what(), shape_);
    } catch (const Interrupted& error) {  // a measurement stopped by SIGINT/SIGTERM: nothing of it written
      status = "interrupted";
      if (stop_.load() == 0) stop_ = interrupt_flag().load();
      return results_line(name(i), status, points_[i], nullptr, error.what(), shape_);
    } catch (const std::exception& error) {  // e.g. its folder held by another process
      status = "failed";
      return results_line(name(i), status, points_[i], nullptr, error.what(), shape_);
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
  const std::vector<std::vector<Json>>& points_;
  const CheckedPoints& checked_;
  const fs::path folder_;
  const bool quiet_;
  const PointMeasurement& measure_;
  const std::vector<std::string> columns_;
  const RowShape shape_;
  std::vector<std::string> lines_;  // results.csv's rows, one per point of the shard
  std::vector<std::size_t> queue_;  // positions in checked_ still to run
  std::size_t skipped_ = 0;
  // Shared with the workers:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::atomic<int> stop_{0};  // a signal's number, or kStopRequested; the runs' stop flag
  std::atomic<std::size_t> next_{0};
  std::size_t finished_ = 0, running_ = 0;
  bool dirty_ = false;
  Tally tally_;
  std::string io_failure_;
};

}  // namespace

std::size_t parse_point_index(const std::string& text) {
  const std::string digits = text.rfind("run-", 0) == 0 ? text.substr(4) : text;
  if (digits.empty() || digits.size() > 12 || digits.find_first_not_of("0123456789") != std::string::npos) {
    throw InputError("--point " + text + ": expected a point's number as results.csv names it, e.g. 7 or run-0007");
  }
  return static_cast<std::size_t>(std::stoull(digits));
}

PointOutcome run_sweep_point(const SweepDefinition& sweep, std::size_t index, const fs::path& out,
                             const PointMeasurement& measure, LockWait wait) {
  const std::vector<std::vector<Json>> points = sweep_points(sweep);
  if (index >= points.size()) {
    throw InputError("--point " + std::to_string(index) + ": " + sweep.source + " has " + std::to_string(points.size()) +
                     " points, " + run_name(0, points.size()) + " to " + run_name(points.size() - 1, points.size()));
  }
  // Loaded, checked and run exactly as the sweep loads, checks and runs it.
  const LoadedConfig config = load_point(sweep, index, points.size(), points[index], true);
  PointOutcome outcome{run_name(index, points.size()), "", out};
  if (!sweep.transparency.is_null()) {
    if (!measure) throw std::logic_error("sweep --point: a transparency sweep needs a measurement");
    outcome.status = measure(config, sweep.transparency, out, point_hash(sweep, config)).value("status", "failed");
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
  const std::vector<std::vector<Json>> points = sweep_points(sweep);
  const CheckedPoints checked = check_points(sweep, points, options.shard, jobs, Progress(options.quiet, 0));
  SweepOutcome outcome;
  outcome.points = checked.indices.size();
  throw_if_interrupted("sweep, while checking the points");  // nothing written yet
  const FolderLock lock(options.out, options.wait);
  refuse_links_in(lock.folder(), checked.indices, points.size());
  write_file_atomically(lock.folder() / kManifestName, manifest(sweep, points.size(), options.shard).dump(2) + "\n", Links::replace);
  SweepRun run(sweep, points, checked, lock.folder(), options.quiet, options.measure);
  run.resume();
  run.run(jobs, start);
  return run.outcome(std::chrono::duration<double>(Clock::now() - start).count());
}

MergeOutcome merge_sweeps(const std::vector<fs::path>& folders, const fs::path& out, LockWait wait) {
  if (folders.empty()) throw InputError("--merge: expected the folders of the shards to merge");
  std::optional<SweepDefinition> sweep;
  std::string hash;
  for (const fs::path& folder : folders) {
    const fs::path file = folder / kManifestName;
    std::error_code error;
    if (!fs::is_regular_file(file, error)) {
      throw InputError(folder.string() + ": no " + kManifestName + " (not the output folder of a delta-sim sweep)");
    }
    const Json manifest = read_json_file(file);
    if (!manifest.is_object() || !manifest.contains("definition") || !manifest.contains("sweep_hash")) {
      throw InputError(file.string() + ": not a sweep manifest written by delta-sim");
    }
    if (!sweep) {
      sweep = sweep_from_resolved(manifest["definition"], file.string());
      if (manifest.contains("sweep_file") && manifest["sweep_file"].is_string()) sweep->source = manifest["sweep_file"].get<std::string>();
      hash = sweep_hash(*sweep);
    } else if (manifest["sweep_hash"] != hash) {
      throw InputError(file.string() + ": a different sweep (hash " + manifest["sweep_hash"].dump() + ") from " +
                       (folders.front() / kManifestName).string() + " (hash \"" + hash + "\"): not merged");
    }
  }
  const std::vector<std::vector<Json>> points = sweep_points(*sweep);
  const std::vector<std::string> hashes = point_hashes(*sweep, points);
  const RowShape contact = row_shape(*sweep);
  MergeOutcome outcome;
  outcome.points = points.size();
  // Results only: each shard's rows of runs that ended ok (they have no folders).
  std::vector<std::map<std::string, RecordedRow>> recorded(folders.size());
  if (!sweep->keep_runs) {
    for (std::size_t f = 0; f < folders.size(); ++f) recorded[f] = recorded_rows(folders[f] / kResultsName, results_columns(*sweep));
  }
  std::vector<std::string> lines;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (i % 4096 == 0) throw_if_interrupted("sweep --merge");
    const std::string name = run_name(i, points.size());
    std::optional<Json> found;
    std::string recorded_line;  // a results-only shard's row for this point, ok with its hash
    for (std::size_t f = 0; f < folders.size(); ++f) {  // the first folder with a finished run of this point
      const fs::path& folder = folders[f];
      if (!sweep->keep_runs) {
        const auto row = recorded[f].find(name);
        if (row != recorded[f].end() && row->second.status == "ok" && row->second.hash == hashes[i]) {
          recorded_line = row->second.line;
          break;
        }
      }
      std::string refused;
      std::optional<Json> summary = merged_summary(folder / name, hashes[i], refused, point_summary_name(*sweep));
      if (!refused.empty()) {
        if (outcome.refused.size() < 20) outcome.refused.push_back((folder / name).string() + ": " + refused);
        ++outcome.refused_count;
        continue;
      }
      if (!summary) continue;
      const std::string status = summary->value("status", "");
      if (status == "ok" || status == "failed" || !found) found = std::move(summary);
      if (status == "ok" || status == "failed") break;
    }
    const std::string status = !recorded_line.empty() ? "ok" : found ? found->value("status", "missing") : "missing";
    if (status == "ok") ++outcome.ok;
    else if (status == "failed") ++outcome.failed;
    else ++outcome.other;
    lines.push_back(!recorded_line.empty() ? recorded_line
                                           : with_hash(results_line(name, status, points[i], found ? &*found : nullptr, "", contact),
                                                       *sweep, hashes[i]));
  }
  const FolderLock lock(out, wait);
  outcome.results_file = lock.folder() / kResultsName;
  for (const fs::path& folder : folders) {
    std::error_code error;
    if (fs::equivalent(folder, lock.folder(), error)) {
      throw InputError(out.string() + ": is one of the folders merged; give --out a folder of its own");
    }
  }
  Json merged = manifest(*sweep, points.size(), Shard{});
  merged["shard"] = nullptr;
  merged["merged_from"] = Json::array();
  for (const fs::path& folder : folders) merged["merged_from"].push_back(fs::absolute(folder).lexically_normal().string());
  write_file_atomically(lock.folder() / kManifestName, merged.dump(2) + "\n", Links::replace);
  write_file_atomically(outcome.results_file, results_text(results_columns(*sweep), lines), Links::replace);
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
