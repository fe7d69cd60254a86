// End-to-end: the delta-sim executable, its files, exit codes and one-line error messages.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/io/json_reader.hpp"

namespace {

using namespace delta::test;

TEST(Cli, RunsThePaperScenarioAndWritesLogAndSummary) {
  const fs::path dir = scratch("paper");
  const Result r = run("run " + kPaper + " --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("tracking error"), std::string::npos);
  std::ifstream log(dir / "out" / "log.csv");
  std::string header;
  std::getline(log, header);
  EXPECT_EQ(header,
            "t,theta1,theta2,theta3,dtheta1,dtheta2,dtheta3,ddtheta1,ddtheta2,ddtheta3,tau1,tau2,tau3,"
            "theta1_d,theta2_d,theta3_d,x,y,z,x_d,y_d,z_d");
  long rows = 0;
  for (std::string line; std::getline(log, line);) ++rows;
  EXPECT_EQ(rows, 5001);  // t = 0, 1 ms, ..., 5 s
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_EQ(summary["steps"], 5000);
  EXPECT_LT(summary["tracking_error_m"]["settled_max"].get<double>(), 3e-3);
  for (const char* key : {"duration", "wall_time_s", "max_abs_torque_Nm", "settled_max_abs_torque_Nm", "config", "version"}) {
    EXPECT_TRUE(summary.contains(key)) << key;
  }
  EXPECT_EQ(summary["config"]["controller"]["kp"], 1900.0);  // as the config gives it: a scalar
  EXPECT_FALSE(fs::exists(dir / "out" / "log.csv.tmp"));
  EXPECT_EQ(summary["log"]["rows"], 5001);
}

TEST(Cli, SetOverridesByDottedPath) {
  const fs::path dir = scratch("set");
  const Result r = run("run " + kPaper + " -q --set controller.kp=2500 --set duration=0.5 --set "
                       "controller.kd=[10,11,12] --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());  // --quiet
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["config"]["controller"]["kp"], 2500.0);
  EXPECT_EQ(summary["config"]["controller"]["kd"], nlohmann::json({10.0, 11.0, 12.0}));
  EXPECT_EQ(summary["steps"], 500);
}

TEST(Cli, ASingularityStopsTheRunWithExitOneAndKeepsTheLog) {
  const fs::path dir = scratch("singular");
  const Result r = run("run " + kPaper + " -q --set controller.type=none --set duration=1 --out " +
                       (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("parallel singularity"), std::string::npos) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["status"], "failed");
  EXPECT_NE(summary["error"].get<std::string>().find("singularity"), std::string::npos);
  std::ifstream log(dir / "out" / "log.csv");
  long rows = 0;
  for (std::string line; std::getline(log, line);) ++rows;
  EXPECT_GT(rows, 300);  // ~0.41 s of 1 ms rows before the failure
  EXPECT_LT(rows, 500);
}

TEST(Cli, HelpAndVersionExitZero) {
  const fs::path dir = scratch("help");
  Result r = run("--help", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("run"), std::string::npos);
  r = run("run --help", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--set"), std::string::npos);
  r = run("--version", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("delta-sim"), std::string::npos);
}

struct BadInput {
  std::string name;
  std::string arguments;  // after "run", {dir} replaced by the scratch folder
  std::string fragment;   // expected in the one-line message
};

// Exit code 2 and exactly one line on stderr containing the fragment.
void expect_bad_input(const BadInput& c, const fs::path& dir, const std::string& extra = "") {
  std::string arguments = c.arguments;
  const auto at = arguments.find("{dir}");
  if (at != std::string::npos) arguments.replace(at, 5, dir.string());
  const Result r = run(arguments + extra, dir);
  EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
  EXPECT_NE(r.err.find(c.fragment), std::string::npos) << c.name << ": got " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.name << ": " << r.err;
}

TEST(Cli, BadInputGetsExitTwoAndOneLineNamingThePlace) {
  const fs::path dir = scratch("bad");
  write(dir, "truncated.json", "{\"plant\": {\"model\": \"rigid\"");
  write(dir, "empty.json", "");
  write(dir, "array.json", "[1, 2, 3]");
  write(dir, "p2p.json", R"({"trajectory": {"type": "point_to_point", "points": [[0.2,0,0],[0.2,0.5,0]], "durations": 1}, "duration": 1})");
  write(dir, "traj.csv", "t,x,y\n0,0.2,0\n");
  write(dir, "csvtraj.json", R"({"trajectory": {"type": "csv", "file": "traj.csv"}})");
  write(dir, "nan.csv", "t,x,y,z\n0,0.2,0,0\n1,nan,0,0\n");
  write(dir, "nantraj.json", R"({"trajectory": {"type": "csv", "file": "nan.csv"}})");
  const std::vector<BadInput> cases{
      {"missing file", "run {dir}/nope.json", "nope.json: cannot open"},
      {"truncated JSON", "run {dir}/truncated.json", "truncated.json: malformed JSON"},
      {"empty file", "run {dir}/empty.json", "empty.json: malformed JSON"},
      {"not an object", "run {dir}/array.json", "expected a JSON object"},
      {"unknown key", "run " + kPaper + " --set plant.masses.long_rodd=0.1", "plant.masses.long_rodd: unknown key (did you mean `long_rod`?)"},
      {"unknown top-level key", "run " + kPaper + " --set durations=1", "durations: unknown key (did you mean `duration`?)"},
      {"wrong type", "run " + kPaper + " --set plant.masses.long_rod=\\\"heavy\\\"", "plant.masses.long_rod = \"heavy\": expected a number"},
      {"negative mass", "run " + kPaper + " --set plant.masses.long_rod=-0.03", "plant.masses.long_rod = -0.03: must be >= 0"},
      {"bad enum", "run " + kPaper + " --set controller.type=computed_torq", "did you mean `computed_torque`?"},
      {"wrong size", "run " + kPaper + " --set controller.kp=[1,2]", "controller.kp = [1,2]: expected a number >= 0 or an array of 3 numbers >= 0"},
      {"zero period", "run " + kPaper + " --set controller.period=0", "controller.period = 0: must be > 0"},
      {"impossible geometry", "run " + kPaper + " --set geometry.platform_radius=0.2", "geometry.platform_radius"},
      {"rods too short", "run " + kPaper + " --set geometry.rod_length=0.1", "rods cannot close"},
      {"unreachable sinusoid", "run " + kPaper + " --set trajectory.amplitude=[0,0.3,0.3]", "trajectory: t = 0 s: inverse kinematics: position (0.2, 0.3, 0) m is out of reach"},
      {"unreachable point", "run {dir}/p2p.json", "p2p.json: trajectory: t = 0.476 s: inverse kinematics: position (0.2, 0.227535, 0) m is out of reach"},
      {"missing CSV column", "run {dir}/csvtraj.json", "traj.csv:1: missing column(s) z"},
      {"NaN in CSV", "run {dir}/nantraj.json", "nan.csv:3: column x = nan: expected a finite number"},
      {"bad --set", "run " + kPaper + " --set controller.kp", "expected KEY=VALUE"},
      {"no subcommand", "", "A subcommand is required"},
      {"unknown option", "run " + kPaper + " --sett x=1", "--sett"},
      {"open_loop without file", "run " + kPaper + " --set controller.type=open_loop", "controller.torque_file: missing"},
      {"rod split on a rigid plant", "run " + kPaper + " --set plant.rod_split=0.5", "only a lumped model has a rod split"},
  };
  for (const BadInput& c : cases) expect_bad_input(c, dir);
}

TEST(Cli, IdentifyWritesTheReportAndSaysWhatTheDataSayAboutTwoThirds) {
  const fs::path dir = scratch("identify");
  const std::string golden = std::string(DELTA_SOURCE_DIR) + "/tests/data/identify/";
  const std::string config = std::string(DELTA_SOURCE_DIR) + "/data/identify-lumped-0.60.json";
  const Result r = run("identify " + golden + "lumped-0.60.csv --config " + config + " --friction --out " +
                           (dir / "report.json").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("The data reject the paper's rod split 2/3"), std::string::npos) << r.out;
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "report.json"));
  EXPECT_EQ(report["samples"], 2001);
  for (const char* key : {"m_e", "m_e_grav", "I_arm", "g_arm", "g_disk", "b1", "f_c3"}) {
    EXPECT_TRUE(report["parameters"].contains(key)) << key;
  }
  EXPECT_TRUE(report["parameters"]["m_e"]["std"].is_number());
  EXPECT_EQ(report["rod_split"]["verdict"], "rejected");
  EXPECT_EQ(report["rod_split"]["joint"]["ci95"].size(), 2u);
  EXPECT_NEAR(report["rod_split"]["paper"].get<double>(), 0.6667, 1e-4);
  for (const char* key : {"paper_split", "fitted_split", "fitted_split_pair", "free_lumped", "rigid_body"}) {
    EXPECT_TRUE(report["models"].contains(key)) << key;
  }
  EXPECT_EQ(report["residual_rms_Nm"].size(), 3u);
  EXPECT_TRUE(report["condition_number"].is_number());
  EXPECT_EQ(report["window"], nlohmann::json({0.0, 4.0}));
  EXPECT_FALSE(fs::exists(dir / "report.json.tmp"));

  // --from/--to select the window; the default report name sits beside the log.
  const fs::path copy = dir / "copy.csv";
  fs::copy_file(golden + "lumped-0.60.csv", copy);
  const Result windowed = run("identify " + copy.string() + " -q --from 1 --to 3 --config " + (kSourceDir / "data/identify-lumped-0.60.json").string(), dir);
  ASSERT_EQ(windowed.exit_code, 0) << windowed.err;
  const nlohmann::json w = nlohmann::json::parse(slurp(dir / "copy-identify.json"));
  EXPECT_EQ(w["window"], nlohmann::json({1.0, 3.0}));
  EXPECT_EQ(w["samples"], 1001);
}

TEST(Cli, IdentifyBadInputGetsExitTwoAndOneLine) {
  const fs::path dir = scratch("identify_bad");
  const std::string golden = std::string(DELTA_SOURCE_DIR) + "/tests/data/identify/lumped-0.60.csv";
  write(dir, "nan.csv", "t,theta1,theta2,theta3,tau1,tau2,tau3\n0,0.3,0.3,0.3,0,0,0\n0.001,0.3,inf,0.3,0,0,0\n");
  write(dir, "cols.csv", "t,theta1,theta2,theta3,tau1,tau3\n0,0.3,0.3,0.3,0,0\n");
  write(dir, "few.csv",
        "t,theta1,theta2,theta3,dtheta1,dtheta2,dtheta3,ddtheta1,ddtheta2,ddtheta3,tau1,tau2,tau3\n"
        "0,0.3,0.3,0.3,0,0,0,0,0,0,0,0,0\n0.001,0.3,0.3,0.3,0,0,0,0,0,0,0,0,0\n0.002,0.3,0.3,0.3,0,0,0,0,0,0,0,0,0\n");
  const std::vector<BadInput> cases{
      {"missing log", "identify {dir}/nope.csv", "nope.csv: cannot open"},
      {"inf in log", "identify {dir}/nan.csv", "nan.csv:3: column theta2 = inf: expected a finite number"},
      {"missing column", "identify {dir}/cols.csv", "cols.csv:1: missing column(s) tau2"},
      {"too few samples", "identify {dir}/few.csv", "few.csv: 3 usable sample(s): expected at least 20"},
      {"bad loss", "identify " + golden + " --loss huber:-1", "--loss huber:-1: expected huber:DELTA with DELTA > 0"},
      {"empty window", "identify " + golden + " --from 3 --to 1", "--from 3 must be less than --to 1"},
      {"bad differentiator", "identify " + golden + " --estimate-derivatives --sg-order 1", "differentiator order = 1"},
      {"bad config", "identify " + golden + " --config {dir}/nope.json", "nope.json: cannot open"},
      {"bad tolerance", "identify " + golden + " --split-tolerance -1", "--split-tolerance"},
  };
  for (const BadInput& c : cases) {
    expect_bad_input(c, dir, " --out " + (dir / "report.json").string());
    EXPECT_FALSE(fs::exists(dir / "report.json")) << c.name;
  }
}


// From a run to its identification without re-typing the mechanism: a run made with --set is
// identified against its own config (its summary.json, its config.json, or found beside the log),
// giving what the shipped config with the same --set gives, not the shipped config's answer.
TEST(Cli, IdentifyTakesTheMechanismOfTheRunThatMadeTheLog) {
  const fs::path dir = scratch("identify_run_config");
  const std::string config = (kSourceDir / "data/identify-rigid.json").string();
  ASSERT_EQ(run("run " + config + " -q --set duration=2 --set plant.masses.long_rod=0.06 --out " + (dir / "run").string(), dir).exit_code, 0);
  ASSERT_TRUE(fs::exists(dir / "run/config.json"));
  const std::string log = (dir / "run/log.csv").string();
  auto identified = [&](const std::string& options, const std::string& name) {
    const Result r = run("identify " + log + " -q " + options + " --out " + (dir / (name + ".json")).string(), dir);
    EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
    return nlohmann::json::parse(slurp(dir / (name + ".json")));
  };
  const nlohmann::json matching = identified("--config " + config + " --set plant.masses.long_rod=0.06", "matching");
  const nlohmann::json shipped = identified("--config " + config, "shipped");
  const nlohmann::json from_summary = identified("--config " + (dir / "run/summary.json").string(), "summary");
  const nlohmann::json from_config = identified("--config " + (dir / "run/config.json").string(), "config");
  const nlohmann::json beside = identified("", "beside");
  const double alpha = matching["rod_split"]["joint"]["value"].get<double>();
  EXPECT_GT(std::abs(shipped["rod_split"]["joint"]["value"].get<double>() - alpha), 0.05);  // the wrong masses
  for (const nlohmann::json* report : {&from_summary, &from_config, &beside}) {
    EXPECT_NEAR((*report)["rod_split"]["joint"]["value"].get<double>(), alpha, 1e-12);
    EXPECT_EQ((*report)["mechanism"]["masses"]["long_rod"], 0.06);
  }
  EXPECT_NE(beside["statements"][0].get<std::string>().find("no --config: the mechanism is that of the run that wrote the log"),
            std::string::npos) << beside["statements"];
}

// Numbers agree to 1e-10 relative, or both are rounding noise (|a − b| <= 1e-12: the residual
// of a model that is exact on its log, a split's χ² between two identical logs). Text agrees
// word for word, the numbers in it to their printed digits. Left out: the wall time, the version,
// Ceres' iteration count (the path to the same optimum), and in `degenerate` cases (a still log
// at a symmetric pose: three exactly collinear gravity columns, where which one stays in the free
// fit is decided by rounding, in the in-memory fit as in the streaming one) the reasons, the
// condition number (infinite or beyond 1e7 either way) and the free fit with its residual.
void expect_same_report(const nlohmann::json& want, const nlohmann::json& got, const std::string& path, bool degenerate) {
  const auto numbers_agree = [](double a, double b, double relative) {
    return std::abs(a - b) <= relative * std::max(std::abs(a), std::abs(b)) || std::abs(a - b) <= 1e-12;
  };
  if (want.is_object()) {
    ASSERT_TRUE(got.is_object()) << path;
    for (auto it = want.begin(); it != want.end(); ++it) {
      const std::string& key = it.key();
      if (key == "wall_time_s" || key == "version" || key == "iterations") continue;
      if (degenerate && (key == "reason" || key == "condition_number" || key == "statements" || key == "free_lumped" ||
                         key == "residual_rms_Nm")) {
        continue;
      }
      ASSERT_TRUE(got.contains(key)) << path << "." << key;
      expect_same_report(*it, got[key], path + "." + key, degenerate);
    }
    EXPECT_EQ(want.size(), got.size()) << path;
  } else if (want.is_array()) {
    ASSERT_TRUE(got.is_array()) << path;
    ASSERT_EQ(want.size(), got.size()) << path;
    for (std::size_t i = 0; i < want.size(); ++i) expect_same_report(want[i], got[i], path + "[" + std::to_string(i) + "]", degenerate);
  } else if (want.is_number() && !want.is_boolean()) {
    ASSERT_TRUE(got.is_number()) << path << ": " << got;
    EXPECT_TRUE(numbers_agree(want.get<double>(), got.get<double>(), 1e-10)) << path << ": " << want << " vs " << got;
  } else if (want.is_string() && got.is_string()) {
    // Words equal; numbers within their printed precision.
    const auto tokens = [](const std::string& text) {
      std::vector<std::string> out;
      std::istringstream in(text);
      for (std::string word; in >> word;) out.push_back(word);
      return out;
    };
    const std::vector<std::string> a = tokens(want.get<std::string>()), b = tokens(got.get<std::string>());
    ASSERT_EQ(a.size(), b.size()) << path << ": " << want << " vs " << got;
    for (std::size_t i = 0; i < a.size(); ++i) {
      char* end_a = nullptr;
      char* end_b = nullptr;
      const double x = std::strtod(a[i].c_str(), &end_a), y = std::strtod(b[i].c_str(), &end_b);
      const bool numeric = end_a != a[i].c_str() && end_b != b[i].c_str() && std::string(end_a) == std::string(end_b);
      if (numeric) {
        EXPECT_TRUE(numbers_agree(x, y, 1e-3) || std::abs(x - y) < 1e-20) << path << ": " << want << " vs " << got;
      } else {
        EXPECT_EQ(a[i], b[i]) << path;
      }
    }
  } else {
    EXPECT_EQ(want, got) << path;
  }
}

TEST(Cli, IdentifyGivesTheReferenceReportsOfTheInMemoryFit) {
  // tests/data/identify/reference: the reports of the golden logs before identify streamed.
  const fs::path dir = scratch("identify_reference");
  const fs::path reference = kSourceDir / "tests/data/identify/reference";
  std::ifstream cases(reference / "cases.txt");
  std::string line;
  int checked = 0;
  while (std::getline(cases, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t bar = line.find('|');
    const std::string name = line.substr(0, line.find(' '));
    std::string arguments = line.substr(bar + 1);
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"{g}", (kSourceDir / "tests/data/identify").string()},
                                     {"{d}", (kSourceDir / "data").string()}}) {
      for (std::size_t at; (at = arguments.find(key)) != std::string::npos;) arguments.replace(at, key.size(), value);
    }
    const fs::path out = dir / (name + ".json");
    const Result r = run("identify " + arguments + " -q --out " + out.string(), dir);
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    const nlohmann::json want = nlohmann::json::parse(slurp(reference / (name + ".json")));
    // The reference names its files relative to the source folder.
    std::string text = slurp(out);
    const std::string prefix = kSourceDir.string() + "/";
    for (std::size_t at; (at = text.find(prefix)) != std::string::npos;) text.erase(at, prefix.size());
    const nlohmann::json got = nlohmann::json::parse(text);
    SCOPED_TRACE(name);
    expect_same_report(want, got, name, name.rfind("still", 0) == 0);
    ++checked;
  }
  EXPECT_EQ(checked, 16);
}

TEST(Cli, AStartupTransientGetsAHintWithTheSplitBothWaysAndTheReportRecordsIt) {
  const fs::path dir = scratch("identify_transient");
  // The paper's run starts at theta = 0, 0.9 rad from its desired motion.
  ASSERT_EQ(run("run " + kPaper + " -q --out " + (dir / "run").string(), dir).exit_code, 0);
  const std::string log = (dir / "run/log.csv").string();
  const Result whole = run("identify " + log + " --out " + (dir / "whole.json").string(), dir);
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "whole.json"));
  const nlohmann::json& transient = report["startup_transient"];
  ASSERT_TRUE(transient.is_object()) << report.dump(1);
  EXPECT_GT(transient["peak_error_rad"].get<double>(), 0.5);
  EXPECT_GT(transient["settles_at_s"].get<double>(), 0.5);
  EXPECT_LT(transient["settles_at_s"].get<double>(), 2.0);
  const double from = transient["suggested_from_s"].get<double>();
  EXPECT_GE(from, transient["settles_at_s"].get<double>());
  // One line with both estimates and the --from to give.
  const std::string from_text = delta::format_number(from, 3);
  const std::size_t hint = whole.out.find("hint: the log starts with a tracking transient");
  ASSERT_NE(hint, std::string::npos) << whole.out;
  const std::string line = whole.out.substr(hint, whole.out.find('\n', hint) - hint);
  EXPECT_NE(line.find("alpha = " + delta::format_number(report["rod_split"]["joint"]["value"].get<double>(), 5) + " +- "),
            std::string::npos) << line;
  EXPECT_NE(line.find("add --from " + from_text), std::string::npos) << line;

  // The steady estimate is what identify --from gives, and then there is no hint.
  const Result steady = run("identify " + log + " --from " + from_text + " --out " + (dir / "steady.json").string(), dir);
  ASSERT_EQ(steady.exit_code, 0) << steady.err;
  const nlohmann::json steady_report = nlohmann::json::parse(slurp(dir / "steady.json"));
  EXPECT_NEAR(transient["joint_split_from_suggested"]["value"].get<double>(),
              steady_report["rod_split"]["joint"]["value"].get<double>(), 1e-12);
  EXPECT_GT(std::abs(transient["joint_split_from_suggested"]["value"].get<double>() -
                     report["rod_split"]["joint"]["value"].get<double>()), 0.05);
  EXPECT_TRUE(steady_report["startup_transient"].is_null());
  EXPECT_EQ(steady.out.find("hint:"), std::string::npos) << steady.out;
}

TEST(Cli, SeveralLogsAreFittedEachAloneAndPooledAndTheSplitsComparedAcrossThem) {
  const fs::path dir = scratch("identify_several");
  const std::string config = (kSourceDir / "data/identify-rigid.json").string();
  const std::string a = (kSourceDir / "tests/data/identify/rigid.csv").string();
  const std::string b = (kSourceDir / "tests/data/identify/rigid-validate.csv").string();
  const Result none = run("identify " + a + " " + b + " --config " + config, dir);
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("2 logs are fitted together into one report: give --out"), std::string::npos) << none.err;

  const Result both = run("identify " + a + " " + b + " --config " + config + " --out " + (dir / "both.json").string(), dir);
  ASSERT_EQ(both.exit_code, 0) << both.err;
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "both.json"));
  ASSERT_EQ(report["logs"].size(), 2u);
  long samples = 0;
  for (const std::string& log : {a, b}) {
    // Each log's entry is what identifying it alone gives.
    const std::string name = fs::path(log).stem().string();
    ASSERT_EQ(run("identify " + log + " -q --config " + config + " --out " + (dir / (name + ".json")).string(), dir).exit_code, 0);
    const nlohmann::json alone = nlohmann::json::parse(slurp(dir / (name + ".json")));
    const nlohmann::json& entry = report["logs"][log == a ? 0 : 1];
    EXPECT_EQ(entry["log"], log);
    EXPECT_EQ(entry["samples"], alone["samples"]);
    for (const char* split : {"joint", "inertial", "gravity"}) {
      EXPECT_NEAR(entry[split]["value"].get<double>(), alone["rod_split"][split]["value"].get<double>(), 1e-12) << split;
      EXPECT_NEAR(entry[split]["std"].get<double>(), alone["rod_split"][split]["std"].get<double>(), 1e-15) << split;
    }
    samples += alone["samples"].get<long>();
  }
  EXPECT_EQ(report["samples"], samples);  // the pooled fit has them all
  // The rigid plant's inertial split moves with the motion (0.663 and 0.687), its gravity split
  // does not; but the rigid plant's model error is a smooth residual, and the honest intervals
  // (the residuals' own bandwidth) are too wide to tell the two inertial splits apart.
  const nlohmann::json& inertial = report["across_logs"]["inertial"];
  EXPECT_EQ(inertial["consistent"].get<bool>(), inertial["p_value"].get<double>() >= 0.05) << inertial.dump(1);
  EXPECT_GT(inertial["chi2"].get<double>(), report["across_logs"]["gravity"]["chi2"].get<double>() * 10);
  EXPECT_TRUE(report["across_logs"]["gravity"]["consistent"].get<bool>()) << report["across_logs"].dump(1);
  EXPECT_NE(both.out.find("across the 2 logs: inertial split 0.6628 to 0.687"), std::string::npos) << both.out;
  EXPECT_NE(both.out.find("Pooled: The data reject"), std::string::npos) << both.out;
}

TEST(Cli, AScalarGainStaysAScalarInTheResolvedConfig) {
  const fs::path dir = scratch("scalar_form");
  ASSERT_EQ(run("run " + kPaper + " -q --set duration=0.1 --set controller.kp=2500 --set controller.kd=[10,11,12] --out " +
                    (dir / "out").string(), dir).exit_code, 0);
  for (const char* file : {"summary.json", "config.json"}) {
    const nlohmann::json document = nlohmann::json::parse(slurp(dir / "out" / file));
    const nlohmann::json& controller = std::string(file) == "summary.json" ? document["config"]["controller"] : document["controller"];
    EXPECT_EQ(controller["kp"], 2500) << file;
    EXPECT_EQ(controller["kd"], nlohmann::json::parse("[10, 11, 12]")) << file;
  }
}

}  // namespace
