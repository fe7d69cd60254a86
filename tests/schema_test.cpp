// The schemas are the contract: the config schema and the loader agree (keys, defaults), every
// shipped config validates, and what delta-sim writes (summary.json, identify reports)
// validates against its schema.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "delta/commands/config.hpp"
#include "delta/errors.hpp"
#include "delta/commands/identify_command.hpp"
#include "delta/commands/run.hpp"
#include "delta/io/schemas.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using test::kSourceDir;

std::vector<fs::path> data_configs() {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(kSourceDir / "data")) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() == ".json" && !name.ends_with(".map.json")) files.push_back(entry.path());  // maps: below
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  return text;
}

// The recording maps shipped in data/ (*.map.json) validate against schemas/recording.schema.json.
TEST(RecordingSchema, EveryShippedMapValidates) {
  int maps = 0;
  for (const auto& entry : fs::directory_iterator(kSourceDir / "data")) {
    if (!entry.path().filename().string().ends_with(".map.json")) continue;
    std::ifstream in(entry.path());
    const Json document = Json::parse(in);
    EXPECT_TRUE(schema_problems(document, SchemaId::recording).empty()) << entry.path() << ":\n"
                                                                         << joined(schema_problems(document, SchemaId::recording));
    ++maps;
  }
  EXPECT_GE(maps, 1);
  // The schema's oneOf for time: a column or a rate, and the units it knows.
  const Json bad = Json::parse(R"({"time": {"unit": "ms"}, "theta": {"columns": ["a", "b", "c"], "unit": "grad"},
                                   "torque": {"columns": ["x", "y", "z"], "sign": [1, 2, 1]}})");
  EXPECT_GE(schema_problems(bad, SchemaId::recording).size(), 3u) << joined(schema_problems(bad, SchemaId::recording));
}

TEST(ConfigSchema, EveryShippedConfigValidates) {
  ASSERT_GE(data_configs().size(), 8u);
  for (const fs::path& file : data_configs()) {
    EXPECT_TRUE(config_problems(file).empty()) << file << ":\n" << joined(config_problems(file));
  }
}

// Loader ⊆ schema: what the loader resolves (every key it read, defaults filled) validates.
TEST(ConfigSchema, TheLoadersResolvedConfigsValidate) {
  std::vector<Json> documents;
  for (const fs::path& file : data_configs()) documents.push_back(load_config(file).resolved);
  const std::vector<Json> trajectories = {
      Json::parse(R"({"type": "point_to_point", "points": [[0.2,0,0],[0.2,0.02,0]], "durations": 1})"),
      Json::parse(R"({"type": "fourier", "period": 4, "a": [[0.1],[0.1],[0.1]], "b": [[0],[0],[0]]})"),
      Json::parse(R"({"type": "csv", "file": ")" + (kSourceDir / "tests/fuzz/corpus/csv/trajectory.csv").string() + R"("})")};
  for (const Json& trajectory : trajectories) {
    documents.push_back(read_config(Json{{"trajectory", trajectory}, {"duration", 1.0}}, "test", kSourceDir).resolved);
  }
  documents.push_back(read_config(Json::object(), "empty", kSourceDir).resolved);
  for (const Json& resolved : documents) {
    EXPECT_TRUE(schema_problems(resolved, SchemaId::config).empty())
        << joined(schema_problems(resolved, SchemaId::config)) << resolved.dump(1);
  }
}

// Each "default" in the schema is the value the loader uses when the key is absent.
void expect_defaults(const Json& schema, const Json& node, const Json& resolved, const std::string& path, int& checked) {
  if (!node.contains("properties")) return;
  for (const auto& [key, property] : node["properties"].items()) {
    const Json* rule = &property;
    if (rule->contains("$ref")) rule = &schema.at(Json::json_pointer(rule->at("$ref").get<std::string>().substr(1)));
    const std::string where = path.empty() ? key : path + "." + key;
    if (rule->contains("default")) {
      ASSERT_TRUE(resolved.contains(key)) << where << " has a schema default but the loader did not resolve it";
      const Json& given = (*rule)["default"];
      const Json& used = resolved[key];
      if (given.is_number() && used.is_array()) {  // a scalar standing for three joints
        for (const Json& component : used) EXPECT_DOUBLE_EQ(component.get<double>(), given.get<double>()) << where;
      } else if (given.is_number()) {
        EXPECT_DOUBLE_EQ(used.get<double>(), given.get<double>()) << where;
      } else {
        EXPECT_EQ(used, given) << where;
      }
      ++checked;
    }
    if (rule->value("type", "") == "object" && resolved.contains(key)) {
      expect_defaults(schema, *rule, resolved[key], where, checked);
    }
  }
}

TEST(ConfigSchema, SchemaDefaultsAreTheLoadersDefaults) {
  const Json& schema = schema_document(SchemaId::config);
  int checked = 0;
  const Json resolved = read_config(Json::object(), "empty", kSourceDir).resolved;
  expect_defaults(schema, schema, resolved, "", checked);
  expect_defaults(schema, schema["definitions"]["sinusoid"], resolved["trajectory"], "trajectory", checked);
  const Json fourier = read_config(Json::parse(R"({"trajectory": {"type": "fourier", "period": 4, "a": [[0.1],[0.1],[0.1]], "b": [[0],[0],[0]]}})"), "fourier", kSourceDir).resolved;
  expect_defaults(schema, schema["definitions"]["fourier"], fourier["trajectory"], "trajectory", checked);
  const Json p2p = read_config(Json::parse(R"({"trajectory": {"type": "point_to_point", "points": [[0.2,0,0],[0.2,0.02,0]], "durations": 1}, "duration": 1})"), "p2p", kSourceDir).resolved;
  expect_defaults(schema, schema["definitions"]["point_to_point"], p2p["trajectory"], "trajectory", checked);
  const Json chirp = read_config(Json::parse(R"({"trajectory": {"type": "chirp"}})"), "chirp", kSourceDir).resolved;
  expect_defaults(schema, schema["definitions"]["chirp"], chirp["trajectory"], "trajectory", checked);
  EXPECT_EQ(checked, 70);  // every default in the schema (70 today: update when adding one)
}

// Schema ⊆ loader: a config that sets every key the schema lists loads without "unknown key".
TEST(ConfigSchema, TheLoaderAcceptsEveryKeyTheSchemaLists) {
  const Json& schema = schema_document(SchemaId::config);
  std::function<Json(const Json&)> fill = [&](const Json& node) {
    Json out = Json::object();
    for (const auto& [key, property] : node["properties"].items()) {
      if (property.contains("default")) {
        out[key] = property["default"];
      } else if (property.value("type", "") == "object" && property.contains("properties")) {
        out[key] = fill(property);
      }
    }
    return out;
  };
  Json document = fill(schema);
  document["plant"]["model"] = "lumped";  // rod_split is a lumped plant's key
  for (Json* model : {&document["plant"], &document["controller"]["model"]}) {
    (*model)["masses"] = fill(schema["properties"]["plant"]["properties"]["masses"]);
    (*model)["rod_split"] = {{"inertial", 0.6}, {"gravity", 0.5}};
    (*model)["disk_centroid"] = 0.0467;
    (*model)["disk_inertia"] = 0.0016;
  }
  document["plant"]["actuator"]["torque_limit"] = 1.0;
  document["plant"]["actuator"]["rotor_inertia"] = 2e-6;  // the transmission's rotor
  // The cable, not the stiffness (one or the other; the stiffness is every other test's), and its grip.
  document["plant"]["transmission"]["cable"] = {{"EA", 1.73e4}, {"free_length", 0.04}};
  document["plant"]["transmission"]["pretension"] = 100.0;
  document["plant"]["transmission"]["wraps"] = 3.0;
  document["plant"]["transmission"]["friction_coefficient"] = 0.15;
  document["controller"]["type"] = "virtual_wall";  // the wall is that controller's key
  document["controller"]["wall"]["point"] = {0.21, 0, 0};
  document["controller"]["wall"]["normal"] = {-1, 0, 0};
  document["output"]["directory"] = "out/everything";
  document["$schema"] = "../schemas/config.schema.json";
  document["description"] = "every key";
  document["trajectory"] = fill(schema["definitions"]["sinusoid"]);
  document["trajectory"]["type"] = "sinusoid";
  document.erase("initial");
  document["initial"] = {{"theta_deg", {0, 0, 0}}, {"dtheta", {0, 0, 0}}};
  // The impedance controller's keys are its alone: a second document has them instead of the wall.
  Json impedance = document;
  document["controller"].erase("environment");
  document["controller"].erase("compensation");
  EXPECT_TRUE(schema_problems(document, SchemaId::config).empty()) << joined(schema_problems(document, SchemaId::config));
  EXPECT_NO_THROW(read_config(document, "everything", kSourceDir)) << document.dump(1);
  impedance["controller"]["type"] = "impedance";
  impedance["controller"]["environment"]["spring"] = {{"point", {0.2, 0, 0}}, {"stiffness", {100, 200, 300}}, {"damping", 1.0}};
  impedance["controller"]["environment"]["walls"] = Json::array({impedance["controller"]["wall"]});
  impedance["controller"].erase("wall");
  impedance["controller"]["compensation"]["friction"] = {
      {"viscous_friction", 0.01}, {"coulomb_friction", {0.001, 0.002, 0.003}}, {"coulomb_velocity", 0.02}};
  impedance["controller"]["compensation"]["force_feedback"] = 2.0;  // from the handle's force sensor, which needs the hand
  impedance["sensors"]["handle_force"] = {{"noise_std", 0.01}, {"bandwidth_hz", 300}};
  impedance["plant"]["hand"] = fill(schema["properties"]["plant"]["properties"]["hand"]);
  impedance["controller"]["passivity"] = {{"control", true}, {"max_damping", 100}};
  impedance["trajectory"] = fill(schema["definitions"]["chirp"]);  // the hand's motion in a transparency test
  impedance["trajectory"]["type"] = "chirp";
  EXPECT_TRUE(schema_problems(impedance, SchemaId::config).empty()) << joined(schema_problems(impedance, SchemaId::config));
  EXPECT_NO_THROW(read_config(impedance, "everything", kSourceDir)) << impedance.dump(1);
}

TEST(ConfigSchema, ProblemsNameThePathTheValueAndTheRule) {
  const Json document = Json::parse(R"({"geometry": {"rod_lenght": 0.2, "base_radius": -1},
                                        "controller": {"kp": [1, 2], "type": "pid"},
                                        "plant": {"masses": {"platform": "heavy"}},
                                        "trajectory": {"type": "fourier"}})");
  const std::vector<std::string> problems = schema_problems(document, SchemaId::config);
  const std::string all = joined(problems);
  for (const char* expected : {"geometry.rod_lenght: unknown key (did you mean `rod_length`?)",
                               "geometry.base_radius = -1: must be > 0",
                               "controller.kp = [1,2]: expected a number >= 0 or an array of 3 numbers >= 0",
                               "controller.type = \"pid\": expected one of",
                               "plant.masses.platform = \"heavy\": expected a number >= 0, got a string",
                               "trajectory.period: missing (expected a number > 0)"}) {
    EXPECT_NE(all.find(expected), std::string::npos) << expected << " in\n" << all;
  }
  EXPECT_EQ(problems.size(), 8u) << all;  // the six, and the fourier trajectory's missing a and b
}

// A sweep validates each point by the subtrees its parameters change. Its verdict must be the
// whole document's, for values of every kind at the swept paths: numbers in and out of range,
// strings, lists of the right and wrong length, objects, booleans; and a path through a node with
// alternatives (trajectory: allOf) validates that node whole.
TEST(SubtreeValidation, AgreesWithTheWholeDocumentsValidation) {
  const Json base = Json::parse(std::ifstream(kSourceDir / "data/paper.json"));
  const std::vector<std::string> paths = {"controller.kp", "plant.masses.long_rod", "duration", "trajectory.period",
                                          "plant.transmission.ratio", "controller.wall.stiffness"};
  const SubtreeValidator validator(SchemaId::config, base, paths);
  std::vector<std::string> roots = validator.roots();
  std::sort(roots.begin(), roots.end());
  // controller.wall sits inside controller; plant.transmission is not in the base, so plant is the
  // deepest object it has on that path, and plant.masses lies inside it.
  EXPECT_EQ(roots, (std::vector<std::string>{"controller", "duration", "plant", "trajectory"}));
  const std::vector<Json> values = {Json(1900),        Json(-1),     Json(0),          Json(0.03),        Json(1e300),
                                    Json("heavy"),     Json(true),   Json::array({1, 2, 3}), Json::array({1, 2}),
                                    Json::object({{"k", 1}}), Json::array({-1, 2, 3}), Json(2.5)};
  std::size_t agreed = 0, valid = 0;
  for (std::size_t p = 0; p < paths.size(); ++p) {
    for (const Json& value : values) {
      Json document = base;
      set_config_value(document, paths[p], value, "test");
      const bool whole = schema_problems(document, SchemaId::config).empty();
      EXPECT_EQ(validator.valid(document), whole) << paths[p] << " = " << value.dump();
      agreed += validator.valid(document) == whole;
      valid += whole;
    }
  }
  EXPECT_EQ(agreed, paths.size() * values.size());
  EXPECT_GT(valid, 10u);  // both verdicts were met
  EXPECT_LT(valid, agreed - 10);
  // A null is "not given": inside a part it is dropped as the whole validation drops it; a part
  // that is the null itself leaves the verdict to the whole document.
  Json document = base;
  set_config_value(document, "controller.kp", nullptr, "test");
  EXPECT_TRUE(schema_problems(document, SchemaId::config).empty());
  EXPECT_TRUE(validator.valid(document));
  const SubtreeValidator leaf(SchemaId::config, base, {"duration"});
  EXPECT_EQ(leaf.roots(), std::vector<std::string>{"duration"});
  set_config_value(document, "duration", nullptr, "test");
  EXPECT_FALSE(leaf.valid(document));
  // An invalid base gives no shortcut: every document is validated whole.
  Json bad = base;
  bad["geometry"]["rod_length"] = -1;
  const SubtreeValidator none(SchemaId::config, bad, {"controller.kp"});
  EXPECT_EQ(none.roots(), std::vector<std::string>{""});
  EXPECT_FALSE(none.valid(base));
}

// ---- What delta-sim writes ---------------------------------------------------------------------

TEST(OutputSchemas, SummariesValidate) {
  const fs::path dir = fs::temp_directory_path() / "delta_sim_schema_test";
  fs::remove_all(dir);
  const RunReport ok = run_to_directory(load_config(kSourceDir / "data/paper.json", {"duration=0.5"}), dir / "ok");
  ASSERT_TRUE(ok.outcome.ok);
  const RunReport failed = run_to_directory(
      load_config(kSourceDir / "data/paper.json", {"controller.type=none", "duration=1"}), dir / "failed");
  ASSERT_FALSE(failed.outcome.ok);
  std::vector<const RunReport*> reports{&ok, &failed};
#ifdef DELTA_HAVE_MUJOCO
  const RunReport mujoco = run_to_directory(load_config(kSourceDir / "data/paper.json", {"duration=0.2", "plant.model=mujoco"}), dir / "mujoco");
  EXPECT_GT(mujoco.summary["constraint_violation_m"].get<double>(), 0.0);
  reports.push_back(&mujoco);
#endif
  for (const RunReport* report : reports) {
    std::ifstream in(report->summary_file);
    const Json summary = Json::parse(in);
    EXPECT_TRUE(schema_problems(summary, SchemaId::summary).empty()) << joined(schema_problems(summary, SchemaId::summary));
  }
  // The schema can fail: a summary without its status does not validate.
  Json broken = ok.summary;
  broken.erase("status");
  EXPECT_FALSE(schema_problems(broken, SchemaId::summary).empty());
}

TEST(OutputSchemas, IdentifyReportsValidate) {
  const fs::path golden = kSourceDir / "tests/data/identify";
  struct Case {
    std::string log, config;
    bool friction, estimate;
    std::string validate;
  };
  for (const Case& c : std::vector<Case>{{"lumped-0.60.csv", "identify-lumped-0.60.json", true, false, ""},
                                         {"rigid.csv", "identify-rigid.json", false, false, "rigid-validate.csv"},
                                         {"rigid-no-derivatives.csv", "identify-rigid.json", false, true, ""},
                                         {"still.csv", "identify-still.json", true, false, ""},
                                         {"lumped-paper.csv", "", false, false, ""}}) {
    IdentifyRequest request;
    request.log = golden / c.log;
    if (!c.config.empty()) request.config = kSourceDir / "data" / c.config;
    request.default_mechanism = c.config.empty();
    if (!c.validate.empty()) request.validate = golden / c.validate;
    request.options.friction = c.friction;
    request.read.estimate_derivatives = c.estimate;
    const IdentifyOutcome outcome = run_identification(request);
    EXPECT_TRUE(schema_problems(outcome.report, SchemaId::identify_report).empty())
        << c.log << ":\n" << joined(schema_problems(outcome.report, SchemaId::identify_report));
  }
}

}  // namespace
}  // namespace delta
