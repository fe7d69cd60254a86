// Outputs that stay whole and inputs that are checked, on the surfaces a user hands to someone else:
// a sweep's folders under --merge, tampered manifests, links planted in an output folder,
// workspace maps written as a pair, figures replaced as a set, threads and signals.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <thread>

#include <functional>
#include <map>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/io/csv.hpp"
#include "delta/errors.hpp"
#include "delta/io/output_files.hpp"
#include "delta/commands/sweep.hpp"
#include "delta/commands/sweep_command.hpp"
#include "delta/io/threads.hpp"

namespace delta {
namespace {

using namespace delta::test;
using Json = nlohmann::json;

fs::path write_json(const fs::path& dir, const std::string& name, const Json& document) {
  return write(dir, name, document.dump(2));
}

Json two_point_sweep(double first_kp) {
  return {{"base", {{"duration", 0.2}, {"metrics", {{"settle_time", 0.1}}}}},
          {"parameters", {{"controller.kp", {first_kp, 2500}}}}};
}

SweepOutcome sweep_into(const fs::path& file, const fs::path& out) {
  SweepOptions options;
  options.jobs = 2;
  options.out = out;
  options.quiet = true;
  return run_sweep(read_sweep(file), options);
}

std::vector<std::map<std::string, std::string>> results_of(const fs::path& file) {
  const CsvRecords records = read_csv_records(file);
  std::vector<std::map<std::string, std::string>> rows;
  for (const auto& record : records.rows) {
    auto& row = rows.emplace_back();
    for (std::size_t c = 0; c < records.header.size(); ++c) row[records.header[c]] = record[c];
  }
  return rows;
}

Json with_base(Json sweep) {
  sweep["base"] = kPaper;
  return sweep;
}

// ---- merge trusts nothing it did not check -------------------------------------------------------

TEST(MergeIntegrity, ARunFolderOfAnotherSweepOrALinkIsMissingNotMerged) {
  const fs::path dir = scratch("merge_integrity");
  sweep_into(write_json(dir, "a.json", with_base(two_point_sweep(1000))), dir / "A");
  sweep_into(write_json(dir, "b.json", with_base(two_point_sweep(1900))), dir / "B");
  // B's manifest over A's run folders: B's parameter values with A's metrics, unless hashes are checked.
  fs::create_directories(dir / "forged");
  fs::copy_file(dir / "B/sweep-manifest.json", dir / "forged/sweep-manifest.json");
  fs::copy(dir / "A/run-0000", dir / "forged/run-0000", fs::copy_options::recursive);  // kp 1000, not 1900
  fs::copy(dir / "B/run-0001", dir / "forged/run-0001", fs::copy_options::recursive);  // the same point in both
  const MergeOutcome forged = merge_sweeps({dir / "forged"}, dir / "m1", LockWait::fail);
  EXPECT_EQ(forged.ok, 1u);
  EXPECT_EQ(forged.other, 1u);
  ASSERT_EQ(forged.refused.size(), 1u);
  EXPECT_NE(forged.refused[0].find("config_hash"), std::string::npos) << forged.refused[0];
  const auto rows = results_of(dir / "m1/results.csv");
  EXPECT_EQ(rows[0].at("status"), "missing");
  EXPECT_EQ(rows[0].at("rms_m"), "");
  EXPECT_EQ(rows[1].at("status"), "ok");
  // A run folder that is a link to the right run is not followed either.
  fs::create_directories(dir / "linked");
  fs::copy_file(dir / "B/sweep-manifest.json", dir / "linked/sweep-manifest.json");
  fs::create_directory_symlink(dir / "B/run-0000", dir / "linked/run-0000");
  const MergeOutcome linked = merge_sweeps({dir / "linked"}, dir / "m2", LockWait::fail);
  EXPECT_EQ(linked.ok, 0u);
  ASSERT_EQ(linked.refused.size(), 1u);
  EXPECT_NE(linked.refused[0].find("symbolic link"), std::string::npos) << linked.refused[0];
  // Through the command: exit 1 (points missing), the refused folder named on stderr.
  const Result r = run("sweep --merge '" + (dir / "forged").string() + "' --out '" + (dir / "m3").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("not merged: " + (dir / "forged/run-0000").string()), std::string::npos) << r.err;
}

TEST(MergeIntegrity, ATamperedManifestIsBadInputNamedByItsPath) {
  const fs::path dir = scratch("merge_manifest");
  sweep_into(write_json(dir, "zip.json", with_base({{"mode", "zip"}, {"parameters", {{"controller.kp", {1000, 1900}},
                                                                                       {"controller.kd", {10, 12}}}}})),
             dir / "S");
  const Json original = Json::parse(slurp(dir / "S/sweep-manifest.json"));
  struct Case {
    std::string what;
    std::function<void(Json&)> tamper;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"zip with an empty list", [](Json& m) { m["definition"]["parameters"][1][1] = Json::array(); }, "at least 1"},
      {"zip of unequal lists", [](Json& m) { m["definition"]["parameters"][1][1] = {1}; }, "equal length"},
      {"a grid of 1000^4 points",
       [](Json& m) {
         m["definition"]["mode"] = "grid";
         m["definition"]["parameters"] = Json::array();
         for (const char* p : {"controller.kp", "controller.kd", "duration", "gravity"}) {
           m["definition"]["parameters"].push_back(Json::array({p, {{"from", 1}, {"to", 2}, {"steps", 1000}}}));
         }
       },
       "at most"},
      {"1e12 random samples",
       [](Json& m) {
         m["definition"]["mode"] = "random";
         m["definition"]["samples"] = 1000000000000;
         m["definition"]["parameters"] = Json::array({Json::array({"controller.kp", {{"from", 1000}, {"to", 2000}}})});
       },
       "samples"},
      {"samples -1",
       [](Json& m) {
         m["definition"]["mode"] = "random";
         m["definition"]["samples"] = -1;
         m["definition"]["parameters"] = Json::array({Json::array({"controller.kp", {{"from", 1000}, {"to", 2000}}})});
       },
       "samples"},
      {"steps -5",
       [](Json& m) {
         m["definition"]["mode"] = "grid";
         m["definition"]["parameters"] = Json::array({Json::array({"controller.kp", {{"from", 1000}, {"to", 2000}, {"steps", -5}}})});
       },
       "steps"},
      {"parameters not a list", [](Json& m) { m["definition"]["parameters"] = 7; }, "parameters"},
      {"no definition", [](Json& m) { m["definition"] = "x"; }, "definition"},
  };
  for (const Case& c : cases) {
    Json manifest = original;
    c.tamper(manifest);
    std::ofstream(dir / "S/sweep-manifest.json") << manifest.dump(2);
    const Result r = run("sweep --merge '" + (dir / "S").string() + "' --out '" + (dir / "m").string() + "'", dir);
    EXPECT_EQ(r.exit_code, 2) << c.what << ": " << r.err;
    EXPECT_NE(r.err.find("sweep-manifest.json"), std::string::npos) << c.what << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.what << ": " << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << c.what << ": " << r.err;
  }
}

TEST(SweepIntegrity, ALinkPlantedAsARunFolderIsRefusedAndItsTargetUntouched) {
  const fs::path dir = scratch("sweep_link");
  const fs::path file = write_json(dir, "s.json", with_base(two_point_sweep(1000)));
  fs::create_directories(dir / "S");
  fs::create_directories(dir / "elsewhere");
  write(dir / "elsewhere", "config.json", "precious");
  fs::create_directory_symlink(dir / "elsewhere", dir / "S/run-0000");
  const Result r = run("sweep '" + file.string() + "' --out '" + (dir / "S").string() + "' -q", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("run-0000: is a symbolic link"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "elsewhere/config.json"), "precious");
  // A link at results.csv is replaced by the file, not written through.
  fs::remove(dir / "S/run-0000");
  fs::create_symlink(dir / "elsewhere/config.json", dir / "S/results.csv");
  const Result again = run("sweep '" + file.string() + "' --out '" + (dir / "S").string() + "' -q", dir);
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(slurp(dir / "elsewhere/config.json"), "precious");
  EXPECT_FALSE(fs::is_symlink(dir / "S/results.csv"));
}

// ---- output folders ------------------------------------------------------------------------------

TEST(OutputIntegrity, FilesWrittenTogetherAreAllNewOrAllAsBefore) {
  const fs::path dir = scratch("files_together");
  write(dir, "a.png", "old a");
  write(dir, "b.png", "old b");
  fs::create_directory(dir / "c.png");  // the third cannot be written: nothing is replaced
  EXPECT_THROW(write_files_together(dir, {{"a.png", "new a"}, {"b.png", "new b"}, {"c.png", "new c"}}), InputError);
  EXPECT_EQ(slurp(dir / "a.png"), "old a");
  EXPECT_EQ(slurp(dir / "b.png"), "old b");
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
  }
  fs::remove(dir / "c.png");
  const auto written = write_files_together(dir, {{"a.png", "new a"}, {"b.png", "new b"}, {"c.png", "new c"}});
  EXPECT_EQ(written.size(), 3u);
  EXPECT_EQ(slurp(dir / "c.png"), "new c");
}

TEST(OutputIntegrity, OutputFolderProblemsAreExitThreeOrTwoWithTheirName) {
  const fs::path dir = scratch("output_folders");
  const std::string map = "workspace " + kPaper + " --grid 3 --set plant.actuator.torque_limit=2 -q --out ";
  const fs::path file = write(dir, "a-file", "x");
  Result r = run(map + "'" + file.string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("a-file: exists and is not a folder"), std::string::npos) << r.err;
  r = run(map + "/dev/null", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  if (geteuid() != 0) {  // root writes anywhere
    fs::create_directories(dir / "locked");
    chmod((dir / "locked").c_str(), 0500);
    r = run(map + "'" + (dir / "locked/map").string() + "'", dir);
    EXPECT_EQ(r.exit_code, 3) << r.err;
    chmod((dir / "locked").c_str(), 0700);
  }
  // A temporary planted where the old code wrote its own does not matter any more.
  fs::create_directories(dir / "map");
  fs::create_symlink("/etc/passwd", dir / "map/.workspace.csv.tmp");
  r = run(map + "'" + (dir / "map").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir / "map/workspace.csv"));
  EXPECT_TRUE(fs::is_regular_file(dir / "map/workspace-summary.json"));
}

TEST(OutputIntegrity, TwoWorkspaceMapsIntoOneFolderNeverLeaveAMixedPair) {
  const fs::path dir = scratch("workspace_pair");
  const std::string map = "workspace " + kPaper + " --set plant.actuator.torque_limit=2 -q --out '" + (dir / "m").string() + "'";
  Spawned first({"workspace", kPaper, "--set", "plant.actuator.torque_limit=2", "-q", "--grid", "41", "--out", (dir / "m").string()}, dir, "first");
  const Result second = run(map + " --grid 5", dir);
  const Result first_result = first.wait();
  // Whichever came second met the lock (exit 2, "in use by"), or they ran one after the other;
  // at least one of them wrote its map.
  for (const Result* result : {&first_result, &second}) {
    if (result->exit_code == 2) {
      EXPECT_NE(result->err.find("in use by"), std::string::npos) << result->err;
    } else {
      EXPECT_EQ(result->exit_code, 0) << result->err;
    }
  }
  EXPECT_TRUE(first_result.exit_code == 0 || second.exit_code == 0);
  const Json summary = Json::parse(slurp(dir / "m/workspace-summary.json"));
  const CsvRecords csv = read_csv_records(dir / "m/workspace.csv");
  EXPECT_EQ(static_cast<long>(csv.rows.size()), summary["points"].get<long>()) << "the pair comes from two maps";
}

// ---- signals -------------------------------------------------------------------------------------

// The processes whose command line mentions `text`.
int processes_mentioning(const std::string& text) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string command = slurp(entry.path() / "cmdline");
    std::replace(command.begin(), command.end(), '\0', ' ');
    if (command.find(text) != std::string::npos) ++count;
  }
  return count;
}

TEST(Signals, AnInterruptedPlotEndsGnuplotAndLeavesNoTemporaryFolder) {
  const fs::path dir = scratch("plot_signal");
  ASSERT_EQ(run("run " + kPaper + " --set duration=0.5 -q --out '" + (dir / "r").string() + "'", dir).exit_code, 0);
  const fs::path temporary = dir / "tmp";
  fs::create_directories(temporary);
  const char* previous = std::getenv("TMPDIR");
  const std::string kept = previous ? previous : "";
  setenv("TMPDIR", temporary.c_str(), 1);
  // Huge images keep gnuplot busy for seconds: the signal comes while it draws.
  Spawned plot({"plot", (dir / "r").string(), "--out", (dir / "figs").string(), "--size", "8000x6000", "-q"}, dir, "plot");
  if (previous) setenv("TMPDIR", kept.c_str(), 1); else unsetenv("TMPDIR");
  ASSERT_TRUE(eventually([&] { return processes_mentioning(temporary.string()) > 0; })) << "gnuplot never started";
  plot.signal(SIGTERM);
  const Result result = plot.wait();
  EXPECT_EQ(result.exit_code, 128 + SIGTERM) << result.err;
  EXPECT_NE(result.err.find("plot: interrupted by SIGTERM; nothing written"), std::string::npos) << result.err;
  EXPECT_TRUE(eventually([&] { return processes_mentioning(temporary.string()) == 0; }, std::chrono::milliseconds(3000)))
      << "gnuplot still running";
  EXPECT_TRUE(fs::is_empty(temporary)) << "the temporary folder was left behind";
  EXPECT_FALSE(fs::exists(dir / "figs"));
}

TEST(Signals, AnInterruptedWorkspaceMapLeavesTheFolderAsItWas) {
  const fs::path dir = scratch("workspace_signal");
  const std::string config = kPaper;
  fs::create_directories(dir / "m");
  write(dir / "m", "workspace.csv", "earlier");
  Spawned map({"workspace", config, "--set", "plant.actuator.torque_limit=2", "--grid", "120", "--jobs", "1", "-q", "--out",
               (dir / "m").string()}, dir, "map");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  map.signal(SIGINT);
  const Result result = map.wait();
  EXPECT_EQ(result.exit_code, 128 + SIGINT) << result.err;
  EXPECT_EQ(slurp(dir / "m/workspace.csv"), "earlier");
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".staging-"), std::string::npos) << entry.path();
  }
}

TEST(Signals, ASweepAnswersASignalWithinASecondWhileItChecksItsPoints) {
  const fs::path dir = scratch("sweep_check_signal");
  const fs::path file = write_json(dir, "big.json", with_base({{"mode", "random"}, {"samples", 300000},
                                                               {"parameters", {{"controller.kp", {{"from", 1000}, {"to", 3000}}}}}}));
  Spawned sweep({"sweep", file.string(), "--out", (dir / "S").string()}, dir, "sweep");
  ASSERT_TRUE(eventually([&] { return slurp(dir / "sweep.err").find("checking 300000 configs") != std::string::npos; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto signalled = std::chrono::steady_clock::now();
  sweep.signal(SIGTERM);
  const Result result = sweep.wait();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  EXPECT_EQ(result.exit_code, 128 + SIGTERM) << result.err;
  EXPECT_LT(seconds, 1.0);
  EXPECT_NE(result.err.find("while checking the points: interrupted by SIGTERM; nothing written"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(dir / "S"));
}

// ---- threads -------------------------------------------------------------------------------------

TEST(Threads, NeverMoreThreadsThanWorkOrTheCap) {
  EXPECT_EQ(worker_count(100000, 3), 3);
  EXPECT_EQ(worker_count(100000, 1000000), kMaxThreads);
  EXPECT_EQ(worker_count(0, 0), 1);
  EXPECT_GE(worker_count(0, 1000), 1);
  const fs::path dir = scratch("sweep_jobs");
  const fs::path file = write_json(dir, "s.json", with_base(two_point_sweep(1000)));
  const Result r = run("sweep '" + file.string() + "' --jobs 100000 -q --out '" + (dir / "S").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// ---- identify on several logs --------------------------------------------------------------------

TEST(PooledLogs, EachLogUsesItsOwnMechanismAndDifferentMechanismsAreNotPooled) {
  const fs::path dir = scratch("pooled_mechanisms");
  const std::string base = "run " + kPaper + " --set duration=1 -q ";
  ASSERT_EQ(run(base + "--out '" + (dir / "A").string() + "'", dir).exit_code, 0);
  ASSERT_EQ(run(base + "--set plant.masses.long_rod=0.05 --out '" + (dir / "B").string() + "'", dir).exit_code, 0);
  ASSERT_EQ(run(base + "--set trajectory.amplitude=[0,0.05,0.05] --out '" + (dir / "C").string() + "'", dir).exit_code, 0);
  const std::string a = (dir / "A/log.csv").string(), b = (dir / "B/log.csv").string(), c = (dir / "C/log.csv").string();
  // B's mechanism is not A's: refused, naming the difference.
  Result r = run("identify '" + a + "' '" + b + "' --out '" + (dir / "ab.json").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("masses.long_rod: 0.03 vs 0.05"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "ab.json"));
  // The same mechanism, another motion: pooled, each with its own config.
  r = run("identify '" + a + "' '" + c + "' -q --out '" + (dir / "ac.json").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // --config: one mechanism for all, said so.
  r = run("identify '" + a + "' '" + b + "' -q --config '" + (dir / "A/config.json").string() + "' --out '" +
              (dir / "ab.json").string() + "'",
          dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(slurp(dir / "ab.json").find("is the mechanism of every log"), std::string::npos);
  // A hard link to the same log is the same data.
  fs::create_hard_link(a, dir / "link.csv");
  r = run("identify '" + a + "' '" + (dir / "link.csv").string() + "' --out '" + (dir / "aa.json").string() + "'", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("is the same file as"), std::string::npos) << r.err;
}

TEST(PooledLogs, AStillLogWithZeroTorqueIsNotIdentifiable) {
  const fs::path dir = scratch("still_silent");
  std::string log = "t,theta1,theta2,theta3,tau1,tau2,tau3\n";
  for (int i = 0; i < 2000; ++i) log += std::to_string(0.001 * i) + ",0,0,0,0,0,0\n";
  write(dir, "zero.csv", log);
  const Result r = run("identify '" + (dir / "zero.csv").string() + "' -q --default-mechanism --out '" + (dir / "zero.json").string() + "'", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json report = Json::parse(slurp(dir / "zero.json"));
  for (const char* split : {"joint", "inertial", "gravity"}) {
    EXPECT_EQ(report["rod_split"][split]["verdict"], "not identifiable") << split << ": " << report["rod_split"][split].dump();
  }
  EXPECT_NE(report["rod_split"]["gravity"]["reason"].get<std::string>().find("zero torque"), std::string::npos);
}

}  // namespace
}  // namespace delta
