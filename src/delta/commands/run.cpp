#include "delta/commands/run.hpp"

#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <cstdio>
#include <fstream>

#include "delta/io/csv.hpp"
#include "delta/errors.hpp"
#include "delta/sim/haptics.hpp"
#include "delta/io/hash.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/version.hpp"

namespace delta {

namespace {

constexpr const char* kLogName = "log.csv";
constexpr const char* kCompressedLogName = "log.csv.gz";
constexpr const char* kSummaryName = "summary.json";
constexpr const char* kConfigName = "config.json";  // the resolved config: `identify --config` takes it

// The log's rows, all columns or output.columns' choice, in its order.
class CsvLogSink final : public LogSink {
 public:
  CsvLogSink(const std::filesystem::path& file, const std::string& shown_as, const LoadedConfig& config)
      : writer_(file, chosen_columns(config), shown_as, CsvFormat{config.output.precision, config.output.gzip}),
        contact_(logs_contact(config.scenario)), passivity_(config.scenario.controller.passivity.has_value()) {
    const std::vector<std::string> all = log_columns(config.scenario);
    for (const std::string& name : config.output.columns) {
      picked_.push_back(static_cast<int>(std::find(all.begin(), all.end(), name) - all.begin()));
    }
  }
  void write(const LogRow& row) override {
    double values[kMaxLogValues];
    const int count = flatten(row, values, contact_, passivity_);
    if (picked_.empty()) {
      writer_.write_row(values, static_cast<std::size_t>(count));
      return;
    }
    double chosen[kMaxLogValues];
    for (std::size_t i = 0; i < picked_.size(); ++i) chosen[i] = values[picked_[i]];
    writer_.write_row(chosen, picked_.size());
  }
  FileDigest close() { return writer_.close(); }
  long rows() const { return writer_.rows(); }

 private:
  static std::vector<std::string> chosen_columns(const LoadedConfig& config) {
    return config.output.columns.empty() ? log_columns(config.scenario) : config.output.columns;
  }
  CsvWriter writer_;
  bool contact_, passivity_;
  std::vector<int> picked_;  // positions in the full row of output.columns, empty: all
};

void write_new_file(const std::filesystem::path& file, const std::string& content, const std::string& shown_as) {
  const int descriptor = create_file_exclusively(file, shown_as);
  try {
    write_all(descriptor, content.data(), content.size(), shown_as);
  } catch (...) {
    ::close(descriptor);
    throw;
  }
  if (::close(descriptor) != 0) throw IoError(system_reason(shown_as + ": cannot write", errno));
}

}  // namespace

const char* log_file_name(const OutputSettings& output) { return output.gzip ? kCompressedLogName : kLogName; }

std::filesystem::path run_log_in(const std::filesystem::path& folder) {
  std::error_code error;
  if (!std::filesystem::exists(folder / kLogName, error) && std::filesystem::exists(folder / kCompressedLogName, error)) {
    return folder / kCompressedLogName;
  }
  return folder / kLogName;
}

bool is_run_log_name(const std::filesystem::path& file) {
  return file.filename() == kLogName || file.filename() == kCompressedLogName;
}

namespace {

// The text json::dump() writes, fed to the hash as it is written instead of held (a sweep hashes
// a config per point).
struct HashingOutput final : nlohmann::detail::output_adapter_protocol<char> {
  explicit HashingOutput(Fnv1a& into) : hash(into) {}
  void write_character(char c) override { hash.add(std::string_view(&c, 1)); }
  void write_characters(const char* text, std::size_t length) override { hash.add(std::string_view(text, length)); }
  Fnv1a& hash;
};

}  // namespace

std::string config_hash(const LoadedConfig& config) {
  Fnv1a hash;
  hash.add(kVersion);
  hash.add("\n");
  nlohmann::detail::serializer<nlohmann::json> compact(std::make_shared<HashingOutput>(hash), ' ');
  compact.dump(config.resolved, false, false, 0);  // = hash.add(config.resolved.dump())
  for (const std::filesystem::path& file : config.input_files) {
    const FileDigest digest = digest_file(file);
    hash.add("\n" + file.string() + " " + std::to_string(digest.bytes) + " " + crc32_text(digest.crc32));
  }
  return hash.hex();
}

namespace {

// About how long a log's row is [bytes] (docs/formats.md, log size: the paper's run, 22 columns):
// 407 at full precision (about 18.6 a number); about 3 more than the digits per number with
// output.precision; gzip (level 1) halves it or better.
double log_bytes_per_row(const OutputSettings& output) {
  const double columns = output.columns.empty() ? 22.0 : static_cast<double>(output.columns.size());
  const double plain = columns * (output.precision == 0 ? 410.0 / 22.0 : output.precision + 3.0);
  return output.gzip ? plain / 2 : plain;
}

// IoError (exit 3), before anything is written, when the log would not fit on the output's file system.
void require_room_for_log(const LoadedConfig& config, const std::filesystem::path& folder) {
  const Scenario& scenario = config.scenario;
  const double rows = static_cast<double>(tick_count(scenario) / scenario.decimation + 1);
  const double bytes_per_row = log_bytes_per_row(config.output);
  const double bytes = rows * bytes_per_row;
  struct statvfs space {};
  if (statvfs(folder.c_str(), &space) != 0) return;  // unknown: the write itself will say
  const double free_bytes = static_cast<double>(space.f_bavail) * static_cast<double>(space.f_frsize);
  if (bytes <= free_bytes) return;
  std::ostringstream message;
  message << config.source << ": duration = " << scenario.duration_s << " s: the log would be about "
          << format_bytes(bytes) << " (" << std::setprecision(3) << rows << " rows of ~" << bytes_per_row
          << " bytes), more than the " << format_bytes(free_bytes) << " free on " << folder.parent_path().string()
          << "; shorten the run, raise output.decimation, write output.format \"csv.gz\" or fewer output.precision digits, or free space";
  throw IoError(message.str());  // the outputs cannot be written: exit 3
}

// simulate(), its input errors (a trajectory tick out of reach) naming the config.
RunOutcome simulate_input_checked(const LoadedConfig& config, LogSink* sink, const std::function<void(double)>& progress,
                                  const std::atomic<int>* stop) {
  try {
    return simulate(config.scenario, sink, progress, stop);
  } catch (const InputProblems&) {
    throw;
  } catch (const InputError& error) {
    throw InputError(config.source + ": " + error.what());
  }
}

// A number, or null for NaN and infinity (JSON has neither).
nlohmann::json number_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

nlohmann::json optional_json(const std::optional<bool>& value) { return value ? nlohmann::json(*value) : nlohmann::json(); }

nlohmann::json contact_json(const ContactMetrics& c) {
  const HoldJudge::Verdict& hold = c.oscillation;
  return {{"peak_penetration_m", c.peak_penetration_m},
          {"peak_wall_force_N", c.peak_wall_force_N},
          {"peak_hand_force_N", c.peak_hand_force_N},
          {"wall_work_J", c.wall_work_J},
          {"friction_loss_J", c.friction_loss_J},
          {"stored_J", c.stored_J},
          {"stored_at_start_J", c.stored_at_start_J},
          {"energy_generated_J", c.energy_generated_J},
          {"generated_net_energy", c.generated_net_energy()},
          {"handle_damping_Ns_per_m", number_or_null(c.handle_damping_Ns_per_m)},
          {"colgate_stiffness_limit_N_per_m", number_or_null(c.colgate_stiffness_limit_N_per_m)},
          {"passive", optional_json(c.passive)},
          {"stability_limit_N_per_m", number_or_null(c.stability_limit_N_per_m)},
          {"predicted_decay_per_s", number_or_null(c.predicted_decay_per_s)},
          {"cable_stiffness_N_per_m", number_or_null(c.cable_stiffness_N_per_m)},
          {"felt_stiffness_N_per_m", number_or_null(c.felt_stiffness_N_per_m)},
          {"stable", optional_json(c.stable())},
          {"oscillation_decay_per_s", hold.judged ? number_or_null(hold.decay_per_s) : nlohmann::json()},
          {"hold_s", hold.judged ? nlohmann::json({hold.hold_start_s, hold.hold_end_s}) : nlohmann::json()},
          {"contact_time_s", c.contact_time_s},
          {"contacts", c.contacts},
          {"bounces", c.bounces},
          {"last_bounce_s", number_or_null(c.last_bounce_s)},
          {"push_s", std::isnan(c.push_start_s) ? nlohmann::json() : nlohmann::json({c.push_start_s, c.push_end_s})}};
}

}  // namespace

nlohmann::json make_summary(const LoadedConfig& config, const RunOutcome& outcome, double wall_time_s,
                            const FileDigest* log, long log_rows) {
  const TrackingMetrics& m = outcome.metrics;
  const nlohmann::json undefined;  // null: no sample in the settled window
  nlohmann::json summary;
  summary["status"] = outcome.status();
  if (!outcome.ok) summary["error"] = outcome.error;
  summary["duration"] = config.scenario.duration_s;
  summary["simulated_time"] = outcome.simulated_s;
  summary["steps"] = outcome.steps;
  summary["wall_time_s"] = wall_time_s;
  summary["tracking_error_m"] = {{"rms", m.rms},
                                 {"max", m.max},
                                 {"settled_rms", m.settled() ? nlohmann::json(m.settled_rms) : undefined},
                                 {"settled_max", m.settled() ? nlohmann::json(m.settled_max) : undefined},
                                 {"settle_time", config.scenario.settle_time_s},
                                 {"samples", m.samples},
                                 {"settled_samples", m.settled_samples}};
  summary["max_abs_torque_Nm"] = vector_json(m.max_abs_torque);
  summary["settled_max_abs_torque_Nm"] = m.settled() ? vector_json(m.settled_max_abs_torque) : undefined;
  if (outcome.contact.present) {
    summary["contact"] = contact_json(outcome.contact);
  }
  summary["right_hand_side_evaluations"] = outcome.right_hand_side_evaluations;
  if (config.scenario.plant.mujoco) summary["constraint_violation_m"] = outcome.constraint_violation_m;
  if (outcome.transmission) {
    const auto& t = *outcome.transmission;
    summary["transmission"] = {{"natural_frequency_hz", t.natural_frequencies_hz[0]},
                               {"natural_frequencies_hz", {t.natural_frequencies_hz[0], t.natural_frequencies_hz[1], t.natural_frequencies_hz[2]}},
                               {"substeps", t.substeps},
                               {"stiffness_Nm_per_rad", {t.stiffness[0], t.stiffness[1], t.stiffness[2]}},
                               {"max_twist_rad", t.max_twist_rad},
                               {"grip_torque_Nm", std::isfinite(t.grip_torque_Nm) ? nlohmann::json(t.grip_torque_Nm) : nlohmann::json(nullptr)},
                               {"slip_time_s", t.slip_time_s},
                               {"first_slip_s", std::isnan(t.first_slip_s) ? nlohmann::json(nullptr) : nlohmann::json(t.first_slip_s)},
                               {"max_slip_rad", t.max_slip_rad}};
  }
  if (outcome.passivity) {
    const auto& p = *outcome.passivity;
    summary["passivity"] = {{"min_energy_J", p.min_energy_J},
                            {"final_energy_J", p.final_energy_J},
                            {"active_ticks", p.active_ticks},
                            {"max_damping_Ns_per_m", p.max_damping_Ns_per_m}};
  }
  if (log) {
    summary["log"] = {{"file", log_file_name(config.output)}, {"rows", log_rows}, {"bytes", log->bytes}, {"crc32", crc32_text(log->crc32)}};
  } else {
    summary["log"] = nullptr;
  }
  summary["config_file"] = config.source;
  summary["config_hash"] = config_hash(config);
  summary["config"] = config.resolved;
  summary["version"] = kVersion;
  return summary;
}

RunReport run_to_directory(const LoadedConfig& config, const std::filesystem::path& directory,
                           const std::function<void(double)>& progress, const RunOutputOptions& options) {
  // The trajectory is checked tick by tick as the run reaches it (InputError, nothing written).
  std::vector<std::string> problems;
  if (!options.scenario_checked) problems = scenario_problems(config.scenario, TrajectoryCheck::none);
  if (!problems.empty()) {
    for (std::string& line : problems) line = config.source + ": " + line;
    throw InputProblems(std::move(problems));
  }
  // Both log names are the run's: a csv.gz run replaces an earlier run's log.csv, and back.
  const std::vector<std::string> owned{kLogName, kCompressedLogName, kSummaryName, kConfigName};
  StagedFolder staged(directory, options.wait, owned, options.refuse_link);
  if (options.keep_log && config.output.check_free_space) require_room_for_log(config, staged.staging());
  std::vector<std::pair<std::filesystem::path, std::string>> inputs{{config.source, "the config"}};
  for (const std::filesystem::path& file : config.input_files) inputs.emplace_back(file, "a file the config reads");
  for (const std::string& name : owned) refuse_output_that_is_an_input(staged.folder() / name, inputs);
  RunReport report;
  report.folder = staged.folder();
  report.summary_file = report.folder / kSummaryName;
  const auto start = std::chrono::steady_clock::now();
  FileDigest log_digest;
  long log_rows = 0;
  if (options.keep_log) {
    const char* log_name = log_file_name(config.output);
    report.log_file = report.folder / log_name;
    CsvLogSink sink(staged.staging() / log_name, report.log_file.string(), config);
    report.outcome = simulate_input_checked(config, &sink, progress, options.stop);
    log_digest = sink.close();
    log_rows = sink.rows();
  } else {
    report.outcome = simulate_input_checked(config, nullptr, progress, options.stop);
  }
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report.summary = make_summary(config, report.outcome, report.wall_time_s,
                                options.keep_log ? &log_digest : nullptr, log_rows);
  write_new_file(staged.staging() / kConfigName,
                 config.resolved.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                 (report.folder / kConfigName).string());
  write_new_file(staged.staging() / kSummaryName,
                 report.summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                 report.summary_file.string());
  staged.commit();
  return report;
}

RunReport run_without_files(const LoadedConfig& config, const RunOutputOptions& options) {
  if (!options.scenario_checked) throw std::logic_error("run_without_files: the scenario must be checked first");
  RunReport report;
  const auto start = std::chrono::steady_clock::now();
  report.outcome = simulate_input_checked(config, nullptr, {}, options.stop);
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report.summary = make_summary(config, report.outcome, report.wall_time_s, nullptr, 0);
  return report;
}

std::string log_mismatch(const std::filesystem::path& folder, const nlohmann::json& summary) {
  const nlohmann::json* log = summary.contains("log") ? &summary["log"] : nullptr;
  if (!log || !log->is_object()) return "the summary records no log";
  const std::filesystem::path file = folder / log->value("file", kLogName);
  std::error_code error;
  if (!std::filesystem::is_regular_file(file, error)) return file.string() + ": missing";
  const FileDigest digest = digest_file(file);
  if (digest.bytes != log->value("bytes", std::uint64_t{0})) {
    return file.string() + ": " + std::to_string(digest.bytes) + " bytes, the summary says " +
           std::to_string(log->value("bytes", std::uint64_t{0}));
  }
  if (crc32_text(digest.crc32) != log->value("crc32", std::string())) {
    return file.string() + ": CRC-32 " + crc32_text(digest.crc32) + ", the summary says " +
           log->value("crc32", std::string());
  }
  return {};
}

}  // namespace delta
