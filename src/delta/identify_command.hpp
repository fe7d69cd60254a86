#pragma once
// `delta-sim identify`: a log (and optionally a config and a validation log) → the
// identification report JSON (docs/model.md §4) and a short human summary.
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "delta/identify.hpp"

namespace delta {

struct IdentifyRequest {
  std::filesystem::path log;
  std::optional<std::filesystem::path> config;    // the mechanism; default docs/model.md §1's
  std::optional<std::filesystem::path> validate;  // a second log, not used in the fit
  std::optional<double> coulomb_velocity;         // ω_s [rad/s]; default the config's or 0.01
  LogReadOptions read;
  IdentifyOptions options;
};

struct IdentifyOutcome {
  IdentificationResult result;
  std::optional<std::vector<ModelFit>> validation;  // the models evaluated on the other log
  long validation_samples = 0;
  nlohmann::json report;
  double wall_time_s = 0;
  std::vector<std::string> warnings;  // for stderr: e.g. logged derivatives that disagree with theta
};

/// The mechanism described by a config's geometry, gravity and plant (masses, disk
/// overrides, rotor inertia, Coulomb smoothing), or docs/model.md §1's when no config is given.
Mechanism load_mechanism(const std::optional<std::filesystem::path>& config);

/// Reads the log(s), identifies, and builds the report. Throws InputError for bad input.
IdentifyOutcome run_identification(const IdentifyRequest& request);

/// The report document (schemas/identify-report.schema.json).
nlohmann::json make_identify_report(const IdentifyRequest& request, const Mechanism& mechanism,
                                    const IdentificationSamples& samples, const IdentifyOutcome& outcome);

/// A few lines for the terminal.
std::string identify_summary_text(const IdentifyOutcome& outcome);

}  // namespace delta
