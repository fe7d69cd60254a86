#include "delta/run.hpp"

#include <chrono>

#include "delta/csv.hpp"
#include "delta/errors.hpp"
#include "delta/version.hpp"

namespace delta {

namespace {
class CsvLogSink final : public LogSink {
 public:
  explicit CsvLogSink(const std::filesystem::path& file) : writer_(file, log_columns()) {}
  void write(const LogRow& row) override {
    double values[22];
    flatten(row, values);
    writer_.write_row(values, 22);
  }
  void commit() { writer_.commit(); }

 private:
  CsvWriter writer_;
};

nlohmann::json vector_json(const Eigen::Vector3d& v) { return {v[0], v[1], v[2]}; }
}  // namespace

nlohmann::json make_summary(const LoadedConfig& config, const RunOutcome& outcome, double wall_time_s) {
  const TrackingMetrics& m = outcome.metrics;
  nlohmann::json summary;
  summary["status"] = outcome.ok ? "ok" : "failed";
  if (!outcome.ok) summary["error"] = outcome.error;
  summary["duration"] = config.scenario.duration_s;
  summary["simulated_time"] = outcome.simulated_s;
  summary["steps"] = outcome.steps;
  summary["wall_time_s"] = wall_time_s;
  summary["tracking_error_m"] = {{"rms", m.rms},
                                 {"max", m.max},
                                 {"settled_rms", m.settled_rms},
                                 {"settled_max", m.settled_max},
                                 {"settle_time", config.scenario.settle_time_s},
                                 {"samples", m.samples},
                                 {"settled_samples", m.settled_samples}};
  summary["max_abs_torque_Nm"] = vector_json(m.max_abs_torque);
  summary["settled_max_abs_torque_Nm"] = vector_json(m.settled_max_abs_torque);
  summary["right_hand_side_evaluations"] = outcome.right_hand_side_evaluations;
  summary["config_file"] = config.source;
  summary["config"] = config.resolved;
  summary["version"] = kVersion;
  return summary;
}

RunReport run_to_directory(const LoadedConfig& config, const std::filesystem::path& directory,
                           const std::function<void(double)>& progress) {
  std::vector<std::string> problems = scenario_problems(config.scenario);
  if (!problems.empty()) {
    for (std::string& line : problems) line = config.source + ": " + line;
    throw InputProblems(std::move(problems));
  }
  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error) throw InputError(directory.string() + ": cannot create the output folder: " + error.message());

  RunReport report;
  report.log_file = directory / "log.csv";
  report.summary_file = directory / "summary.json";
  const auto start = std::chrono::steady_clock::now();
  {
    CsvLogSink sink(report.log_file);
    report.outcome = simulate(config.scenario, &sink, progress);
    sink.commit();
  }
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report.summary = make_summary(config, report.outcome, report.wall_time_s);
  write_file_atomically(report.summary_file, report.summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  return report;
}

}  // namespace delta
