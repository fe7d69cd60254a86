#pragma once
// `delta-sim identify`: a log (and optionally a config and a validation log) → the
// identification report JSON (docs/model.md §4) and a short human summary.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "delta/identify.hpp"

namespace delta {

struct IdentifyRequest {
  std::filesystem::path log;
  std::optional<std::filesystem::path> config;    // the mechanism: a config, a run's config.json or
                                                  // summary.json; default the run's beside the log,
                                                  // else docs/model.md §1's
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

struct IdentifyOutcome {
  IdentificationResult result;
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

/// The config of the run that wrote `log`, if its folder holds one (config.json, else
/// summary.json), for an identify given no --config.
std::optional<std::filesystem::path> run_config_beside(const std::filesystem::path& log);

/// Reads the log(s), identifies, and builds the report. Throws InputError for bad input.
IdentifyOutcome run_identification(const IdentifyRequest& request);

/// The report document (schemas/identify-report.schema.json).
nlohmann::json make_identify_report(const IdentifyRequest& request, const Mechanism& mechanism,
                                    const IdentificationSamples& samples, const IdentifyOutcome& outcome);

/// A few lines for the terminal.
std::string identify_summary_text(const IdentifyOutcome& outcome);

/// One line, when the log starts with a transient: the split both ways and the --from to give.
std::string transient_hint_text(const IdentifyOutcome& outcome);

}  // namespace delta
