#include "delta/commands/identify_command.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <sstream>

#include <boost/math/special_functions/gamma.hpp>

#include "delta/commands/config.hpp"
#include "delta/identify/recording.hpp"
#include "delta/io/output_files.hpp"
#include "delta/errors.hpp"
#include "delta/io/escape.hpp"
#include "delta/io/input_files.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/io/schemas.hpp"
#include "delta/version.hpp"

namespace delta {

namespace {

nlohmann::json split_json(const SplitEstimate& split) {
  nlohmann::json out;
  out["verdict"] = split.verdict;
  if (split.identifiable) {
    out["value"] = split.value;
    out["std"] = split.std;
    out["ci95"] = {split.ci95_low, split.ci95_high};
    out["std_ordinary"] = split.std_ordinary;
    out["ci95_ordinary"] = {split.ci95_ordinary_low, split.ci95_ordinary_high};
  } else {
    out["value"] = nullptr;
    out["std"] = nullptr;
    out["ci95"] = nullptr;
    out["reason"] = split.reason;
  }
  return out;
}

nlohmann::json models_json(const std::vector<ModelFit>& models, bool with_parameters) {
  nlohmann::json out = nlohmann::json::object();
  const auto& info = parameter_info();
  for (const ModelFit& model : models) {
    nlohmann::json m;
    m["description"] = model.description;
    m["fitted_parameters"] = model.fitted_parameters;
    m["torque_rms_Nm"] = vector_json(model.torque_rms);
    m["relative_rms"] = model.relative_rms;
    if (with_parameters) {
      nlohmann::json p;
      for (int j = 0; j < kParameterCount; ++j) p[std::string(info[static_cast<std::size_t>(j)].name)] = model.parameters[j];
      p["k"] = model.rod_coupling;
      m["parameters"] = p;
    }
    out[model.name] = m;
  }
  return out;
}

// How the logged derivative columns compare with the Savitzky–Golay derivatives of theta.
nlohmann::json derivative_check_json(const DerivativeAgreement& check) {
  nlohmann::json out = {{"checked", check.checked}, {"agree", check.agree()}};
  if (!check.checked) {
    out["reason"] = check.reason;
    return out;
  }
  out["rms_difference"] = {check.rms_difference[0], check.rms_difference[1]};
  out["allowed"] = {check.allowed[0], check.allowed[1]};
  out["logged_rms"] = {check.logged_rms[0], check.logged_rms[1]};
  out["theta_noise_rad"] = check.theta_noise_rad;
  return out;
}

// The dimensions as a user gives them (GeometryParameters), recovered from the geometry.
nlohmann::json geometry_json(const Geometry& geometry) {
  nlohmann::json angles = nlohmann::json::array();
  for (const Eigen::Vector3d& radial : geometry.radial) {
    double degrees = std::atan2(radial.y(), radial.z()) * 180.0 / M_PI;  // u_i = (0, sin φ_i, cos φ_i)
    if (degrees < 0) degrees += 360.0;
    angles.push_back(degrees);
  }
  return {{"base_radius", geometry.base_radius},
          {"platform_radius", geometry.platform_radius},
          {"disk_radius", geometry.disk_radius},
          {"rod_length", geometry.rod_length},
          {"arm_angles_deg", angles}};
}

}  // namespace

Mechanism load_mechanism(const std::optional<std::filesystem::path>& config, const std::vector<std::string>& overrides) {
  Mechanism mechanism;
  if (!config) {
    if (!overrides.empty()) throw InputError("--set " + overrides.front() + ": needs a --config to apply it to");
    mechanism.geometry = make_geometry(GeometryParameters{});
    mechanism.source = "default mechanism (docs/model.md §1): no --config given";
    return mechanism;
  }
  // A run's summary.json carries the config it ran as `config`.
  nlohmann::json document = read_json_file(*config);
  if (document.is_object() && document.contains("tracking_error_m") && document.contains("config") &&
      document["config"].is_object()) {
    document = nlohmann::json(document["config"]);
  }
  if (!document.is_object()) throw InputError(config->string() + ": expected a JSON object at the top level");
  if (const std::string kind = other_delta_sim_file(document); !kind.empty()) {
    std::string instead = "expected the mechanism: a config, a run's config.json or its summary.json";
    if (document.contains("base") && document["base"].is_string()) {
      instead = "give its base config, " + shown_text(document["base"].get<std::string>(), 80) + " (relative to " +
                (config->parent_path().empty() ? std::string("it") : config->parent_path().string()) + ")";
    }
    throw InputError("--config " + config->string() + ": is " + kind + "; " + instead);
  }
  for (const std::string& assignment : overrides) apply_override(document, assignment);
  std::optional<double> control_period;
  if (document.contains("controller") && document["controller"].is_object() && document["controller"].contains("period") &&
      document["controller"]["period"].is_number()) {
    control_period = document["controller"]["period"].get<double>();
  }
  // Only the mechanism matters here: what the run did (and the files it read) does not.
  for (const char* key : {"trajectory", "controller", "initial", "duration", "output", "metrics", "sensors"}) document.erase(key);
  const LoadedConfig loaded = read_config(document, config->string(), config->parent_path());
  mechanism = mechanism_of(loaded);
  mechanism.control_period_s = control_period;
  mechanism.warnings = loaded.warnings;
  mechanism.source = config->string();
  for (const std::string& assignment : overrides) mechanism.source += " --set " + shown_text(assignment);
  return mechanism;
}

Mechanism mechanism_of(const LoadedConfig& loaded) {
  Mechanism mechanism;
  const Plant& plant = loaded.scenario.plant;
  mechanism.geometry = plant.model.geometry;
  mechanism.gravity = plant.model.gravity;
  mechanism.masses = loaded.plant_masses;
  mechanism.disk = loaded.plant_disk;
  mechanism.rotor_inertia = plant.actuator.rotor_inertia.mean();
  mechanism.coulomb_velocity = plant.actuator.coulomb_velocity;
  mechanism.source = loaded.source;
  return mechanism;
}

namespace {

// What the fit assumes of a mechanism (not where it came from), as the report states it.
nlohmann::json mechanism_json(const Mechanism& mechanism) {
  auto optional_number = [](const std::optional<double>& value) { return value ? nlohmann::json(*value) : nlohmann::json(nullptr); };
  nlohmann::json json = {{"gravity", mechanism.gravity},
                         {"masses",
                          {{"platform", mechanism.masses.platform},
                           {"long_rod", mechanism.masses.long_rod},
                           {"short_rod", mechanism.masses.short_rod},
                           {"half_disk", mechanism.masses.half_disk}}},
                         {"rotor_inertia", mechanism.rotor_inertia},
                         {"coulomb_velocity", mechanism.coulomb_velocity},
                         {"geometry", geometry_json(mechanism.geometry)}};
  if (mechanism.disk.inertia || mechanism.disk.centroid) {
    json["disk"] = {{"inertia", optional_number(mechanism.disk.inertia)}, {"centroid", optional_number(mechanism.disk.centroid)}};
  }
  return json;
}

// "" when the fit sees the same mechanism in both, else the first difference ("masses.long_rod: 0.03 vs 0.05").
std::string mechanism_difference(const Mechanism& a, const Mechanism& b) {
  const nlohmann::json left = mechanism_json(a), right = mechanism_json(b);
  const nlohmann::json patch = nlohmann::json::diff(left, right);
  if (patch.empty()) return {};
  const nlohmann::json::json_pointer where(patch.front()["path"].get<std::string>());
  std::string path = where.to_string().substr(1);
  for (char& c : path) c = c == '/' ? '.' : c;
  const nlohmann::json mine = left.contains(where) ? left[where] : nlohmann::json(), theirs = right.contains(where) ? right[where] : nlohmann::json();
  return path + ": " + mine.dump() + " vs " + theirs.dump();
}

}  // namespace

std::optional<std::filesystem::path> run_config_beside(const std::filesystem::path& log) {
  std::error_code error;
  for (const char* name : {"config.json", "summary.json"}) {
    const std::filesystem::path candidate = log.parent_path() / name;
    if (std::filesystem::is_regular_file(candidate, error)) return candidate;
  }
  return std::nullopt;
}

namespace {

// The first bytes of a regular file, to tell JSON from CSV without reading a long log.
std::string file_start(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string start(4096, '\0');
  in.read(start.data(), static_cast<std::streamsize>(start.size()));
  start.resize(static_cast<std::size_t>(in.gcount()));
  return start;
}

constexpr const char* kWhatIdentifyReads =
    "identify reads a log (CSV with t, theta1..3, tau1..3): a run's log.csv, its folder or its summary.json, or a "
    "recording of the device";

}  // namespace

namespace {

std::array<std::string, 3> three_columns(JsonReader& part, const std::string& where) {
  const nlohmann::json* columns = part.raw("columns");
  if (!columns || !columns->is_array() || columns->size() != 3) {
    throw InputError(part.source() + ": " + where + ".columns: expected three column names, one per joint");
  }
  std::array<std::string, 3> names;
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(*columns)[i].is_string() || (*columns)[i].get<std::string>().empty()) {
      throw InputError(part.source() + ": " + where + ".columns[" + std::to_string(i) + "]: expected a column name");
    }
    names[i] = (*columns)[i].get<std::string>();
  }
  return names;
}

Eigen::Vector3d signs(JsonReader& part, const std::string& where) {
  const Eigen::Vector3d sign = part.vector3("sign", Eigen::Vector3d::Ones(), Range::closed(-1, 1), true);
  for (int i = 0; i < 3; ++i) {
    if (std::abs(sign[i]) != 1) throw InputError(part.source() + ": " + where + ".sign: expected 1 or -1 per joint");
  }
  return sign;
}

}  // namespace

// What a recording's device can have: an encoder of 1 to 2^32 counts a turn, a reduction of
// 1:1000 to 10000:1, a motor's K_t of 1 uN*m/A to 1000 N*m/A. Outside, a value is a slip (an
// exponent, a unit) that would make every angle the same or every torque zero.
constexpr double kMaxCountsPerRev = 4294967296.0;
const Range kPlausibleRatio = Range::closed(1e-3, 1e4);
const Range kPlausibleTorqueConstant = Range::closed(1e-6, 1e3);

// One column is one quantity: a column named twice (two joints' angles, an angle and a torque,
// the time and an angle) is a slip in the map, which the fit would take silently.
void require_distinct_columns(const RecordingMap& map) {
  std::vector<std::pair<std::string, std::string>> named;  // (key, column)
  if (!map.time_column.empty()) named.emplace_back("time.column", map.time_column);
  for (std::size_t i = 0; i < 3; ++i) named.emplace_back("theta.columns[" + std::to_string(i) + "]", map.theta_columns[i]);
  for (std::size_t i = 0; i < 3; ++i) named.emplace_back("torque.columns[" + std::to_string(i) + "]", map.torque_columns[i]);
  for (std::size_t a = 0; a < named.size(); ++a) {
    for (std::size_t b = a + 1; b < named.size(); ++b) {
      if (named[a].second != named[b].second) continue;
      throw InputError(map.source + ": " + named[b].first + " = \"" + visible_text(shown_text(named[b].second, 60)) + "\" is also " +
                       named[a].first + ": each column holds one quantity; give each its own column");
    }
  }
}

RecordingMap read_recording_map(const std::filesystem::path& file) {
  const nlohmann::json document = read_json_file(file);
  RecordingMap map;
  map.source = input_name(file);
  if (const std::string kind = delta_sim_file_kind(document); !kind.empty() && !kind.starts_with("a recording map")) {
    throw InputError(map.source + ": is " + kind + ", not a recording map (--recording takes a map of a lab's columns: "
                     "{\"time\": ..., \"theta\": ..., \"torque\": ...}, docs/formats.md)");
  }
  std::vector<std::string> problems = schema_problems(document, SchemaId::recording);
  if (!problems.empty()) {
    for (std::string& line : problems) line = map.source + ": " + line;
    throw InputProblems(std::move(problems));
  }
  nlohmann::json resolved;
  JsonReader root(document, "", map.source, resolved);
  root.raw("$schema");
  root.raw("description");
  {
    JsonReader time = root.object("time");
    if (time.has("column")) {
      map.time_column = time.text("column", "");
      const std::string unit = time.text("unit", "s", {"s", "ms", "us"});
      map.seconds_per_unit = unit == "ms" ? 1e-3 : unit == "us" ? 1e-6 : 1.0;
    } else {
      map.rate_hz = time.required_number("rate_hz", Range::positive());
    }
    time.finish();
  }
  {
    JsonReader theta = root.object("theta");
    map.theta_columns = three_columns(theta, "theta");
    const std::string unit = theta.text("unit", "rad", {"rad", "deg", "counts"});
    map.theta_unit = unit == "deg" ? RecordingMap::AngleUnit::deg : unit == "counts" ? RecordingMap::AngleUnit::counts : RecordingMap::AngleUnit::rad;
    map.theta_sign = signs(theta, "theta");
    if (map.theta_unit == RecordingMap::AngleUnit::counts) {
      map.counts_per_rev = theta.required_number("counts_per_rev", Range::closed(1, kMaxCountsPerRev));
      map.theta_ratio = theta.vector3("ratio", Eigen::Vector3d::Ones(), kPlausibleRatio, true);
      map.zero_counts = theta.vector3("zero_counts", Eigen::Vector3d::Zero(), Range::any(), true);
      map.counter_bits = static_cast<int>(theta.integer("counter_bits", 0, Range::closed(8, 63)));
    }
    map.zero_theta_rad = theta.vector3("zero_theta_deg", Eigen::Vector3d::Zero(), Range::any(), true) * std::numbers::pi / 180;
    theta.finish();
  }
  {
    JsonReader torque = root.object("torque");
    map.torque_columns = three_columns(torque, "torque");
    const std::string unit = torque.text("unit", "N*m", {"N*m", "mN*m", "A"});
    map.torque_unit = unit == "A" ? RecordingMap::TorqueUnit::ampere
                      : unit == "mN*m" ? RecordingMap::TorqueUnit::millinewton_metre
                                       : RecordingMap::TorqueUnit::newton_metre;
    map.torque_sign = signs(torque, "torque");
    if (map.torque_unit == RecordingMap::TorqueUnit::ampere) {
      map.torque_constant = torque.vector3("torque_constant", Eigen::Vector3d::Zero(), kPlausibleTorqueConstant, true);
      if (!(map.torque_constant.array() > 0).all()) {
        throw InputError(map.source + ": torque.torque_constant: missing (K_t [N*m/A] of each motor: unit A needs it)");
      }
      map.torque_ratio = torque.vector3("ratio", Eigen::Vector3d::Ones(), kPlausibleRatio, true);
      map.efficiency = torque.vector3("efficiency", Eigen::Vector3d::Ones(), {0, 1, true, false}, true);
    }
    map.torque_offset_Nm = torque.vector3("offset_Nm", Eigen::Vector3d::Zero(), Range::any(), true);
    torque.finish();
  }
  root.finish();
  require_distinct_columns(map);
  return map;
}

std::filesystem::path identify_log_file(const std::filesystem::path& given) {
  namespace fs = std::filesystem;
  std::error_code error;
  const std::string name = given.string();
  if (fs::is_directory(given, error)) {
    for (const char* log : {"log.csv", "log.csv.gz"}) {
      if (fs::is_regular_file(given / log, error)) return given / log;
    }
    if (fs::exists(given / "sweep-manifest.json", error)) {
      throw InputError(name + ": is a sweep's folder; identify fits one run's log: " + (given / "run-K/log.csv").string() +
                       " (kept when the sweep file says \"keep_logs\": true)");
    }
    if (fs::exists(given / "workspace-summary.json", error)) {
      throw InputError(name + ": is a workspace map's folder (delta-sim workspace), not a run; " + kWhatIdentifyReads);
    }
    if (fs::exists(given / "summary.json", error)) {
      throw InputError(name + ": is a run's folder without a log (a sweep's run without \"keep_logs\": true?); " +
                       kWhatIdentifyReads);
    }
    throw InputError(name + ": is a folder with no log.csv or log.csv.gz in it; " + kWhatIdentifyReads);
  }
  if (!fs::is_regular_file(given, error)) return given;  // the reader says what is wrong with it
  const std::string start = file_start(given);
  const std::size_t first = start.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || start[first] != '{') return given;  // CSV (or gzip): the reader's
  const nlohmann::json document = read_json_file(given);
  if (document.contains("tracking_error_m") && document.contains("log")) {  // a run's summary.json
    const nlohmann::json& log = document["log"];
    if (!log.is_object() || !log.contains("file") || !log["file"].is_string()) {
      throw InputError(name + ": is the summary of a run that kept no log (\"log\": null); " + kWhatIdentifyReads);
    }
    const std::string file = log["file"].get<std::string>();
    if (file.empty() || file.find('/') != std::string::npos || file == "." || file == "..") {
      throw InputError(name + ": log.file = " + shown_text(file, 60) + ": expected a file name beside the summary");
    }
    return given.parent_path() / file;
  }
  if (const std::string kind = other_delta_sim_file(document); !kind.empty()) {
    throw InputError(name + ": is " + kind + ", not a log; " + kWhatIdentifyReads);
  }
  throw InputError(name + ": is JSON (a config?), not a log: give it as --config, and as LOG the log.csv that `delta-sim run " +
                   name + " --out DIR` writes (DIR/log.csv)");
}

std::filesystem::path identify_config_file(const std::filesystem::path& given) {
  std::error_code error;
  if (!std::filesystem::is_directory(given, error)) return given;
  for (const char* name : {"config.json", "summary.json"}) {
    if (std::filesystem::is_regular_file(given / name, error)) return given / name;
  }
  throw InputError("--config " + given.string() + ": is a folder with no config.json or summary.json (expected a config, "
                   "or a run's folder, config.json or summary.json)");
}

namespace {

// Stamps that jitter by more than this share of the period, or gaps, are said in a note.
constexpr double kNotableJitter = 1e-3;

// What was done with a log's time stamps, in words.
std::string sampling_handling(const IdentificationLog& log) {
  const SamplingSurvey& s = log.sampling();
  const double period = s.period_s;
  std::string text = "samples on the grid of the period " + format_number(period, 6) + " s (" +
                     format_number(1 / period, 6) + " Hz)";
  if (s.jitter_max_s > kNotableJitter * period) {
    text += "; the stamps jitter " + format_number(s.jitter_rms_s * 1e6, 3) + " us rms, " + format_number(s.jitter_max_s * 1e6, 3) +
            " us at most (" + format_number(100 * s.jitter_max_s / period, 2) +
            "% of the period), read as the logger's clock jitter: each sample is taken at its tick";
  } else {
    text += "; the stamps are evenly spaced";
  }
  if (s.gaps > 0) {
    text += "; " + std::to_string(s.gaps) + " gap(s) (" + std::to_string(s.missing_samples) + " missing sample(s)) cut the " +
            std::to_string(s.rows) + " rows into " + std::to_string(s.segments) +
            " segments, differentiated apart (never across a gap), each losing its first and last " +
            std::to_string(log.differentiator().half_width) + " rows";
  }
  return text;
}

// The same as a note, when the stamps needed handling (jitter or gaps); else empty.
std::string sampling_note(const IdentificationLog& log) {
  const SamplingSurvey& s = log.sampling();
  if (!s.surveyed || (s.gaps == 0 && s.jitter_max_s <= kNotableJitter * s.period_s)) return {};
  return log.source() + ": " + sampling_handling(log) + "; " + std::to_string(log.size()) + " samples used";
}

}  // namespace

nlohmann::json make_identify_report(const IdentifyRequest& request, const Mechanism& mechanism,
                                    const IdentificationLog& log, const std::string& source,
                                    const IdentifyOutcome& outcome) {
  const IdentificationResult& r = outcome.result;
  const auto& info = parameter_info();
  nlohmann::json report;
  report["version"] = kVersion;
  report["log"] = source;
  // The map a recording was read through (plot reads the log again through it).
  report["recording"] = request.read.recording ? nlohmann::json(request.read.recording->source) : nlohmann::json(nullptr);
  report["samples"] = r.samples;
  report["window"] = {r.t_from, r.t_to};
  nlohmann::json derivatives;
  if (log.derivatives() == DerivativeSource::logged) {
    derivatives["source"] = "logged";
    derivatives["check"] = derivative_check_json(log.logged_check());
  } else {
    derivatives["source"] = "savitzky_golay";
    derivatives["order"] = log.differentiator().order;
    derivatives["half_width"] = log.differentiator().half_width;
    derivatives["window_s"] = (2 * log.differentiator().half_width + 1) * log.sample_period_s();
    derivatives["cutoff_hz"] = log.cutoff_hz();
    derivatives["torque_hold_s"] = log.torque_hold_s();
    const SamplingSurvey& sampling = log.sampling();
    derivatives["sampling"] = {{"period_s", sampling.period_s},       {"jitter_rms_s", sampling.jitter_rms_s},
                               {"jitter_max_s", sampling.jitter_max_s}, {"gaps", sampling.gaps},
                               {"missing_samples", sampling.missing_samples}, {"segments", sampling.segments},
                               {"rows", sampling.rows},                 {"handling", sampling_handling(log)}};
  }
  derivatives["sample_period_s"] = log.sample_period_s();
  report["derivatives"] = derivatives;
  report["mechanism"] = mechanism_json(mechanism);
  report["mechanism"]["source"] = mechanism.source;
  auto optional_number = [](const std::optional<double>& value) { return value ? nlohmann::json(*value) : nlohmann::json(nullptr); };
  report["requested_window"] = {optional_number(request.read.from_s), optional_number(request.read.to_s)};
  report["loss"] = {{"type", loss_name(request.options.loss)}, {"scale", request.options.loss.scale}};
  report["friction"] = request.options.friction;
  report["covariance"] = {{"method", "newey-west bartlett"},
                          {"lag_samples", r.covariance_lag},
                          {"lag_s", static_cast<double>(r.covariance_lag) * log.sample_period_s()},
                          {"plug_in_samples", r.covariance_plug_in},
                          {"correlated_samples", r.covariance_correlated}};

  nlohmann::json parameters = nlohmann::json::object();
  nlohmann::json not_identifiable = nlohmann::json::array();
  for (int j = 0; j < kParameterCount; ++j) {
    const ParameterEstimate& p = r.parameters[static_cast<std::size_t>(j)];
    if (!p.fitted) continue;
    const std::string name(info[static_cast<std::size_t>(j)].name);
    nlohmann::json entry;
    entry["unit"] = info[static_cast<std::size_t>(j)].unit;
    entry["identifiable"] = p.identifiable;
    if (p.identifiable) {
      entry["value"] = p.value;
      entry["std"] = p.std;
      entry["std_ordinary"] = p.std_ordinary;
      entry["at_bound"] = p.at_bound;
    } else {
      entry["value"] = nullptr;
      entry["std"] = nullptr;
      entry["reason"] = p.reason;
      not_identifiable.push_back(name);
    }
    parameters[name] = entry;
  }
  report["parameters"] = parameters;
  report["not_identifiable"] = not_identifiable;
  report["condition_number"] = std::isfinite(r.condition_number) ? nlohmann::json(r.condition_number) : nlohmann::json(nullptr);
  report["residual_rms_Nm"] = vector_json(r.residual_rms);
  report["torque_rms_Nm"] = vector_json(r.torque_rms);
  report["rod_split"] = {{"paper", kPaperRodSplit},
                         {"tolerance", request.options.split_tolerance},
                         {"joint", split_json(r.joint)},
                         {"inertial", split_json(r.inertial)},
                         {"gravity", split_json(r.gravity)},
                         {"verdict", r.joint.verdict},
                         {"doubts", r.doubts},
                         {"statement", r.split_statement}};
  report["models"] = models_json(r.models, true);
  report["statements"] = r.statements;
  if (outcome.validation) {
    report["validation"] = {{"log", request.validate->string()},
                            {"samples", outcome.validation_samples},
                            {"models", models_json(*outcome.validation, false)}};
  }
  if (!outcome.per_log.empty()) {
    nlohmann::json logs = nlohmann::json::array();
    for (const LogSplits& log : outcome.per_log) {
      logs.push_back({{"log", log.log},
                      {"samples", log.samples},
                      {"window", {log.t_from, log.t_to}},
                      {"joint", split_json(log.joint)},
                      {"inertial", split_json(log.inertial)},
                      {"gravity", split_json(log.gravity)}});
    }
    report["logs"] = logs;
    const auto agreement_json = [](const SplitAgreement& a) {
      if (!a.tested) return nlohmann::json{{"tested", false}};
      return nlohmann::json{{"tested", true}, {"range", {a.low, a.high}}, {"weighted_mean", a.weighted_mean},
                            {"chi2", a.chi2}, {"degrees_of_freedom", a.degrees_of_freedom}, {"p_value", a.p_value},
                            {"consistent", a.consistent}};
    };
    report["across_logs"] = {{"inertial", agreement_json(outcome.inertial_agreement)},
                             {"gravity", agreement_json(outcome.gravity_agreement)},
                             {"statement", outcome.agreement_statement}};
  }
  if (outcome.transient) {
    const StartupTransient& t = outcome.transient->transient;
    report["startup_transient"] = {{"peak_error_rad", t.peak_rad},
                                   {"settled_error_rad", t.settled_rad},
                                   {"settles_at_s", t.settles_at_s},
                                   {"suggested_from_s", t.suggested_from_s},
                                   {"joint_split_from_suggested", split_json(outcome.transient->steady_joint)}};
  } else {
    report["startup_transient"] = nullptr;
  }
  report["ceres"] = {{"iterations", r.ceres_iterations}, {"restarted_from_active_set", r.ceres_restarted}};
  report["wall_time_s"] = outcome.wall_time_s;
  return report;
}

SplitAgreement split_agreement(const std::vector<const SplitEstimate*>& estimates, double tolerance) {
  SplitAgreement agreement;
  double weights = 0, weighted = 0;
  std::vector<const SplitEstimate*> known;
  for (const SplitEstimate* estimate : estimates) {
    if (estimate->identifiable && estimate->std > 0) known.push_back(estimate);
  }
  if (known.size() < 2) return agreement;
  agreement.tested = true;
  agreement.low = agreement.high = known.front()->value;
  for (const SplitEstimate* estimate : known) {
    const double w = 1.0 / (estimate->std * estimate->std);
    weights += w;
    weighted += w * estimate->value;
    agreement.low = std::min(agreement.low, estimate->value);
    agreement.high = std::max(agreement.high, estimate->value);
  }
  agreement.weighted_mean = weighted / weights;
  for (const SplitEstimate* estimate : known) {
    const double z = (estimate->value - agreement.weighted_mean) / estimate->std;
    agreement.chi2 += z * z;
  }
  agreement.degrees_of_freedom = static_cast<int>(known.size()) - 1;
  agreement.p_value = boost::math::gamma_q(0.5 * agreement.degrees_of_freedom, 0.5 * agreement.chi2);
  agreement.consistent = agreement.p_value >= 0.05 || agreement.high - agreement.low <= tolerance;
  return agreement;
}

namespace {

std::string agreement_text(std::size_t logs, const SplitAgreement& inertial, const SplitAgreement& gravity,
                           double tolerance) {
  const auto one = [tolerance](const char* name, const SplitAgreement& a) {
    if (!a.tested) return std::string(name) + " split: identifiable on fewer than two logs";
    const std::string verdict = !a.consistent       ? "it differs between the logs"
                                : a.p_value >= 0.05 ? "the same on every log"
                                                    : "the same on every log within the tolerance " + format_number(tolerance, 3);
    return std::string(name) + " split " + format_number(a.low, 4) + " to " + format_number(a.high, 4) + " (chi2 = " +
           format_number(a.chi2, 3) + " on " + std::to_string(a.degrees_of_freedom) + " dof, p = " +
           format_number(a.p_value, 2) + "): " + verdict;
  };
  return "across the " + std::to_string(logs) + " logs: " + one("inertial", inertial) + "; " + one("gravity", gravity) +
         (inertial.tested && !inertial.consistent ? "; the effective inertial split depends on the motion (docs/identification.md)" : "");
}

// The same log twice (by name, hard link or copy) would be counted as twice the data and narrow
// every interval: refused. Same file: device and inode; same content: size and CRC-32.
void refuse_duplicate_logs(const IdentifyRequest& request) {
  std::vector<std::filesystem::path> files{request.log};
  files.insert(files.end(), request.pooled_with.begin(), request.pooled_with.end());
  std::vector<std::pair<struct stat, FileDigest>> seen;
  for (const std::filesystem::path& file : files) {
    struct stat info {};
    if (stat(file.c_str(), &info) != 0) continue;  // the reader names a missing file
    const FileDigest digest = digest_file(file);
    for (std::size_t k = 0; k < seen.size(); ++k) {
      const bool same_file = seen[k].first.st_dev == info.st_dev && seen[k].first.st_ino == info.st_ino;
      const bool same_bytes = seen[k].second.bytes == digest.bytes && seen[k].second.crc32 == digest.crc32;
      if (same_file || same_bytes) {
        throw InputError(file.string() + ": is " + (same_file ? "the same file as " : "a copy of ") + files[k].string() +
                         " (" + (same_file ? "same device and inode" : "same size and CRC-32") +
                         "); pooling a log with itself would count its samples twice and narrow every interval");
      }
    }
    seen.emplace_back(info, digest);
  }
}

}  // namespace

IdentifyOutcome run_identification(const IdentifyRequest& request) {
  const auto start = std::chrono::steady_clock::now();
  // No --config: the mechanism of the run that wrote the log, if its folder says. With neither,
  // no answer is given from a mechanism nobody named.
  const std::optional<std::filesystem::path> beside = request.config ? std::nullopt : run_config_beside(request.log);
  if (!request.config && !beside && !request.default_mechanism) {
    IdentificationLog(request.log, request.read);  // what is wrong with the log itself comes first
    throw InputError(request.log.string() + ": no mechanism to fit it with: no --config, and no config.json or summary.json "
                     "beside the log; give the device's config (--config DEVICE.json), or --default-mechanism to fit "
                     "against the default device of docs/model.md §1 knowingly");
  }
  Mechanism mechanism = load_mechanism(request.config ? request.config : beside, request.overrides);
  if (request.coulomb_velocity) mechanism.coulomb_velocity = *request.coulomb_velocity;
  LogReadOptions read = request.read;
  if (!read.torque_hold_s) read.torque_hold_s = mechanism.control_period_s;
  const IdentificationLog log(request.log, read);
  // Least squares streams the samples (memory does not grow with the log); a robust loss
  // reweights every sample at every iteration, so it holds them in memory.
  const bool in_memory = request.options.loss.type != LossSettings::Type::none;
  const bool friction = request.options.friction;
  const auto source_of = [&](const std::vector<const IdentificationLog*>& logs,
                             double from) -> std::unique_ptr<RegressionSource> {
    if (in_memory) return std::make_unique<InMemoryRegression>(logs, mechanism, friction, from);
    return std::make_unique<StreamingRegression>(logs, mechanism, friction, from);
  };
  constexpr double kAll = -std::numeric_limits<double>::infinity();
  IdentifyOutcome outcome;
  outcome.warnings = mechanism.warnings;
  outcome.warnings.insert(outcome.warnings.end(), log.warnings().begin(), log.warnings().end());
  std::string source = log.source();
  std::vector<IdentificationLog> others;
  if (!request.pooled_with.empty()) {
    // Several logs: each alone, then all together.
    std::vector<const IdentificationLog*> logs = {&log};
    refuse_duplicate_logs(request);
    for (const std::filesystem::path& file : request.pooled_with) {
      if (!request.config) {
        // Each log's own mechanism (the run beside it, else the default): pooled only if it is the first's.
        const std::optional<std::filesystem::path> its = run_config_beside(file);
        if (!its && !request.default_mechanism) {
          throw InputError(file.string() + ": no mechanism to fit it with: no config.json or summary.json beside it; "
                           "give --config (the mechanism of every log), or --default-mechanism");
        }
        Mechanism other = load_mechanism(its, request.overrides);
        if (request.coulomb_velocity) other.coulomb_velocity = *request.coulomb_velocity;
        if (const std::string difference = mechanism_difference(mechanism, other); !difference.empty()) {
          throw InputError(file.string() + ": its mechanism (" + (its ? "from " + its->string() : "the default, no config beside it") +
                           ") is not " + request.log.string() + "'s (" + (beside ? "from " + beside->string() : "the default") +
                           "): " + difference + "; logs are pooled only when they come from one mechanism (identify them "
                           "one by one, or give --config to fit every log with one mechanism)");
        }
      }
      others.emplace_back(file, read);
      const IdentificationLog& other = others.back();
      outcome.warnings.insert(outcome.warnings.end(), other.warnings().begin(), other.warnings().end());
      if (!other.logged_check().agree()) {
        outcome.warnings.push_back(other.source() + ": " + derivative_disagreement(other.logged_check()));
      }
      source += " + " + other.source();
    }
    for (const IdentificationLog& other : others) logs.push_back(&other);
    std::vector<std::unique_ptr<RegressionSource>> alone;
    for (const IdentificationLog* each : logs) {
      alone.push_back(source_of({each}, kAll));
      const IdentificationResult r = identify(*alone.back(), mechanism, request.options);
      outcome.per_log.push_back(LogSplits{each->source(), r.samples, r.t_from, r.t_to, r.joint, r.inertial, r.gravity});
    }
    if (in_memory) {
      outcome.result = identify(*source_of(logs, kAll), mechanism, request.options);
    } else {
      std::vector<const StreamingRegression*> parts;
      for (const auto& part : alone) parts.push_back(static_cast<const StreamingRegression*>(part.get()));
      outcome.result = identify(StreamingRegression(parts), mechanism, request.options);
    }
    const double tolerance = request.options.split_tolerance;
    std::vector<const SplitEstimate*> inertial, gravity;
    for (const LogSplits& each : outcome.per_log) {
      inertial.push_back(&each.inertial);
      gravity.push_back(&each.gravity);
    }
    outcome.inertial_agreement = split_agreement(inertial, tolerance);
    outcome.gravity_agreement = split_agreement(gravity, tolerance);
    outcome.agreement_statement = agreement_text(outcome.per_log.size(), outcome.inertial_agreement, outcome.gravity_agreement, tolerance);
  } else {
    outcome.result = identify(*source_of({&log}, kAll), mechanism, request.options);
  }
  // A log fitted from its start that starts with a tracking transient: fit without it too.
  if (!request.read.from_s && request.pooled_with.empty()) {
    if (const std::optional<StartupTransient> transient = log.startup_transient()) {
      const std::unique_ptr<RegressionSource> steady = source_of({&log}, transient->suggested_from_s);
      if (steady->span().samples >= request.read.minimum_samples) {
        outcome.transient = TransientHint{*transient, identify(*steady, mechanism, request.options).joint};
      }
    }
  }
  if (request.config && !request.pooled_with.empty()) {
    outcome.result.statements.insert(outcome.result.statements.begin(),
                                     "--config " + request.config->string() + " is the mechanism of every log");
  } else if (beside) {
    outcome.result.statements.insert(outcome.result.statements.begin(),
                                     "no --config: the mechanism is that of the run that wrote the log, from " + beside->string() +
                                         (request.pooled_with.empty() ? "" : " (each log's own, the same for all)"));
  } else if (!request.config) {
    outcome.result.statements.insert(outcome.result.statements.begin(),
                                     "--default-mechanism: the regressor and the split test assume the default mechanism of docs/model.md §1 "
                                     "(geometry, g = 9.81, masses m_m 0.10, m_lp 0.03, m_sp 0.01, m_d 0.15 kg)");
  }
  {
    std::vector<const IdentificationLog*> read_logs{&log};
    for (const IdentificationLog& other : others) read_logs.push_back(&other);
    for (const IdentificationLog* each : read_logs) {
      if (const std::string note = sampling_note(*each); !note.empty()) outcome.result.statements.push_back(note);
    }
  }
  if (!log.logged_check().agree()) {
    const std::string warning = log.source() + ": " + derivative_disagreement(log.logged_check()) +
                                "; the fit trusts them (--estimate-derivatives fits from theta alone, --strict refuses)";
    outcome.warnings.push_back(warning);
    outcome.result.statements.push_back(warning);
  }
  if (request.validate) {
    const IdentificationLog other(*request.validate, read);
    if (!other.logged_check().agree()) {
      outcome.warnings.push_back(other.source() + ": " + derivative_disagreement(other.logged_check()));
    }
    const StreamingRegression data({&other}, mechanism, friction);
    std::vector<ModelFit> validation;
    for (const ModelFit& model : outcome.result.models) validation.push_back(evaluate_model(model, data.factors()));
    outcome.validation = validation;
    outcome.validation_samples = other.size();
  }
  outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  outcome.report = make_identify_report(request, mechanism, log, source, outcome);
  return outcome;
}

std::string identify_summary_text(const IdentifyOutcome& outcome) {
  const IdentificationResult& r = outcome.result;
  const auto& info = parameter_info();
  std::ostringstream out;
  out << "delta-sim identify: " << r.samples << " samples, t in [" << r.t_from << ", " << r.t_to
      << "] s, condition number " << format_number(r.condition_number, 3) << ", " << format_number(outcome.wall_time_s, 3)
      << " s\n";
  for (const std::string& doubt : r.doubts) out << "  DOUBT: " << doubt << "\n";  // before any number
  for (int j = 0; j < kParameterCount; ++j) {
    const ParameterEstimate& p = r.parameters[static_cast<std::size_t>(j)];
    if (!p.fitted) continue;
    out << "  " << info[static_cast<std::size_t>(j)].name << " = ";
    if (p.identifiable) {
      out << format_number(p.value, 6) << " +- " << format_number(p.std, 2) << " " << info[static_cast<std::size_t>(j)].unit
          << " (1 sigma)" << (p.at_bound ? " (at bound)" : "") << "\n";
    } else {
      out << "not identifiable\n";
    }
  }
  out << "  torque residual rms (free lumped fit): " << format_number(r.residual_rms[0], 3) << " "
      << format_number(r.residual_rms[1], 3) << " " << format_number(r.residual_rms[2], 3) << " N*m\n";
  for (const ModelFit& model : r.models) {
    out << "  model " << model.name << ": relative torque rms " << format_number(model.relative_rms, 3) << "\n";
  }
  if (outcome.validation) {
    for (const ModelFit& model : *outcome.validation) {
      out << "  validation " << model.name << ": relative torque rms " << format_number(model.relative_rms, 3) << "\n";
    }
  }
  for (const LogSplits& log : outcome.per_log) {
    const auto split = [](const SplitEstimate& e) {
      return e.identifiable ? format_number(e.value, 4) + " +- " + format_number(e.ci95_high - e.value, 2) + " (95%)" : std::string("n/a");
    };
    out << "  log " << log.log << ": " << log.samples << " samples, alpha " << split(log.joint) << ", alpha_I "
        << split(log.inertial) << ", alpha_G " << split(log.gravity) << "\n";
  }
  for (const std::string& statement : r.statements) out << "  note: " << statement << "\n";
  if (!outcome.agreement_statement.empty()) out << "  " << outcome.agreement_statement << "\n";
  out << (outcome.per_log.empty() ? "" : "Pooled: ") << r.split_statement << "\n";
  const std::string hint = transient_hint_text(outcome);
  if (!hint.empty()) out << hint << "\n";
  return out.str();
}

std::string transient_hint_text(const IdentifyOutcome& outcome) {
  if (!outcome.transient) return {};
  const StartupTransient& t = outcome.transient->transient;
  const auto split = [](const SplitEstimate& s) {
    return s.identifiable ? format_number(s.value, 5) + " +- " + format_number(s.ci95_high - s.value, 2) + " (95%, " + s.verdict + ")"
                          : std::string("not identifiable");
  };
  const std::string from = format_number(t.suggested_from_s, 3);
  return "hint: the log starts with a tracking transient (|theta - theta_d| " + format_number(t.peak_rad, 3) +
         " rad, within " + format_number(2 * t.settled_rad, 2) + " rad from t = " + format_number(t.settles_at_s, 4) +
         " s): alpha = " + split(outcome.result.joint) + " from t = " + format_number(outcome.result.t_from, 4) +
         ", " + split(outcome.transient->steady_joint) + " with --from " + from +
         "; to fit the steady motion only, add --from " + from + " (docs/identification.md)";
}

}  // namespace delta
