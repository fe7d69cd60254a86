#include "delta/commands/sweep.hpp"

#include <cmath>
#include <map>
#include <mutex>
#include <fstream>
#include <random>
#include <sstream>

#include "delta/errors.hpp"
#include "delta/io/input_files.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/io/hash.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/io/output_files.hpp"
#include "delta/io/schemas.hpp"

namespace delta {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

constexpr double kMaxPoints = 1e7;  // far above any study; a typo in `steps` should not hang

// {from, to, steps}: evenly spaced, both ends exact; integers when the ends are and the step is.
std::vector<Json> range_values(const Json& range) {
  const long steps = range["steps"].get<long>();
  const double from = range["from"].get<double>();
  const double to = range["to"].get<double>();
  const bool integral = range["from"].is_number_integer() && range["to"].is_number_integer() &&
                        (steps == 1 || (range["to"].get<long>() - range["from"].get<long>()) % (steps - 1) == 0);
  std::vector<Json> values;
  for (long i = 0; i < steps; ++i) {
    const double value = steps == 1 ? from : i == steps - 1 ? to : from + (to - from) * static_cast<double>(i) / static_cast<double>(steps - 1);
    if (integral) {
      values.emplace_back(static_cast<long>(std::llround(value)));
    } else {
      values.emplace_back(value);
    }
  }
  return values;
}

// Uniform in [0, 1) from 53 random bits: the same on every platform (std::uniform_real_distribution
// is not specified bit for bit).
double unit_uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Uniform in [0, n) without modulo bias.
std::uint64_t bounded(std::mt19937_64& rng, std::uint64_t n) {
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % n;
  std::uint64_t x = rng();
  while (x >= limit) x = rng();
  return x % n;
}

SweepDefinition definition_from(const Json& resolved, const std::string& source) {
  SweepDefinition sweep;
  sweep.source = source;
  sweep.resolved = resolved;
  sweep.base = resolved["base"];
  sweep.base_directory = resolved["base_directory"].get<std::string>();
  const std::string mode = resolved["mode"].get<std::string>();
  sweep.mode = mode == "zip" ? SweepMode::zip : mode == "random" ? SweepMode::random : SweepMode::grid;
  sweep.samples = resolved["samples"].get<long>();
  sweep.seed = resolved["seed"].get<std::uint64_t>();
  sweep.latin_hypercube = resolved["latin_hypercube"].get<bool>();
  sweep.keep_logs = resolved["keep_logs"].get<bool>();
  sweep.keep_runs = resolved.value("keep_runs", true);
  sweep.transparency = resolved.value("transparency", Json());
  for (const Json& entry : resolved["parameters"]) {
    SweepParameter parameter;
    parameter.path = entry[0].get<std::string>();
    const Json& spec = entry[1];
    if (sweep.mode == SweepMode::random) {
      parameter.from = spec["from"].get<double>();
      parameter.to = spec["to"].get<double>();
    } else if (spec.is_array()) {
      parameter.values.assign(spec.begin(), spec.end());
    } else {
      parameter.values = range_values(spec);
    }
    sweep.parameters.push_back(std::move(parameter));
  }
  std::vector<std::string> paths;
  for (const SweepParameter& parameter : sweep.parameters) paths.push_back(parameter.path);
  if (sweep.base.is_object()) sweep.point_schema = std::make_shared<const SubtreeValidator>(SchemaId::config, sweep.base, paths);
  return sweep;
}

}  // namespace

namespace {

std::vector<std::string> prefixed(std::vector<std::string> lines, const std::string& prefix) {
  for (std::string& line : lines) line = prefix + line;
  return lines;
}

// The rules the schema cannot say, for a sweep file and a manifest alike: dotted paths, steps in
// grid and zip, lists of equal length in zip, {from <= to} only in random mode, a bounded grid.
// Returns the parameters in order as [path, spec] pairs.
Json checked_parameters(const nlohmann::ordered_json& parameters, const std::string& mode, const std::string& source) {
  auto fail = [&](const std::string& path, const std::string& message) -> void {
    throw InputError(source + ": " + path + ": " + message);
  };
  Json resolved = Json::array();
  std::size_t zip_length = 0;
  std::string zip_first;
  double points = 1;
  for (const auto& [path, ordered_spec] : parameters.items()) {
    const std::string where = "parameters." + path;
    if (path.empty() || path.front() == '.' || path.back() == '.' || path.find("..") != std::string::npos) {
      fail(where, "expected a dotted config path such as controller.kp");
    }
    const Json spec = Json::parse(ordered_spec.dump());
    if (spec.is_object() && spec.contains("from") && spec.contains("to")) {
      const double from = spec["from"].get<double>(), to = spec["to"].get<double>();
      if (!std::isfinite(from) || !std::isfinite(to) || !std::isfinite(to - from)) {
        fail(where, "from = " + format_number(from) + ", to = " + format_number(to) +
                        ": expected finite numbers less than 1.7e308 apart (the values between them must be numbers)");
      }
    }
    if (mode == "random") {
      if (spec.is_array()) fail(where, "random mode draws from an interval: give {\"from\": a, \"to\": b}, not a list");
      if (spec.contains("steps")) fail(where + ".steps", "only grid and zip use steps (random mode draws `samples` points)");
      if (!(spec["from"].get<double>() <= spec["to"].get<double>())) fail(where, "expected from <= to");
    } else if (spec.is_object() && !spec.contains("steps")) {
      fail(where + ".steps", "missing (expected how many values from `from` to `to`, at least 1)");
    }
    const std::size_t count = spec.is_array() ? spec.size() : spec.is_object() && spec.contains("steps") ? spec["steps"].get<std::size_t>() : 1;
    if (mode == "zip") {
      if (zip_first.empty()) {
        zip_first = path;
        zip_length = count;
      } else if (count != zip_length) {
        fail(where, "zip needs lists of equal length: " + std::to_string(count) + " values here, " +
                        std::to_string(zip_length) + " for " + zip_first);
      }
    }
    points *= static_cast<double>(count);
    resolved.push_back(Json::array({path, spec}));
  }
  if (mode == "grid" && points > kMaxPoints) {
    fail("parameters", "the grid has " + format_number(points, 4) + " points; at most " + format_number(kMaxPoints) + " are allowed");
  }
  return resolved;
}

// `"step": 500` reads naturally as a spacing, which a sweep file does not take: say what `steps`
// is, and the count that spacing gives, before the schema's plain "unknown key".
void explain_step_key(const Json& document, const std::string& source) {
  const Json* parameters = document.contains("parameters") ? &document["parameters"] : nullptr;
  if (!parameters || !parameters->is_object()) return;
  for (const auto& [path, spec] : parameters->items()) {
    if (!spec.is_object() || !spec.contains("step") || spec.contains("steps")) continue;
    std::string example;
    if (spec["step"].is_number() && spec.contains("from") && spec["from"].is_number() && spec.contains("to") &&
        spec["to"].is_number()) {
      const double from = spec["from"].get<double>(), to = spec["to"].get<double>(), step = spec["step"].get<double>();
      const double count = step > 0 ? (to - from) / step + 1 : 0;
      if (std::isfinite(count) && count >= 1 && std::abs(count - std::round(count)) < 1e-9 * count) {
        example = "; from " + format_number(from) + " to " + format_number(to) + " in steps of " + format_number(step) +
                  " is \"steps\": " + format_number(std::round(count));
      }
    }
    throw InputError(source + ": parameters." + path +
                     ".step: unknown key: a range is {from, to, steps}, where `steps` is how many values "
                     "(both ends included), not their spacing" + example);
  }
}

}  // namespace

SweepDefinition read_sweep(const fs::path& file) {
  const std::string source = file.string();
  const std::string text = read_text_file(file);
  const Json document = parse_json_text(text, source);
  if (!document.is_object()) throw InputError(source + ": expected a JSON object at the top level");
  if (!document.contains("base") && !document.contains("parameters")) {
    throw InputError(source + ": not a sweep file (it has neither `base` nor `parameters`; a config is run "
                              "with `delta-sim run`, swept with a sweep file naming it as its base)");
  }
  explain_step_key(document, source);
  std::vector<std::string> problems = schema_problems(document, SchemaId::sweep);
  if (!problems.empty()) throw InputProblems(prefixed(std::move(problems), source + ": "));
  const std::string mode = document.value("mode", "grid");

  Json resolved;
  resolved["mode"] = mode;
  resolved["samples"] = document.value("samples", 0L);
  resolved["seed"] = document.value("seed", std::uint64_t{1});
  resolved["latin_hypercube"] = document.value("latin_hypercube", false);
  resolved["keep_logs"] = document.value("keep_logs", false);
  // Stated only when given, so that a folder sweep's manifest and hash are what they were.
  if (document.contains("keep_runs")) resolved["keep_runs"] = document["keep_runs"].get<bool>();
  if (document.contains("transparency")) {
    Json request = document["transparency"];
    const Json defaults = {{"axes", {"x", "y", "z"}}, {"amplitude", 0.002}, {"band", {0.1, 30}}, {"frequencies", 13},
                           {"free_amplitude", 0.01}, {"compare", true}};
    for (const auto& [key, value] : defaults.items()) {
      if (!request.contains(key)) request[key] = value;
    }
    if (request["band"][0].get<double>() > request["band"][1].get<double>()) {
      throw InputError(source + ": transparency.band = " + request["band"].dump() + ": expected [LOW, HIGH] with LOW <= HIGH [Hz]");
    }
    resolved["transparency"] = request;
  }
  if (mode == "random" && !document.contains("samples")) {
    throw InputError(source + ": samples: missing (random mode draws `samples` points)");
  }

  // The base: a file (relative to the sweep file) or inline.
  const fs::path sweep_folder = fs::absolute(file).parent_path();
  if (document["base"].is_string()) {
    const fs::path base_file = sweep_folder / document["base"].get<std::string>();
    resolved["base"] = read_json_file(base_file);
    if (!resolved["base"].is_object()) throw InputError(base_file.string() + ": expected a JSON object at the top level");
    resolved["base_file"] = base_file.lexically_normal().string();
    resolved["base_directory"] = base_file.parent_path().lexically_normal().string();
  } else {
    resolved["base"] = document["base"];
    resolved["base_directory"] = sweep_folder.lexically_normal().string();
  }

  // Parameters in the file's order (nlohmann::json sorts keys; ordered_json keeps them).
  resolved["parameters"] = checked_parameters(nlohmann::ordered_json::parse(text)["parameters"], mode, source);
  return definition_from(resolved, source);
}

SweepDefinition sweep_from_resolved(const Json& resolved, const std::string& source) {
  // A manifest is input like any file: the sweep file's schema, rules and limits, rebuilt from it.
  const std::string where = source + ": definition";
  auto fail = [&](const std::string& message) -> void { throw InputError(where + message); };
  if (!resolved.is_object()) fail(": expected an object (the sweep as delta-sim wrote it)");
  for (const char* key : {"base", "base_directory", "mode", "parameters", "samples", "seed", "latin_hypercube", "keep_logs"}) {
    if (!resolved.contains(key)) fail("." + std::string(key) + ": missing (not a sweep manifest written by delta-sim)");
  }
  if (!resolved["base"].is_object()) fail(".base: expected the base config as an object");
  if (!resolved["base_directory"].is_string()) fail(".base_directory: expected a folder name");
  if (!resolved["parameters"].is_array()) fail(".parameters: expected a list of [path, values] pairs");
  nlohmann::ordered_json parameters = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < resolved["parameters"].size(); ++i) {
    const Json& entry = resolved["parameters"][i];
    const std::string at = ".parameters[" + std::to_string(i) + "]";
    if (!entry.is_array() || entry.size() != 2 || !entry[0].is_string()) fail(at + ": expected a [path, values] pair");
    const std::string path = entry[0].get<std::string>();
    if (parameters.contains(path)) fail(at + ": " + path + " is swept twice");
    parameters[path] = nlohmann::ordered_json::parse(entry[1].dump());
  }
  Json document = {{"base", resolved["base"]}, {"mode", resolved["mode"]}, {"seed", resolved["seed"]},
                   {"latin_hypercube", resolved["latin_hypercube"]}, {"keep_logs", resolved["keep_logs"]},
                   {"parameters", Json::parse(parameters.dump())}};
  const bool random = resolved["mode"] == "random";
  if (random || resolved["samples"] != 0) document["samples"] = resolved["samples"];
  if (resolved.contains("transparency") && !resolved["transparency"].is_null()) document["transparency"] = resolved["transparency"];
  if (resolved.contains("keep_runs")) document["keep_runs"] = resolved["keep_runs"];
  std::vector<std::string> problems = schema_problems(document, SchemaId::sweep);
  if (!problems.empty()) throw InputProblems(prefixed(std::move(problems), where + ": "));
  if (random && !document.contains("samples")) fail(".samples: missing (random mode draws `samples` points)");
  Json checked = resolved;
  checked["parameters"] = checked_parameters(parameters, resolved["mode"].get<std::string>(), where);
  try {
    return definition_from(checked, source);
  } catch (const Json::exception& error) {
    throw InputError(where + ": not a sweep definition written by delta-sim (" + std::string(error.what()) + ")");
  }
}

std::string sweep_hash(const SweepDefinition& sweep) {
  Json key = sweep.resolved;
  key.erase("base_file");  // where the base came from does not change the points or the runs
  return Fnv1a().add(key.dump()).hex();
}

SweepPoints::SweepPoints(const SweepDefinition& sweep) : sweep_(&sweep) {
  const std::size_t dimensions = sweep.parameters.size();
  if (sweep.mode == SweepMode::zip) {
    size_ = sweep.parameters.front().values.size();
  } else if (sweep.mode == SweepMode::grid) {
    size_ = 1;
    for (const SweepParameter& p : sweep.parameters) size_ *= p.values.size();
  } else {
    // Drawn parameter by parameter (all of the first, then all of the second, ...), as sweeps
    // have always drawn them, so that a seed keeps its points.
    size_ = static_cast<std::size_t>(sweep.samples);
    const std::size_t n = size_;
    std::mt19937_64 rng(sweep.seed);
    unit_.resize(n * dimensions);
    std::vector<std::uint64_t> strata;
    for (std::size_t d = 0; d < dimensions; ++d) {
      throw_if_interrupted("sweep");
      if (sweep.latin_hypercube) {
        strata.resize(n);
        for (std::size_t i = 0; i < n; ++i) strata[i] = i;
        for (std::size_t i = n; i > 1; --i) std::swap(strata[i - 1], strata[bounded(rng, i)]);  // Fisher-Yates
        for (std::size_t i = 0; i < n; ++i) {
          unit_[i * dimensions + d] = (static_cast<double>(strata[i]) + unit_uniform(rng)) / static_cast<double>(n);
        }
      } else {
        for (std::size_t i = 0; i < n; ++i) unit_[i * dimensions + d] = unit_uniform(rng);
      }
    }
  }
}

std::vector<Json> SweepPoints::operator[](std::size_t i) const {
  const SweepDefinition& sweep = *sweep_;
  const std::size_t dimensions = sweep.parameters.size();
  std::vector<Json> point(dimensions);
  if (sweep.mode == SweepMode::zip) {
    for (std::size_t d = 0; d < dimensions; ++d) point[d] = sweep.parameters[d].values[i];
  } else if (sweep.mode == SweepMode::grid) {
    std::size_t rest = i;
    for (std::size_t d = dimensions; d-- > 0;) {  // the last parameter varies fastest
      const std::vector<Json>& values = sweep.parameters[d].values;
      point[d] = values[rest % values.size()];
      rest /= values.size();
    }
  } else {
    for (std::size_t d = 0; d < dimensions; ++d) {
      const SweepParameter& p = sweep.parameters[d];
      point[d] = p.from + (p.to - p.from) * unit_[i * dimensions + d];
    }
  }
  return point;
}

std::string run_name(std::size_t index, std::size_t total) {
  std::size_t width = 4;
  for (std::size_t limit = 10000; total > limit; limit *= 10) ++width;
  std::string digits = std::to_string(index);
  if (digits.size() < width) digits.insert(0, width - digits.size(), '0');
  return "run-" + digits;
}

std::string describe_point(const SweepDefinition& sweep, const std::vector<Json>& values) {
  std::string text;
  for (std::size_t p = 0; p < sweep.parameters.size(); ++p) {
    if (!text.empty()) text += ", ";
    text += sweep.parameters[p].path + "=" + describe_json_value(values[p]);
  }
  return text;
}

namespace {

// What scenario_problems reads: the geometry, the initial pose, the duration and the control
// period (the ticks), the trajectory (and the files it reads, by content), the cable's cost. Points that agree on
// these (a sweep of gains or masses) have the same problems, so the trajectory, checked at every
// tick, is checked once for them.
std::string scenario_check_key(const LoadedConfig& config) {
  const Json& resolved = config.resolved;
  std::string text;
  for (const char* part : {"geometry", "initial", "duration", "trajectory", "excitation"}) {
    text.append(part).append("=").append(resolved.contains(part) ? resolved[part].dump() : "null").append("\n");
  }
  const bool period = resolved.contains("controller") && resolved["controller"].contains("period");
  text.append("period=").append(period ? resolved["controller"]["period"].dump() : "null");
  for (const fs::path& file : config.input_files) {
    const FileDigest digest = digest_file(file);
    text += "\n" + file.string() + " " + std::to_string(digest.bytes) + " " + crc32_text(digest.crc32);
  }
  // The cable's cost reads the masses and the stiffness too: its verdict (cheap) is part of the key.
  try {
    text += "\ncost=" + format_measurement(run_cost(config.scenario).substeps);
  } catch (const std::exception& error) {
    text += "\ncost=" + std::string(error.what());
  }
  return text;
}

// scenario_problems of a point, remembered for the last few distinct keys (threads share it).
std::vector<std::string> checked_scenario_problems(const LoadedConfig& config) {
  static std::mutex mutex;
  static std::map<std::string, std::vector<std::string>> known;
  constexpr std::size_t kRemembered = 64;
  const std::string key = scenario_check_key(config);
  {
    const std::lock_guard<std::mutex> guard(mutex);
    if (const auto found = known.find(key); found != known.end()) return found->second;
  }
  std::vector<std::string> problems = scenario_problems(config.scenario);
  const std::lock_guard<std::mutex> guard(mutex);
  if (known.size() >= kRemembered) known.clear();
  known.emplace(key, problems);
  return problems;
}

}  // namespace

LoadedConfig load_point(const SweepDefinition& sweep, std::size_t index, std::size_t total,
                        const std::vector<Json>& values, bool check_scenario) {
  const std::string label = sweep.source + " " + run_name(index, total);
  Json document = sweep.base;
  const std::string where = label + " [" + describe_point(sweep, values) + "]";
  for (std::size_t p = 0; p < sweep.parameters.size(); ++p) {
    set_config_value(document, sweep.parameters[p].path, values[p], where);
  }
  auto locate = [&](std::string line) {  // "label: path = ..." -> "label [values]: path = ..."
    if (line.rfind(label, 0) == 0) return line.replace(0, label.size(), where);
    return where + ": " + line;
  };
  try {
    // The parameters' subtrees validated, the rest is the base's (validated once); when that says
    // no, the whole document is validated, for the messages.
    const bool valid = sweep.point_schema && sweep.point_schema->valid(document);
    LoadedConfig config = read_config(document, label, sweep.base_directory, valid ? SchemaCheck::done_by_caller : SchemaCheck::whole);
    std::vector<std::string> problems;
    if (check_scenario) problems = checked_scenario_problems(config);
    if (!problems.empty()) {
      throw InputProblems(std::move(problems));
    }
    return config;
  } catch (const InputProblems& error) {
    std::vector<std::string> problems = error.problems();
    for (std::string& line : problems) line = locate(line);
    throw InputProblems(std::move(problems));
  } catch (const InputError& error) {
    throw InputError(locate(error.what()));
  }
}

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  Shard shard;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    std::size_t used = 0;
    shard.index = std::stol(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("K");
    const std::string count = text.substr(slash + 1);
    shard.count = std::stol(count, &used);
    if (used != count.size()) throw std::invalid_argument("N");
  } catch (const std::exception&) {
    throw InputError("--shard " + text + ": expected K/N, e.g. 0/4 (this process runs points K, K+N, K+2N, ...)");
  }
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count) {
    throw InputError("--shard " + text + ": expected K/N with N >= 1 and 0 <= K < N");
  }
  return shard;
}

}  // namespace delta
