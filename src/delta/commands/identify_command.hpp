#pragma once
// `delta-sim identify`: a log (and optionally a config and a validation log) → the
// identification report JSON (docs/model.md §4) and a short human summary.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "delta/commands/config.hpp"
#include "delta/identify/recording.hpp"
#include "delta/identify/identify.hpp"

namespace delta {

struct IdentifyRequest {
  std::filesystem::path log;
  std::vector<std::filesystem::path> pooled_with;  // more logs of the same mechanism: fitted
                                                   // each alone and all together (pooled)
  std::optional<std::filesystem::path> config;    // the mechanism: a config, a run's config.json or
                                                  // summary.json; default the run's beside the log,
                                                  // else docs/model.md §1's
  bool default_mechanism = false;                 // --default-mechanism: with no config anywhere, fit
                                                  // against docs/model.md §1's device knowingly
                                                  // (without it, no mechanism is an InputError)
  std::vector<std::string> overrides;             // --set KEY=VALUE on that config, as for run
  std::optional<std::filesystem::path> validate;  // a second log, not used in the fit
  std::optional<double> coulomb_velocity;         // ω_s [rad/s]; default the config's or 0.01
  LogReadOptions read;
  IdentifyOptions options;
};

/// A start-up transient found in a log fitted from its start, and the split fitted without it.
struct TransientHint {
  StartupTransient transient;
  SplitEstimate steady_joint;  // the joint split fitted from transient.suggested_from_s
};

/// One log's splits when several are identified together.
struct LogSplits {
  std::string log;
  long samples = 0;
  double t_from = 0, t_to = 0;
  SplitEstimate joint, inertial, gravity;
};

/// Whether one split is the same on every log: the inverse-variance weighted mean, χ² of the
/// estimates about it (k − 1 degrees of freedom) and its p-value; consistent when p >= 0.05 or
/// the estimates all lie within the split tolerance of each other.
struct SplitAgreement {
  bool tested = false;  // at least two logs had the split identifiable
  double low = 0, high = 0, weighted_mean = 0, chi2 = 0, p_value = 1;
  int degrees_of_freedom = 0;
  bool consistent = false;
};
SplitAgreement split_agreement(const std::vector<const SplitEstimate*>& estimates, double tolerance);

struct IdentifyOutcome {
  IdentificationResult result;          // the one log's, or with several the pooled fit's
  std::vector<LogSplits> per_log;       // with several logs: each alone
  SplitAgreement inertial_agreement, gravity_agreement;
  std::string agreement_statement;      // with several logs: one line on the splits across them
  std::optional<TransientHint> transient;  // only when no --from was given
  std::optional<std::vector<ModelFit>> validation;  // the models evaluated on the other log
  long validation_samples = 0;
  nlohmann::json report;
  double wall_time_s = 0;
  std::vector<std::string> warnings;  // for stderr: e.g. logged derivatives that disagree with theta
};

/// The mechanism described by a config's geometry, gravity and plant (masses, disk
/// overrides, rotor inertia, Coulomb smoothing), or docs/model.md §1's when no config is given.
/// `config` may be a config, the config.json a run writes, or a run's summary.json (its resolved
/// config); `overrides` are applied to it as `run --set` does.
Mechanism load_mechanism(const std::optional<std::filesystem::path>& config,
                         const std::vector<std::string>& overrides = {});

/// The mechanism of a loaded config's plant (its geometry, gravity, masses, disk, actuator).
Mechanism mechanism_of(const LoadedConfig& loaded);

/// The config of the run that wrote `log`, if its folder holds one (config.json, else
/// summary.json), for an identify given no --config.
std::optional<std::filesystem::path> run_config_beside(const std::filesystem::path& log);

/// A LOG argument as users give it: a log file as it is; a run's folder: its log.csv (or
/// log.csv.gz); a run's summary.json: the log it names beside it. Anything else delta-sim makes
/// (a config, a sweep file or folder, a report, a workspace map) is an InputError saying what it
/// is and what identify reads instead.
std::filesystem::path identify_log_file(const std::filesystem::path& given);

/// Reads and checks a recording map (identify --recording; InputError naming the file and key).
RecordingMap read_recording_map(const std::filesystem::path& file);

/// A --config argument: a file as it is; a run's folder: its config.json (else summary.json).
std::filesystem::path identify_config_file(const std::filesystem::path& given);

/// Reads the log(s), identifies, and builds the report. Throws InputError for bad input.
IdentifyOutcome run_identification(const IdentifyRequest& request);

/// The report document (schemas/identify-report.schema.json).
/// `log` is the (first) log fitted, `source` the name of what was fitted ("a.csv + b.csv" pooled).
nlohmann::json make_identify_report(const IdentifyRequest& request, const Mechanism& mechanism,
                                    const IdentificationLog& log, const std::string& source,
                                    const IdentifyOutcome& outcome);

/// A few lines for the terminal.
std::string identify_summary_text(const IdentifyOutcome& outcome);

/// One line, when the log starts with a transient: the split both ways and the --from to give.
std::string transient_hint_text(const IdentifyOutcome& outcome);

}  // namespace delta
