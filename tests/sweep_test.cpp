// delta-sim sweep: the points of grid, zip and random/LHS sweeps; results.csv; resuming by config
// hash; failing points; shards and merge; points checked before anything runs; interruption.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/io/csv.hpp"
#include "delta/errors.hpp"
#include "delta/io/schemas.hpp"
#include "delta/commands/sweep.hpp"
#include "delta/commands/sweep_command.hpp"

namespace delta {
namespace {

using namespace delta::test;
using Json = nlohmann::json;
using Table = std::vector<std::map<std::string, std::string>>;

// results.csv as rows of column -> cell (the library's RFC 4180 reader).
Table read_results(const fs::path& file) {
  const CsvRecords records = read_csv_records(file);
  Table table;
  for (const std::vector<std::string>& record : records.rows) {
    std::map<std::string, std::string>& row = table.emplace_back();
    for (std::size_t c = 0; c < records.header.size(); ++c) row[records.header[c]] = record[c];
  }
  return table;
}

fs::path write_sweep(const fs::path& dir, const std::string& name, Json sweep) {
  if (!sweep.contains("base")) sweep["base"] = kPaper;
  return write(dir, name, sweep.dump(2));
}

// Every point of a sweep, as a list.
std::vector<std::vector<Json>> sweep_points(const SweepDefinition& sweep) {
  const SweepPoints points(sweep);
  std::vector<std::vector<Json>> all;
  for (std::size_t i = 0; i < points.size(); ++i) all.push_back(points[i]);
  return all;
}

// Two results.csv files have the same rows, the runs' timings aside.
void expect_same_rows(const fs::path& expected_file, const fs::path& file, std::size_t rows) {
  Table expected = read_results(expected_file), table = read_results(file);
  ASSERT_EQ(table.size(), rows);
  ASSERT_EQ(expected.size(), rows);
  for (std::size_t i = 0; i < rows; ++i) {
    expected[i].erase("wall_time_s");
    table[i].erase("wall_time_s");
    EXPECT_EQ(expected[i], table[i]) << "row " << i;
  }
}

SweepOutcome sweep_into(const fs::path& file, const fs::path& out, int jobs = 2, Shard shard = {}) {
  SweepOptions options;
  options.jobs = jobs;
  options.out = out;
  options.quiet = true;
  options.shard = shard;
  return run_sweep(read_sweep(file), options);
}

const Json kGrid = {{"mode", "grid"},
                    {"base", {{"duration", 0.3}, {"metrics", {{"settle_time", 0.2}}}}},
                    {"parameters", {{"controller.kp", {1000, 1900, 3000}},
                                    {"plant.masses.long_rod", {{"from", 0.01}, {"to", 0.05}, {"steps", 3}}}}}};

TEST(Sweep, AThreeByThreeGridGivesNineRowsWithTheSweptValues) {
  const fs::path dir = scratch("sweep_grid");
  const SweepOutcome outcome = sweep_into(write_sweep(dir, "grid.json", kGrid), dir / "out");
  EXPECT_EQ(outcome.points, 9u);
  EXPECT_EQ(outcome.ok, 9u);
  const Table rows = read_results(dir / "out/results.csv");
  ASSERT_EQ(rows.size(), 9u);
  const std::vector<std::string> kp{"1000", "1900", "3000"}, rod{"0.01", "0.03", "0.05"};
  for (std::size_t i = 0; i < 9; ++i) {
    const auto& row = rows[i];
    EXPECT_EQ(row.at("run"), run_name(i, 9));
    EXPECT_EQ(row.at("status"), "ok");
    EXPECT_EQ(row.at("controller.kp"), kp[i / 3]);  // the first parameter varies slowest
    EXPECT_EQ(row.at("plant.masses.long_rod"), rod[i % 3]);
    EXPECT_GT(std::stod(row.at("settled_max_m")), 0.0);
    EXPECT_EQ(row.at("error"), "");
    // The run used those values.
    const Json summary = Json::parse(slurp(dir / "out" / row.at("run") / "summary.json"));
    EXPECT_EQ(summary["config"]["controller"]["kp"], std::stod(kp[i / 3]));
    EXPECT_EQ(summary["config"]["plant"]["masses"]["long_rod"], std::stod(rod[i % 3]));
    EXPECT_TRUE(summary["log"].is_null());  // keep_logs is off by default
    EXPECT_FALSE(fs::exists(dir / "out" / row.at("run") / "log.csv"));
  }
  // Each point is its own run: the rod mass changes the result at the same gains.
  EXPECT_NE(rows[3].at("settled_max_m"), rows[5].at("settled_max_m"));
}

TEST(Sweep, ZipTakesTheListsSideBySideInTheFilesOrder) {
  const fs::path dir = scratch("sweep_zip");
  // Written by hand: the file's key order (kp before kd) is the parameters' order.
  const std::string zip = R"({"base": {}, "mode": "zip", "parameters": {
      "controller.kp": [1, 2, 3], "controller.kd": {"from": 10, "to": 30, "steps": STEPS},
      "plant.model": ["rigid", "lumped", "rigid"]}})";
  std::string text = zip;
  text.replace(text.find("STEPS"), 5, "3");
  const SweepDefinition sweep = read_sweep(write(dir, "zip.json", text));
  EXPECT_EQ(results_columns(sweep)[2], "controller.kp");
  EXPECT_EQ(results_columns(sweep)[3], "controller.kd");
  const auto points = sweep_points(sweep);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[1], (std::vector<Json>{2, 20, "lumped"}));
  EXPECT_TRUE(points[2][1].is_number_integer());  // integer ends, integer steps: integers
  text = zip;
  text.replace(text.find("STEPS"), 5, "4");
  try {
    read_sweep(write(dir, "zip.json", text));
    ADD_FAILURE() << "unequal zip lengths were accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("parameters.controller.kd: zip needs lists of equal length: 4 values here, 3 for controller.kp"),
              std::string::npos) << error.what();
  }
}

TEST(Sweep, RandomPointsAreSeededAndLatinHypercubeFillsEveryStratumOnce) {
  const fs::path dir = scratch("sweep_random");
  Json random = {{"mode", "random"}, {"samples", 50}, {"seed", 7},
                 {"parameters", {{"controller.kp", {{"from", 1000}, {"to", 3000}}},
                                 {"plant.masses.platform", {{"from", 0.05}, {"to", 0.15}}}}}};
  const auto uniform = sweep_points(read_sweep(write_sweep(dir, "a.json", random)));
  EXPECT_EQ(uniform, sweep_points(read_sweep(write_sweep(dir, "b.json", random))));  // same seed, same points
  random["seed"] = 8;
  EXPECT_NE(uniform, sweep_points(read_sweep(write_sweep(dir, "c.json", random))));
  random["latin_hypercube"] = true;
  const auto lhs = sweep_points(read_sweep(write_sweep(dir, "d.json", random)));
  ASSERT_EQ(lhs.size(), 50u);
  const double lo[2] = {1000, 0.05}, hi[2] = {3000, 0.15};
  for (int d = 0; d < 2; ++d) {
    std::set<int> strata;
    for (const auto& point : uniform) {
      EXPECT_GE(point[d].get<double>(), lo[d]);
      EXPECT_LT(point[d].get<double>(), hi[d]);
    }
    for (const auto& point : lhs) {
      const double u = (point[d].get<double>() - lo[d]) / (hi[d] - lo[d]);
      strata.insert(static_cast<int>(u * 50));
    }
    EXPECT_EQ(strata.size(), 50u) << "parameter " << d;  // one point in each of the 50 strata
    EXPECT_EQ(*strata.begin(), 0);
    EXPECT_EQ(*strata.rbegin(), 49);
  }
  // Uniform draws do not fill every stratum (the test can tell the two apart).
  std::set<int> uniform_strata;
  for (const auto& point : uniform) uniform_strata.insert(static_cast<int>((point[0].get<double>() - 1000) / 2000 * 50));
  EXPECT_LT(uniform_strata.size(), 50u);
}

TEST(Sweep, ARerunRunsNothingNewAndAChangedPointReRunsOnlyThatPoint) {
  const fs::path dir = scratch("sweep_resume");
  const fs::path file = write_sweep(dir, "grid.json", kGrid);
  EXPECT_EQ(sweep_into(file, dir / "out").skipped, 0u);
  const std::string before = slurp(dir / "out/run-0004/summary.json");
  const SweepOutcome again = sweep_into(file, dir / "out");
  EXPECT_EQ(again.skipped, 9u);
  EXPECT_EQ(again.ok, 9u);
  EXPECT_EQ(slurp(dir / "out/run-0004/summary.json"), before);  // not rewritten
  Json changed = kGrid;
  changed["parameters"]["controller.kp"][2] = 3100;  // points 6, 7, 8 change
  const SweepOutcome third = sweep_into(write_sweep(dir, "grid.json", changed), dir / "out");
  EXPECT_EQ(third.skipped, 6u);
  EXPECT_EQ(read_results(dir / "out/results.csv")[7].at("controller.kp"), "3100");
  changed["base"]["duration"] = 0.4;  // a changed base re-runs everything
  EXPECT_EQ(sweep_into(write_sweep(dir, "grid.json", changed), dir / "out").skipped, 0u);
}

// A point reads its trajectory from a CSV file: rewriting that file with other values of the same
// size changes every point's config_hash, so the next sweep runs them all again.
TEST(Sweep, ARewrittenInputFileOfTheSameSizeRunsItsPointsAgain) {
  for (const bool keep_runs : {true, false}) {
  SCOPED_TRACE(keep_runs ? "folders" : "results only");
  const fs::path dir = scratch(keep_runs ? "sweep_input_edit" : "sweep_input_edit_results_only");
  auto path_csv = [](const char* z) {
    return std::string("t,x,y,z\n0,0.2,0,") + z + "\n0.1,0.2,0.01," + z + "\n0.2,0.2,0.02," + z + "\n0.3,0.2,0.03," + z + "\n";
  };
  write(dir, "path.csv", path_csv("0.01"));
  Json base = Json::parse(slurp(kSourceDir / "data/paper.json"));
  base["duration"] = 0.3;
  base["metrics"] = {{"settle_time", 0.2}};
  base["trajectory"] = {{"type", "csv"}, {"file", "path.csv"}};
  write(dir, "base.json", base.dump());
  const Json sweep = {{"base", "base.json"}, {"keep_runs", keep_runs}, {"parameters", {{"controller.kp", {1000, 1900}}}}};
  const fs::path file = write_sweep(dir, "sweep.json", sweep);
  ASSERT_EQ(sweep_into(file, dir / "out").ok, 2u);
  const std::string before = slurp(dir / "out/results.csv");
  EXPECT_EQ(sweep_into(file, dir / "out").skipped, 2u);  // nothing changed
  const std::string old_csv = slurp(dir / "path.csv");
  write(dir, "path.csv", path_csv("0.02"));
  ASSERT_EQ(slurp(dir / "path.csv").size(), old_csv.size());
  const SweepOutcome again = sweep_into(file, dir / "out");
  EXPECT_EQ(again.skipped, 0u);
  EXPECT_EQ(again.ok, 2u);
  EXPECT_NE(slurp(dir / "out/results.csv"), before);
  EXPECT_EQ(fs::exists(dir / "out/run-0000"), keep_runs);
  }
}

// ---- results only (keep_runs: false) ----------------------------------------------------------

const Json kResultsOnly = {{"base", {{"duration", 0.3}, {"metrics", {{"settle_time", 0.2}}}}},
                           {"keep_runs", false},
                           {"parameters", {{"controller.kp", {1000, 1900, 1e7}}}}};  // 1e7 at 1 ms diverges

TEST(SweepResultsOnly, RunsThatEndOkAreRowsWithTheirHashAndAFailedRunKeepsItsFolderAndLog) {
  const fs::path dir = scratch("sweep_results_only");
  const fs::path file = write_sweep(dir, "ro.json", kResultsOnly);
  const SweepOutcome first = sweep_into(file, dir / "out");
  EXPECT_EQ(first.ok, 2u);
  EXPECT_EQ(first.failed, 1u);
  EXPECT_FALSE(fs::exists(dir / "out/run-0000"));
  EXPECT_FALSE(fs::exists(dir / "out/run-0001"));
  const Json failed = Json::parse(slurp(dir / "out/run-0002/summary.json"));
  EXPECT_EQ(failed["status"], "failed");
  EXPECT_TRUE(fs::exists(dir / "out/run-0002/log.csv")) << "the log up to the failure";
  const Table rows = read_results(dir / "out/results.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[2].at("config_hash"), failed["config_hash"].get<std::string>());
  // Any point's folder comes back with --point, stating the hash its row holds.
  const Result alone = run("sweep " + file.string() + " --point 1 --out " + (dir / "one").string() + " -q", dir);
  ASSERT_EQ(alone.exit_code, 0) << alone.err;
  const Json one = Json::parse(slurp(dir / "one/summary.json"));
  EXPECT_EQ(rows[1].at("config_hash"), one["config_hash"].get<std::string>());
  EXPECT_DOUBLE_EQ(std::stod(rows[1].at("rms_m")), one["tracking_error_m"]["rms"].get<double>()) << "the same run";
  // Resume reads the rows: nothing runs again; a changed point runs alone.
  EXPECT_EQ(sweep_into(file, dir / "out").skipped, 3u);
  Json changed = kResultsOnly;
  changed["parameters"]["controller.kp"][1] = 2000;
  const SweepOutcome third = sweep_into(write_sweep(dir, "ro.json", changed), dir / "out");
  EXPECT_EQ(third.skipped, 2u);
  EXPECT_EQ(read_results(dir / "out/results.csv")[1].at("controller.kp"), "2000");
  EXPECT_FALSE(fs::exists(dir / "out/run-0001"));
  // A folder sweep's results.csv has no config_hash column: its folders hold it.
  EXPECT_EQ(results_columns(read_sweep(write_sweep(dir, "grid.json", kGrid))).back(), "error");
}

// The message of a merge that is refused (InputError), or "" when it is not.
std::string merge_refusal(const std::vector<fs::path>& shards, const fs::path& out) {
  try {
    merge_sweeps(shards, out, LockWait::fail);
  } catch (const InputError& error) {
    return error.what();
  }
  return {};
}

TEST(SweepResultsOnly, ShardsMergedEqualTheUnshardedSweep) {
  const fs::path dir = scratch("sweep_results_only_shards");
  Json grid = kGrid;
  grid["keep_runs"] = false;
  const fs::path file = write_sweep(dir, "grid.json", grid);
  sweep_into(file, dir / "whole");
  std::vector<fs::path> shards;
  for (long k = 0; k < 3; ++k) {
    shards.push_back(dir / ("shard-" + std::to_string(k)));
    sweep_into(file, shards.back(), 1, Shard{k, 3});
    EXPECT_FALSE(fs::exists(shards.back() / ("run-000" + std::to_string(k))));
  }
  const MergeOutcome merged = merge_sweeps(shards, dir / "merged", LockWait::fail);
  EXPECT_EQ(merged.ok, 9u);
  EXPECT_EQ(merged.other, 0u);
  expect_same_rows(dir / "whole/results.csv", dir / "merged/results.csv", 9);
  // The merge reads each shard's rows in step with the points and holds none of them; it takes
  // a row as its runs were checked when it ran, so it checks what ties the row to its point. A
  // row whose values are not its point's (run-0001's row renamed run-0002) is refused, and point 1
  // is then missing; point 2 comes from the next shard that has it.
  const std::string text = slurp(shards[1] / "results.csv");
  std::string renamed = text;
  const std::size_t at = renamed.find("run-0001");
  ASSERT_NE(at, std::string::npos);
  renamed.replace(at, 8, "run-0002");
  write(shards[1], "results.csv", renamed);
  const MergeOutcome refused = merge_sweeps(shards, dir / "merged2", LockWait::fail);
  EXPECT_EQ(refused.other, 1u);
  EXPECT_EQ(refused.ok, 8u);
  EXPECT_EQ(refused.refused_count, 1u);
  ASSERT_EQ(refused.refused.size(), 1u);
  EXPECT_NE(refused.refused[0].find("run-0002: its swept values are not its point's"), std::string::npos) << refused.refused[0];
  // Every row's config_hash is checked against its point's, rebuilt streaming: an edited hash
  // (an "ok" row claimed for a point whose run was never made) is not merged.
  std::string edited = text;
  const std::size_t row = edited.find("\nrun-0001,");
  ASSERT_NE(row, std::string::npos);
  const std::size_t hash_at = edited.rfind(',', edited.find('\n', row + 1)) + 1;
  edited.replace(hash_at, 16, "0123456789abcdef");
  write(shards[1], "results.csv", edited);
  const MergeOutcome forged = merge_sweeps(shards, dir / "merged2", LockWait::fail);
  EXPECT_EQ(forged.ok, 8u);
  EXPECT_EQ(forged.other, 1u);
  ASSERT_EQ(forged.refused.size(), 1u);
  EXPECT_NE(forged.refused[0].find("run-0001: its config_hash 0123456789abcdef is not its point's"), std::string::npos)
      << forged.refused[0];
  // A shard whose header lost a column is named, with its header and the column it lacks.
  std::string header_lost = text;
  const std::size_t column = header_lost.find(",rms_m");
  ASSERT_NE(column, std::string::npos);
  header_lost.erase(column, 6);
  write(shards[1], "results.csv", header_lost);
  const MergeOutcome headless = merge_sweeps(shards, dir / "merged2", LockWait::fail);
  EXPECT_EQ(headless.other, 3u);
  ASSERT_GE(headless.refused.size(), 1u);
  EXPECT_NE(headless.refused[0].find("shard-1/results.csv: its header lacks the column rms_m (header: run,status,"), std::string::npos)
      << headless.refused[0];
  write(shards[1], "results.csv", text);
  // Shards that ran with other input files, or another delta-sim, are refused whole.
  const std::string manifest = slurp(shards[2] / "sweep-manifest.json");
  Json other = Json::parse(manifest);
  ASSERT_TRUE(other.contains("inputs"));
  other["inputs"] = Json::array({{{"file", "/data/trajectory.csv"}, {"bytes", 120}, {"crc32", "0badf00d"}}});
  write(shards[2], "sweep-manifest.json", other.dump(2));
  EXPECT_NE(merge_refusal(shards, dir / "merged3").find("the shards ran with different inputs"), std::string::npos);
  other = Json::parse(manifest);
  other["version"] = "0.0.1";
  write(shards[2], "sweep-manifest.json", other.dump(2));
  EXPECT_NE(merge_refusal(shards, dir / "merged3").find("are merged only when one program ran them all"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "merged3" / "results.csv"));
}

// A swept null ("not given": the base's default) is an empty cell in its row; the merge reads it
// back as that point's value.
TEST(SweepResultsOnly, ANullValueIsMergedAsItsRowWroteIt) {
  const fs::path dir = scratch("sweep_results_only_null");
  const fs::path file = write_sweep(dir, "null.json", {{"base", {{"duration", 0.5}}}, {"keep_runs", false},
                                                       {"parameters", {{"controller.kd", {nullptr, 40}}}}});
  std::vector<fs::path> shards;
  for (long k = 0; k < 2; ++k) {
    shards.push_back(dir / ("shard-" + std::to_string(k)));
    sweep_into(file, shards.back(), 1, Shard{k, 2});
  }
  const MergeOutcome merged = merge_sweeps(shards, dir / "merged", LockWait::fail);
  EXPECT_EQ(merged.ok, 2u);
  EXPECT_EQ(merged.refused_count, 0u) << (merged.refused.empty() ? "" : merged.refused[0]);
  EXPECT_EQ(read_results(dir / "merged/results.csv")[0].at("controller.kd"), "");
}

TEST(SweepResultsOnly, AKilledSweepResumesWhereItStopped) {
  const fs::path dir = scratch("sweep_results_only_sigint");
  // Runs of about a quarter of a second: results.csv, where their rows appear, is written every 0.5 s.
  const Json sweep = {{"base", {{"duration", 300}}}, {"keep_runs", false},
                      {"parameters", {{"controller.kp", {1000, 1200, 1400, 1600, 1800, 2000, 2200, 2400}}}}};
  const fs::path file = write_sweep(dir, "long.json", sweep);
  const fs::path out = dir / "out";
  auto finished = [&] {
    std::size_t ok = 0;
    if (!fs::exists(out / "results.csv")) return ok;
    for (const auto& row : read_results(out / "results.csv")) ok += row.at("status") == "ok";
    return ok;
  };
  Spawned first({"sweep", file.string(), "--jobs", "1", "--out", out.string()}, dir, "first");
  ASSERT_TRUE(eventually([&] { return finished() >= 2; }));
  first.signal(SIGTERM);
  const Result stopped = first.wait();
  EXPECT_EQ(stopped.exit_code, 1) << stopped.err;
  const std::size_t done = finished();
  EXPECT_GE(done, 2u);
  EXPECT_LT(done, 8u);
  const Result resumed = run("sweep " + file.string() + " --out " + out.string(), dir);
  EXPECT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find(std::to_string(done) + " already complete"), std::string::npos) << resumed.out;
  EXPECT_EQ(finished(), 8u);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_FALSE(fs::exists(out / ("run-000" + std::to_string(i))));
}

// `sweep --point N --out DIR` writes point N's folder as the sweep wrote it: the same config and
// log byte for byte, the same summary but for the run's wall time.
TEST(Sweep, APointRunAloneWritesTheFolderTheSweepWrote) {
  const fs::path dir = scratch("sweep_point");
  Json grid = kGrid;
  grid["keep_logs"] = true;
  const fs::path file = write_sweep(dir, "grid.json", grid);
  ASSERT_EQ(sweep_into(file, dir / "out").ok, 9u);
  const Result alone = run("sweep " + file.string() + " --point run-0005 --out " + (dir / "alone").string(), dir);
  ASSERT_EQ(alone.exit_code, 0) << alone.err;
  EXPECT_NE(alone.out.find("run-0005 ok"), std::string::npos) << alone.out;
  EXPECT_EQ(slurp(dir / "alone/log.csv"), slurp(dir / "out/run-0005/log.csv"));
  EXPECT_EQ(slurp(dir / "alone/config.json"), slurp(dir / "out/run-0005/config.json"));
  Json a = Json::parse(slurp(dir / "alone/summary.json")), b = Json::parse(slurp(dir / "out/run-0005/summary.json"));
  a.erase("wall_time_s");
  b.erase("wall_time_s");
  EXPECT_EQ(a, b);
  const Result beyond = run("sweep " + file.string() + " --point 9 --out " + (dir / "x").string(), dir);
  EXPECT_EQ(beyond.exit_code, 2);
  EXPECT_NE(beyond.err.find("has 9 points, run-0000 to run-0008"), std::string::npos) << beyond.err;
  const Result no_out = run("sweep " + file.string() + " --point 1", dir);
  EXPECT_EQ(no_out.exit_code, 2);
  EXPECT_NE(no_out.err.find("--out DIR is required"), std::string::npos) << no_out.err;
  EXPECT_FALSE(fs::exists(dir / "x"));
}

TEST(Sweep, AFailingPointIsRecordedAndTheOthersComplete) {
  const fs::path dir = scratch("sweep_fail");
  // Released with no torque, the arms fall through a parallel singularity at about 0.41 s.
  const Json sweep = {{"base", {{"controller", {{"type", "none"}}}}}, {"parameters", {{"duration", {0.3, 1, 0.2}}}}};
  const SweepOutcome outcome = sweep_into(write_sweep(dir, "fail.json", sweep), dir / "out");
  EXPECT_EQ(outcome.ok, 2u);
  EXPECT_EQ(outcome.failed, 1u);
  const Table rows = read_results(dir / "out/results.csv");
  EXPECT_EQ(rows[0].at("status"), "ok");
  EXPECT_EQ(rows[1].at("status"), "failed");
  EXPECT_NE(rows[1].at("error").find("parallel singularity"), std::string::npos) << rows[1].at("error");
  EXPECT_EQ(rows[2].at("status"), "ok");
  EXPECT_EQ(rows[0].at("settled_max_m"), "");  // duration 1 s < settle time 2 s: undefined, not 0
  // A failed run is complete: a rerun does not repeat it.
  EXPECT_EQ(sweep_into(dir / "fail.json", dir / "out").skipped, 3u);
}

TEST(Sweep, ShardsMergedEqualTheUnshardedSweep) {
  const fs::path dir = scratch("sweep_shards");
  const fs::path file = write_sweep(dir, "grid.json", kGrid);
  sweep_into(file, dir / "whole");
  std::vector<fs::path> shards;
  for (long k = 0; k < 4; ++k) {
    shards.push_back(dir / ("shard-" + std::to_string(k)));
    const SweepOutcome part = sweep_into(file, shards.back(), 1, Shard{k, 4});
    EXPECT_EQ(part.points, k == 0 ? 3u : 2u);  // 0,4,8 | 1,5 | 2,6 | 3,7
  }
  const MergeOutcome merged = merge_sweeps(shards, dir / "merged", LockWait::fail);
  EXPECT_EQ(merged.points, 9u);
  EXPECT_EQ(merged.ok, 9u);
  EXPECT_EQ(merged.other, 0u);
  expect_same_rows(dir / "whole/results.csv", dir / "merged/results.csv", 9);
  // A missing shard shows as missing rows, not silently fewer rows.
  const MergeOutcome partial = merge_sweeps({shards[0], shards[1]}, dir / "partial", LockWait::fail);
  EXPECT_EQ(partial.other, 4u);
  EXPECT_EQ(read_results(dir / "partial/results.csv")[2].at("status"), "missing");
  // Folders of another sweep are refused.
  Json other = kGrid;
  other["parameters"]["controller.kp"] = {1};
  sweep_into(write_sweep(dir, "other.json", other), dir / "other");
  EXPECT_THROW(merge_sweeps({shards[0], dir / "other"}, dir / "bad", LockWait::fail), InputError);
}

// The lines of the InputProblems a sweep is refused with, one per line; empty if it ran.
std::string refusal(const fs::path& file, const fs::path& out) {
  try {
    sweep_into(file, out);
  } catch (const InputProblems& error) {
    std::string all;
    for (const std::string& line : error.problems()) all += line + "\n";
    return all;
  }
  return {};
}

// Points that share their trajectory, geometry and timing share its tick-by-tick check; a point
// whose trajectory differs is checked on its own: the out-of-reach ones are each reported.
TEST(Sweep, TheTrajectoryCheckIsSharedOnlyByPointsWithTheSameMotion) {
  const fs::path dir = scratch("sweep_shared_check");
  const Json sweep = {{"base", {{"duration", 0.5}}},
                      {"parameters", {{"trajectory.amplitude", {{0, 0.08, 0.08}, {0, 0.5, 0.5}}}, {"controller.kp", {1000, 1900}}}}};
  const std::string all = refusal(write_sweep(dir, "reach.json", sweep), dir / "out");
  ASSERT_FALSE(all.empty()) << "the points out of reach were not reported";
  {
    // The points in order: kp 1000 with each amplitude, then kp 1900; the same reason is one line.
    EXPECT_NE(all.find("run-0001 [controller.kp=1000, trajectory.amplitude=[0,0.5,0.5]]: trajectory: t = 0 s: inverse kinematics"),
              std::string::npos) << all;
    EXPECT_NE(all.find("(and the same at 1 more point)"), std::string::npos) << all;
    EXPECT_EQ(all.find("run-0000"), std::string::npos) << all;
    EXPECT_EQ(all.find("run-0002"), std::string::npos) << all;
    EXPECT_NE(all.find("2 of 4 points cannot run"), std::string::npos) << all;
  }
}

TEST(Sweep, EveryPointIsCheckedBeforeAnythingRuns) {
  const fs::path dir = scratch("sweep_check");
  Json bad = kGrid;
  bad["parameters"]["controller.kp"] = {1000, 1900, -5};
  {
    const std::string all = refusal(write_sweep(dir, "bad.json", bad), dir / "out");
    ASSERT_FALSE(all.empty()) << "a bad point was not reported";
    EXPECT_NE(all.find("bad.json run-0006 [controller.kp=-5, plant.masses.long_rod=0.01]: controller.kp = -5: must be >= 0"),
              std::string::npos) << all;
    EXPECT_NE(all.find("3 of 9 points cannot run; nothing was run"), std::string::npos) << all;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  bad["parameters"] = {{"controller.kpp", {1}}};
  EXPECT_THROW(sweep_into(write_sweep(dir, "bad.json", bad), dir / "out"), InputError);
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(Sweep, KeptLogsArePairedWithTheirSummaries) {
  const fs::path dir = scratch("sweep_logs");
  Json sweep = kGrid;
  sweep["keep_logs"] = true;
  sweep["parameters"].erase("plant.masses.long_rod");
  sweep_into(write_sweep(dir, "logs.json", sweep), dir / "out");
  for (int i = 0; i < 3; ++i) {
    const fs::path run = dir / "out" / run_name(static_cast<std::size_t>(i), 3);
    const Json summary = Json::parse(slurp(run / "summary.json"));
    EXPECT_EQ(summary["log"]["rows"], 301);
    EXPECT_EQ(summary["log"]["bytes"], fs::file_size(run / "log.csv"));
  }
  // A damaged log makes its run incomplete: the rerun repeats that one run.
  write(dir / "out/run-0001", "log.csv", "t\n0\n");
  EXPECT_EQ(sweep_into(dir / "logs.json", dir / "out").skipped, 2u);
}

// The CLI end to end: progress on stderr, SIGINT stops the workers (exit 1), the same command
// continues where it stopped.
TEST(Sweep, AnInterruptedSweepStopsCleanlyAndContinuesWhereItStopped) {
  const fs::path dir = scratch("sweep_sigint");
  const Json sweep = {{"base", {{"duration", 30}}}, {"parameters", {{"controller.kp", {1000, 1200, 1400, 1600, 1800, 2000, 2200, 2400}}}}};
  const fs::path file = write_sweep(dir, "long.json", sweep);
  const fs::path out = dir / "out";
  Spawned first({"sweep", file.string(), "--jobs", "1", "--out", out.string()}, dir, "first");
  ASSERT_TRUE(eventually([&] { return fs::exists(out / "run-0001/summary.json"); }));
  first.signal(SIGINT);
  const Result stopped = first.wait();
  EXPECT_EQ(stopped.exit_code, 1) << stopped.err;
  EXPECT_NE(stopped.err.find("interrupted by SIGINT"), std::string::npos) << stopped.err;
  const Table partial = read_results(out / "results.csv");
  ASSERT_EQ(partial.size(), 8u);
  std::size_t finished = 0;
  for (const auto& row : partial) finished += row.at("status") == "ok";
  EXPECT_GE(finished, 2u);
  EXPECT_LT(finished, 8u);
  EXPECT_EQ(partial.back().at("status"), "pending");
  const Result resumed = run("sweep " + file.string() + " --out " + out.string(), dir);
  EXPECT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find(std::to_string(finished) + " already complete"), std::string::npos) << resumed.out;
  EXPECT_NE(resumed.err.find("runs done"), std::string::npos) << resumed.err;  // progress, not a terminal
  for (const auto& row : read_results(out / "results.csv")) EXPECT_EQ(row.at("status"), "ok") << row.at("run");
}

TEST(Sweep, TheShippedSweepFilesReadAndTheSchemaDefaultsAreTheReaders) {
  const SweepDefinition kp = read_sweep(kSourceDir / "examples/kp-sweep.json");
  EXPECT_EQ(SweepPoints(kp).size(), 9u);
  EXPECT_EQ(SweepPoints(kp).bytes(), 0u);  // a grid's points are made from their index
  const SweepDefinition lhs = read_sweep(kSourceDir / "examples/lhs-sweep.json");
  const SweepPoints drawn(lhs);
  EXPECT_EQ(drawn.size(), 200u);
  EXPECT_EQ(drawn.bytes(), 200u * 2 * sizeof(double));
  // A seed keeps its points from version to version (a resumed or merged study depends on it):
  // point 137 as delta-sim 0.x drew it before points were made one at a time.
  EXPECT_EQ(drawn[137][0].get<double>(), 0.18695262778297334);
  EXPECT_EQ(drawn[137][1].get<double>(), 0.042105968061764386);
  const Json& properties = schema_document(SchemaId::sweep)["properties"];
  const SweepDefinition defaults = read_sweep(write(scratch("sweep_defaults"), "s.json",
                                                    R"({"base": {}, "parameters": {"controller.kp": [1]}})"));
  EXPECT_EQ(properties["mode"]["default"], "grid");
  EXPECT_EQ(defaults.mode, SweepMode::grid);
  EXPECT_EQ(properties["seed"]["default"], defaults.seed);
  EXPECT_EQ(properties["latin_hypercube"]["default"], defaults.latin_hypercube);
  EXPECT_EQ(properties["keep_logs"]["default"], defaults.keep_logs);
  EXPECT_EQ(properties["keep_runs"]["default"], defaults.keep_runs);
}

// `validate` takes a sweep file: every point checked as the sweep checks it, nothing run or written.
TEST(Sweep, ValidateChecksEveryPointOfASweepFile) {
  const fs::path dir = scratch("sweep_validate");
  const Result ok = run("validate " + (kSourceDir / "examples/kp-sweep.json").string(), dir);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("ok (a sweep of 9 points"), std::string::npos) << ok.out;
  const fs::path bad = write_sweep(dir, "bad.json", {{"parameters", {{"controller.kp", {1900, -5, 2500}}}}});
  const Result refused = run("validate " + bad.string(), dir);
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  EXPECT_NE(refused.err.find("run-0001 [controller.kp=-5]: controller.kp = -5"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("1 of 3 points cannot run"), std::string::npos) << refused.err;
  EXPECT_EQ(run("validate " + bad.string() + " --set duration=1", dir).exit_code, 2);
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {  // bad.json and run()'s stdout and stderr
    EXPECT_TRUE(entry.is_regular_file()) << entry.path();
  }
}

TEST(Sweep, BadUsageGetsExitTwo) {
  const fs::path dir = scratch("sweep_cli_bad");
  const fs::path file = write_sweep(dir, "grid.json", kGrid);
  Result r = run("sweep " + file.string() + " --shard 4/4", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--shard 4/4: expected K/N with N >= 1 and 0 <= K < N"), std::string::npos) << r.err;
  r = run("sweep --merge " + (dir / "nothing").string() + " --out " + (dir / "m").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("not the output folder of a delta-sim sweep"), std::string::npos) << r.err;
  r = run("sweep " + (dir / "nope.json").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nope.json: cannot open"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace delta
