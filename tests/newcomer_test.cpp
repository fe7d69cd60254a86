// What a new user trips on, each behaviour as a test: --set merges objects (RFC 7396), configs may
// hold comments and trailing commas, syntax errors in words, "did you mean" of the same kind, the
// nearest subcommand and option, `help SUBCOMMAND`, one line for a problem every sweep point
// shares, Ctrl-C while a sweep checks its points, --jobs from the CPU affinity, identify given a
// run's folder or the wrong kind of file, `-` as a stream, and warnings for likely unit slips.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/commands/config.hpp"
#include "delta/commands/plausibility.hpp"
#include "delta/errors.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/io/json_text.hpp"
#include "delta/io/threads.hpp"

namespace delta {
namespace {

using test::kExe;
using test::kPaper;
using test::Result;
using test::run;
using test::scratch;
using test::slurp;
using test::write;
namespace fs = std::filesystem;
using Json = nlohmann::json;

// The paper's config with masses that are not the defaults, so "kept" and "back to the default"
// can be told apart.
fs::path heavy_config(const fs::path& dir) {
  Json config = read_json_file(kPaper);
  config.erase("$schema");
  config["plant"]["masses"] = {{"platform", 0.12}, {"long_rod", 0.05}, {"short_rod", 0.02}, {"half_disk", 0.2}};
  return write(dir, "heavy.json", config.dump(2));
}

TEST(SetMerge, AnObjectMergesIntoTheConfigsObjectKeyByKey) {
  const fs::path config = heavy_config(scratch("set_merge"));
  const Json masses = load_config(config, {R"(plant.masses={"platform":0.2})"}).resolved["plant"]["masses"];
  EXPECT_EQ(masses["platform"], 0.2);
  EXPECT_EQ(masses["long_rod"], 0.05);  // the config's, not the default 0.03
  EXPECT_EQ(masses["short_rod"], 0.02);
  EXPECT_EQ(masses["half_disk"], 0.2);
  // Deeper objects merge too; a null removes a key, so its default applies.
  const Json nested = load_config(config, {R"(plant={"masses":{"long_rod":null}})"}).resolved["plant"];
  EXPECT_EQ(nested["masses"]["long_rod"], 0.03);
  EXPECT_EQ(nested["masses"]["platform"], 0.12);
  EXPECT_EQ(nested["model"], "rigid");
  EXPECT_EQ(load_config(config, {"plant.masses.long_rod=null"}).resolved["plant"]["masses"]["long_rod"], 0.03);
  // Arrays and numbers replace.
  EXPECT_EQ(load_config(config, {"controller.kd=[10,10,12]"}).resolved["controller"]["kd"], Json::array({10.0, 10.0, 12.0}));
}

TEST(SetMerge, AnObjectOfAnotherTypeReplacesTheOneThere) {
  // The paper's controller model is lumped with a rod split; a rigid model has no split, so
  // merging would leave an unknown key. A new `type` means a new object.
  const Json model = load_config(kPaper, {R"(controller.model={"type":"rigid"})"}).resolved["controller"]["model"];
  EXPECT_EQ(model["type"], "rigid");
  EXPECT_FALSE(model.contains("rod_split"));
  // The same type merges.
  const Json same = load_config(kPaper, {R"(controller.model={"type":"lumped","rod_split":0.5})"}).resolved["controller"]["model"];
  EXPECT_EQ(same["rod_split"], 0.5);
}

TEST(SetMerge, ASweepsObjectValueMergesAsSetDoes) {
  const fs::path dir = scratch("set_merge_sweep");
  const fs::path config = heavy_config(dir);
  const fs::path sweep = write(dir, "s.json", Json{{"base", config.string()},
                                                  {"parameters", {{"plant.masses", Json::array({{{"platform", 0.2}}})}}},
                                                  {"keep_logs", false}}.dump());
  const Result ran = run("sweep " + sweep.string() + " -q --out " + (dir / "out").string(), dir);
  ASSERT_EQ(ran.exit_code, 0) << ran.err;
  const Json summary = Json::parse(slurp(dir / "out/run-0000/summary.json"));
  EXPECT_EQ(summary["config"]["plant"]["masses"]["platform"], 0.2);
  EXPECT_EQ(summary["config"]["plant"]["masses"]["long_rod"], 0.05);
}

TEST(JsonText, CommentsAndTrailingCommasAreAcceptedAndPositionsKept) {
  const std::string text = "{\n  // a comment, with \"quotes\"\n  \"a\": [1, 2,], /* more\n  lines */ \"b\": \"http://x/*y*/\",\n}\n";
  const std::string stripped = strip_json_extras(text, "t.json");
  ASSERT_EQ(stripped.size(), text.size());
  EXPECT_EQ(std::count(stripped.begin(), stripped.end(), '\n'), std::count(text.begin(), text.end(), '\n'));
  const Json parsed = Json::parse(stripped);
  EXPECT_EQ(parsed["a"], Json::array({1, 2}));
  EXPECT_EQ(parsed["b"], "http://x/*y*/");  // inside a string, nothing is a comment
  try {
    strip_json_extras("{\n \"a\": 1 /* never closed\n}", "t.json");
    ADD_FAILURE() << "an unclosed comment was accepted";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "t.json:2:9: a `/*` comment that is never closed with `*/`");
  }
}

TEST(JsonText, AConfigWithCommentsRunsLikeTheSameWithout) {
  const fs::path dir = scratch("jsonc");
  std::string text = slurp(kPaper);
  text.replace(text.find("\"gravity\": 9.81,"), 16, "\"gravity\": 9.81, // m/s^2, along -x (the device lies on its side)\n");
  text.replace(text.find("\"metrics\": {\"settle_time\": 2.0}"), 31, "/* the paper's */ \"metrics\": {\"settle_time\": 2.0,},");
  const fs::path commented = write(dir, "commented.json", text);
  EXPECT_EQ(load_config(commented).resolved, load_config(kPaper).resolved);
  const Result r = run("validate " + commented.string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(JsonText, SyntaxErrorsAreSaidInWordsWithTheirLine) {
  const fs::path dir = scratch("json_words");
  const std::vector<std::pair<std::string, std::string>> cases{
      {"{\n  \"duration\": 1\n  \"gravity\": 9.81\n}", "at line 3, column 11: expected `,` before the next key, or `}` to end the object"},
      {"{'duration': 1}", "at line 1, column 2: single quotes: JSON strings and keys take double quotes"},
      {"{\"duration\": 1", "the file ends inside the JSON"},
      {"{\"duration\": one}", "a value that is not JSON"},
      {"{\"duration\" 1}", "expected `:` between a key and its value"},
  };
  for (const auto& [text, expected] : cases) {
    const fs::path file = write(dir, "bad.json", text);
    const Result r = run("validate " + file.string(), dir);
    EXPECT_EQ(r.exit_code, 2) << text;
    EXPECT_NE(r.err.find("bad.json: malformed JSON " + (expected.rfind("at line", 0) == 0 ? expected : "")), std::string::npos)
        << text << "\n" << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << text << "\n" << r.err;
    EXPECT_EQ(r.err.find("last read"), std::string::npos) << r.err;  // not the parser's internals
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(DidYouMean, TheSameQuantityWithItsUnitComesFirst) {
  EXPECT_EQ(nearest_word("theta", {"dtheta", "theta_deg", "position"}), "theta_deg");
  EXPECT_EQ(nearest_word("theta_rad", {"dtheta", "theta_deg", "position"}), "theta_deg");
  EXPECT_EQ(nearest_word("frequency", {"frequency_hz", "phase_deg"}), "frequency_hz");
  EXPECT_EQ(nearest_word("rod_lenght", {"rod_length", "rod_spacing"}), "rod_length");  // typos as before
  EXPECT_EQ(nearest_word("rod_spacin", {"rod_length", "rod_spacing"}), "rod_spacing");
  const fs::path dir = scratch("did_you_mean");
  const Result r = run("run " + kPaper + " --set initial.theta=[0,0,0] --out " + (dir / "o").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("initial.theta: unknown key (did you mean `theta_deg`?)"), std::string::npos) << r.err;
}

TEST(DidYouMean, ASweepsStepIsExplainedAsTheCountStepsIs) {
  const fs::path dir = scratch("sweep_step");
  const fs::path sweep = write(dir, "s.json",
                               Json{{"base", kPaper}, {"parameters", {{"controller.kp", {{"from", 1000}, {"to", 3000}, {"step", 500}}}}}}.dump());
  const Result r = run("sweep " + sweep.string() + " --out " + (dir / "o").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("parameters.controller.kp.step: unknown key: a range is {from, to, steps}, where `steps` is how many "
                       "values (both ends included), not their spacing; from 1000 to 3000 in steps of 500 is \"steps\": 5"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

TEST(CommandLine, AnUnknownSubcommandGetsTheNearestAndTheList) {
  const fs::path dir = scratch("unknown_subcommand");
  Result r = run("rn", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("`rn` is not a subcommand (did you mean `delta-sim run`?); the subcommands are run, identify,"), std::string::npos)
      << r.err;
  r = run("version", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("did you mean `delta-sim --version`?"), std::string::npos) << r.err;
  r = run("run " + kPaper + " --outt x", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("run: unknown option --outt (did you mean --out?)"), std::string::npos) << r.err;
  r = run("identify x.csv --frm 1", dir);
  EXPECT_NE(r.err.find("identify: unknown option --frm (did you mean --from?)"), std::string::npos) << r.err;
}

TEST(CommandLine, HelpSubcommandPrintsItsHelpAndHelpKeysEveryConfigKey) {
  const fs::path dir = scratch("help_subcommand");
  Result r = run("help run", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Usage: delta-sim run [OPTIONS] CONFIG"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--set"), std::string::npos);
  r = run("help", dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("Subcommands:"), std::string::npos);
  r = run("help rnu", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("(did you mean `run`?)"), std::string::npos) << r.err;
  r = run("help keys", dir);
  EXPECT_EQ(r.exit_code, 0);
  for (const char* key : {"controller.kp ", "plant.masses.long_rod ", "initial.theta_deg ", "controller.wall.stiffness ",
                          "trajectory.frequency_hz ", "sensors.tau_noise_correlation_time "}) {
    EXPECT_NE(r.out.find(std::string("\n") + key), std::string::npos) << key;
  }
}

TEST(SweepMessages, AProblemEveryPointSharesIsOneLine) {
  const fs::path dir = scratch("sweep_once");
  const fs::path sweep = write(dir, "s.json", Json{{"base", kPaper}, {"parameters", {{"controller.kpp", {{"from", 1000}, {"to", 3000}, {"steps", 20}}}}}}.dump());
  const Result r = run("sweep " + sweep.string() + " --out " + (dir / "o").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 2) << r.err;
  EXPECT_NE(r.err.find("controller.kpp: unknown key (did you mean `kp`?) (and the same at 19 more points)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("20 of 20 points cannot run; nothing was run"), std::string::npos) << r.err;
  // Problems that differ point by point are still each said (up to 20 points).
  const fs::path values = write(dir, "v.json", Json{{"base", kPaper}, {"parameters", {{"controller.kp", {-1, -2, -3}}}}}.dump());
  const Result v = run("sweep " + values.string() + " --out " + (dir / "v").string(), dir);
  EXPECT_EQ(std::count(v.err.begin(), v.err.end(), '\n'), 4) << v.err;
}

TEST(SweepMessages, CtrlCWhileCheckingThePointsIsAnsweredWithinASecond) {
  const fs::path dir = scratch("sweep_check_sigint");
  // 200 points, each a 10,000 s trajectory checked tick by tick (about 2 s each in a release
  // build): the check must stop inside a point, not only between points.
  Json base = read_json_file(kPaper);
  base.erase("$schema");
  base["duration"] = 10000;
  base["output"] = {{"decimation", 1000}};
  write(dir, "long.json", base.dump());
  const fs::path sweep = write(dir, "s.json", Json{{"base", "long.json"}, {"parameters", {{"controller.kp", {{"from", 1000}, {"to", 3000}, {"steps", 200}}}}}}.dump());
  test::Spawned sweeping({"sweep", sweep.string(), "--jobs", "2", "--out", (dir / "o").string()}, dir, "sweep");
  ASSERT_TRUE(test::eventually([&] { return slurp(dir / "sweep.err").find("checking 200 configs") != std::string::npos; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto signalled = std::chrono::steady_clock::now();
  sweeping.signal(SIGINT);
  int status = 0;
  const bool ended = test::eventually([&] { return waitpid(sweeping.pid(), &status, WNOHANG) == sweeping.pid(); },
                                      std::chrono::milliseconds(1000));
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  EXPECT_TRUE(ended) << "still checking " << waited << " s after SIGINT";
  if (!ended) return;  // the destructor kills it
  EXPECT_LT(waited, 1.0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 130) << status;
  const std::string err = slurp(dir / "sweep.err");
  EXPECT_NE(err.find("sweep, while checking the points: interrupted by SIGINT; nothing written"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

TEST(SweepMessages, CommandsThatWriteAtTheEndStopAtOnceOnCtrlCAndSaySo) {
  // excite with far more starts than it can finish in the test: SIGINT ends it within a second,
  // names what was not done, and leaves no file.
  const fs::path dir = scratch("excite_sigint");
  test::Spawned exciting({"excite", kPaper, "--starts", "2000", "--evaluations", "100000", "--out", (dir / "e.json").string()},
                         dir, "excite");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto signalled = std::chrono::steady_clock::now();
  exciting.signal(SIGINT);
  int status = 0;
  const bool ended = test::eventually([&] { return waitpid(exciting.pid(), &status, WNOHANG) == exciting.pid(); },
                                      std::chrono::milliseconds(1000));
  EXPECT_TRUE(ended) << "still designing after SIGINT";
  if (!ended) return;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count(), 1.0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 130) << status;
  EXPECT_NE(slurp(dir / "excite.err").find("delta-sim excite: interrupted by SIGINT; nothing written"), std::string::npos)
      << slurp(dir / "excite.err");
  EXPECT_FALSE(fs::exists(dir / "e.json"));
}

TEST(Jobs, TheDefaultIsTheAffinityMaskBoundedByTheCgroupQuota) {
  EXPECT_EQ(jobs_for(8, std::nullopt), 8);
  EXPECT_EQ(jobs_for(8, 1.5), 2);  // a quota of 1.5 CPUs: two threads share it
  EXPECT_EQ(jobs_for(8, 0.2), 1);
  EXPECT_EQ(jobs_for(2, 4.0), 2);
  EXPECT_EQ(jobs_for(0, std::nullopt), 1);
  EXPECT_EQ(jobs_for(1000, std::nullopt), kMaxThreads);
  EXPECT_FALSE(cgroup_cpu_limit("max 100000").has_value());
  EXPECT_DOUBLE_EQ(*cgroup_cpu_limit("150000 100000"), 1.5);
  EXPECT_DOUBLE_EQ(*cgroup_cpu_limit("50000"), 0.5);  // the period defaults to 100 ms
  EXPECT_FALSE(cgroup_cpu_limit("").has_value());
  EXPECT_FALSE(cgroup_cpu_limit("garbage 1").has_value());
  // The process's own mask: `taskset -c 0` gives one thread.
  const fs::path dir = scratch("jobs_affinity");
  if (std::system("taskset -c 0 true 2>/dev/null") != 0) GTEST_SKIP() << "no taskset";
  const std::string command = "taskset -c 0 " + kExe + " workspace " + kPaper + " --set plant.actuator.torque_limit=2 --grid 4 -q --out " + (dir / "w").string();
  ASSERT_EQ(std::system(command.c_str()), 0);
  EXPECT_EQ(Json::parse(slurp(dir / "w/workspace-summary.json"))["threads"], 1);
}

TEST(IdentifyInputs, ARunsFolderOrSummaryStandsForItsLog) {
  const fs::path dir = scratch("identify_kinds");
  ASSERT_EQ(run("run " + kPaper + " -q --set duration=2 --out " + (dir / "r").string(), dir).exit_code, 0);
  Result r = run("identify " + (dir / "r").string() + " -q", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "r/log-identify.json"));
  const Json from_folder = Json::parse(slurp(dir / "r/log-identify.json"));
  EXPECT_EQ(from_folder["log"], (dir / "r/log.csv").string());
  r = run("identify " + (dir / "r/summary.json").string() + " -q --out " + (dir / "s.json").string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Json::parse(slurp(dir / "s.json"))["models"], from_folder["models"]);
  // --config given as the run's folder: its config.json.
  r = run("identify " + (dir / "r/log.csv").string() + " --config " + (dir / "r").string() + " -q --out " + (dir / "c.json").string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(IdentifyInputs, TheWrongKindOfFileSaysWhatItIs) {
  const fs::path dir = scratch("identify_wrong_kinds");
  const fs::path sweep = write(dir, "s.json", Json{{"base", kPaper}, {"parameters", {{"controller.kp", {1900}}}}}.dump());
  ASSERT_EQ(run("sweep " + sweep.string() + " -q --out " + (dir / "sw").string(), dir).exit_code, 0);
  const std::vector<std::pair<std::string, std::string>> cases{
      {sweep.string(), "s.json: is a sweep file (delta-sim sweep SWEEP.json), not a log; identify reads a log"},
      {(dir / "sw").string(), "sw: is a sweep's folder; identify fits one run's log: " + (dir / "sw/run-K/log.csv").string()},
      {(dir / "sw/run-0000").string(), "run-0000: is a run's folder without a log"},
      {(dir / "sw/run-0000/summary.json").string(), "summary.json: is the summary of a run that kept no log"},
      {kPaper, "paper.json: is JSON (a config?), not a log: give it as --config"},
  };
  for (const auto& [input, expected] : cases) {
    const Result r = run("identify " + input + " --out " + (dir / "r.json").string(), dir);
    EXPECT_EQ(r.exit_code, 2) << input;
    EXPECT_NE(r.err.find(expected), std::string::npos) << input << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  const Result c = run("identify " + (kSourceDir / "tests/data/identify/rigid.csv").string() + " --config " + sweep.string() +
                           " --out " + (dir / "r.json").string(), dir);
  EXPECT_NE(c.err.find("is a sweep file (delta-sim sweep SWEEP.json); give its base config, " + kPaper), std::string::npos) << c.err;
}

TEST(PlotInputs, AWorkspaceFolderStandsForItsMapAsARunFolderForItsLog) {
  const fs::path dir = scratch("plot_workspace_folder");
  ASSERT_EQ(run("workspace " + kPaper + " --set plant.actuator.torque_limit=2 --slice x=0.2 --grid 9 -q --out " +
                    (dir / "ws").string(), dir).exit_code, 0);
  const Result r = run("plot " + (dir / "ws").string() + " -q", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "ws/workspace-x-slice.png"));
}

TEST(Streams, DashIsStandardInOrOutWhereOneStreamMakesSenseAndRefusedElsewhere) {
  const fs::path dir = scratch("dash");
  // A config on standard input.
  Result r = run("run - -q --set duration=0.5 --out " + (dir / "r").string() + " < " + kPaper, dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Json::parse(slurp(dir / "r/config.json"))["controller"]["kp"], 1900.0);
  r = run("validate - < " + kPaper, dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("standard input: ok", 0), 0u) << r.out;
  r = run("validate - --set controller.kp=-1 < " + kPaper, dir);
  EXPECT_NE(r.err.find("delta-sim: standard input: controller.kp = -1: must be >= 0"), std::string::npos) << r.err;
  // A report on standard output, its summary on stderr.
  r = run("identify " + (dir / "r/log.csv").string() + " --out -", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Json::parse(r.out).contains("rod_split"));
  EXPECT_NE(r.err.find("alpha"), std::string::npos) << r.err;
  // Two kinds of "+-", each labelled: a parameter's standard error, a split's 95 % half-width.
  EXPECT_NE(r.err.find(" kg (1 sigma)\n"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" (95%)"), std::string::npos) << r.err;
  r = run("export-mjcf " + kPaper + " -o -", dir);
  EXPECT_NE(r.out.find("<mujoco"), std::string::npos);
  // Refused, with the reason: several files, or an input read by name.
  const std::vector<std::pair<std::string, std::string>> refused{
      {"run " + kPaper + " --out -", "--out: `-` would be standard output, but this writes log.csv, summary.json and config.json into a folder"},
      {"sweep x.json --out -", "--out: `-` would be standard output, but this writes a folder per run and results.csv into a folder"},
      {"workspace " + kPaper + " --out -", "--out: `-` would be standard output"},
      {"plot " + (dir / "r").string() + " --out -", "--out: `-` would be standard output"},
      {"identify -", "LOG: `-` (standard input) is not accepted here: identify reads a log by name"},
      {"plot -", "INPUT: `-` (standard input) is not accepted here"},
      {"sweep -", "SWEEP: `-` (standard input) is not accepted here"},
  };
  for (const auto& [arguments, expected] : refused) {
    const Result refusal = run(arguments, dir);
    EXPECT_EQ(refusal.exit_code, 2) << arguments;
    EXPECT_NE(refusal.err.find(expected), std::string::npos) << arguments << "\n" << refusal.err;
  }
  EXPECT_FALSE(fs::exists(dir / "-"));
}

TEST(Plausibility, LikelyUnitSlipsAreWarnedOfWithTheValueMeant) {
  EXPECT_TRUE(plausibility_warnings(read_json_file(kPaper)).empty());
  EXPECT_TRUE(load_config(kSourceDir / "data/wall.json").warnings.empty());
  const auto period = load_config(kPaper, {"controller.period=1"}).warnings;
  ASSERT_EQ(period.size(), 1u);
  EXPECT_NE(period[0].find("controller.period = 1 s is far outside a haptic device's range"), std::string::npos) << period[0];
  EXPECT_NE(period[0].find("milliseconds written as seconds? then write 0.001"), std::string::npos) << period[0];
  const auto mass = load_config(kPaper, {"plant.masses.long_rod=40"}).warnings;
  ASSERT_EQ(mass.size(), 1u);
  EXPECT_NE(mass[0].find("plant.masses.long_rod = 40 kg"), std::string::npos);
  EXPECT_NE(mass[0].find("grams written as kilograms? then write 0.04"), std::string::npos) << mass[0];
  // On the command line: before the run, and after the error a slip causes.
  const fs::path dir = scratch("plausibility");
  Result r = run("run " + kPaper + " -q --set plant.masses.long_rod=40 --set duration=0.1 --out " + (dir / "r").string(), dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.err.find("delta-sim: warning: " + kPaper + ": plant.masses.long_rod = 40 kg"), std::string::npos) << r.err;
  r = run("validate " + kPaper + " --set geometry.rod_length=243.51", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("parallel singularity"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("warning: " + kPaper + ": geometry.rod_length = 243.51 m is far outside a haptic device's range (up to 2 m); "
                       "millimetres written as metres? then write 0.24351"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace delta
