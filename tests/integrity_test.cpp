// Outputs that stay whole and inputs that are checked, on the surfaces a user hands to someone else:
// a sweep's folders under --merge, tampered manifests, links planted in an output folder,
// workspace maps written as a pair, figures replaced as a set, threads and signals.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <functional>
#include <map>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/csv.hpp"
#include "delta/errors.hpp"
#include "delta/output_files.hpp"
#include "delta/sweep.hpp"
#include "delta/sweep_command.hpp"
#include "delta/threads.hpp"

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
  EXPECT_EQ(rows[0].at("rms"), "");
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
  const int first_code = first.wait().exit_code;
  // Either the second met the lock (exit 2, "in use by"), or it ran before or after the first.
  if (second.exit_code == 2) {
    EXPECT_NE(second.err.find("in use by"), std::string::npos) << second.err;
  }
  EXPECT_EQ(first_code, 0);
  const Json summary = Json::parse(slurp(dir / "m/workspace-summary.json"));
  const CsvRecords csv = read_csv_records(dir / "m/workspace.csv");
  EXPECT_EQ(static_cast<long>(csv.rows.size()), summary["points"].get<long>()) << "the pair comes from two maps";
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

}  // namespace
}  // namespace delta
