// Outputs that stay whole: the log and summary as a pair under concurrency, signals, kills, full
// disks and planted symlinks; the staging folder's carry-over; null settled metrics.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>

#include <atomic>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/commands/config.hpp"
#include "delta/errors.hpp"
#include "delta/io/output_files.hpp"
#include "delta/commands/run.hpp"
#include "delta/version.hpp"

namespace delta {
namespace {

using namespace delta::test;
using Json = nlohmann::json;

long rows_of(const std::string& log) { return static_cast<long>(std::count(log.begin(), log.end(), '\n')) - 1; }

// The pair in `folder` belongs together: the summary's byte count and CRC-32 are the log's.
std::string pair_mismatch(const fs::path& folder) {
  return log_mismatch(folder, Json::parse(slurp(folder / "summary.json")));
}

std::vector<fs::path> staging_folders(const fs::path& parent) {
  std::vector<fs::path> found;
  for (const fs::directory_entry& entry : fs::directory_iterator(parent)) {
    if (entry.path().filename().string().find(".staging-") != std::string::npos) found.push_back(entry.path());
  }
  return found;
}

TEST(Outputs, TheSummaryRecordsItsLogsRowsBytesAndCrc) {
  const fs::path dir = scratch("pair");
  const Result r = run("run " + kPaper + " -q --set duration=0.5 --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json summary = Json::parse(slurp(dir / "out/summary.json"));
  EXPECT_EQ(summary["log"]["rows"], 501);
  EXPECT_EQ(summary["log"]["rows"], rows_of(slurp(dir / "out/log.csv")));
  EXPECT_EQ(summary["log"]["bytes"], fs::file_size(dir / "out/log.csv"));
  EXPECT_EQ(pair_mismatch(dir / "out"), "");
  EXPECT_EQ(summary["config_hash"].get<std::string>().size(), 16u);
  // The check can fail: one byte changed in the log.
  std::string log = slurp(dir / "out/log.csv");
  log[log.size() / 2] = log[log.size() / 2] == '1' ? '2' : '1';
  write(dir / "out", "log.csv", log);
  EXPECT_NE(pair_mismatch(dir / "out").find("CRC-32"), std::string::npos);
}

// The hash is FNV-1a of the version, a newline, the resolved config's compact JSON and each input
// file's name, size and CRC-32: computed here from those texts, by hand, and compared.
TEST(Outputs, TheConfigHashIsTheHashOfTheResolvedConfigsText) {
  const fs::path dir = scratch("config_hash");
  write(dir, "path.csv", "t,x,y,z\n0,0.2,0,0\n1,0.2,0.01,0\n5,0.2,0.01,0\n");
  Json config = Json::parse(slurp(kPaper));
  config["trajectory"] = {{"type", "csv"}, {"file", (dir / "path.csv").string()}};
  write(dir, "config.json", config.dump());
  const LoadedConfig loaded = load_config(dir / "config.json");
  ASSERT_EQ(loaded.input_files.size(), 1u);
  const FileDigest digest = digest_file(loaded.input_files[0]);
  const std::string text = std::string(kVersion) + "\n" + loaded.resolved.dump() + "\n" + loaded.input_files[0].string() +
                           " " + std::to_string(digest.bytes) + " " + crc32_text(digest.crc32);
  std::uint64_t fnv = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) fnv = (fnv ^ c) * 0x100000001b3ULL;
  char expected[17];
  std::snprintf(expected, sizeof expected, "%016llx", static_cast<unsigned long long>(fnv));
  EXPECT_EQ(config_hash(loaded), expected);
}

TEST(Outputs, AnEmptySettledWindowIsNullNotZero) {
  const fs::path dir = scratch("settled");
  const Result r = run("run " + kPaper + " --set duration=1 --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("after t = 2 s: none"), std::string::npos) << r.out;
  const Json summary = Json::parse(slurp(dir / "out/summary.json"));
  EXPECT_TRUE(summary["tracking_error_m"]["settled_max"].is_null());
  EXPECT_TRUE(summary["tracking_error_m"]["settled_rms"].is_null());
  EXPECT_TRUE(summary["settled_max_abs_torque_Nm"].is_null());
  EXPECT_EQ(summary["tracking_error_m"]["settled_samples"], 0);
  EXPECT_GT(summary["tracking_error_m"]["max"].get<double>(), 0.0);
}

TEST(Outputs, FilesBesideTheLogAreCarriedOverAndPlantedSymlinksAreNotFollowed) {
  const fs::path dir = scratch("carry");
  const fs::path out = dir / "out";
  ASSERT_EQ(run("run " + kPaper + " -q --set duration=0.2 --out " + out.string(), dir).exit_code, 0);
  write(out, "notes.txt", "mine");
  fs::create_directories(out / "plots");
  write(out / "plots", "x.png", "png");
  const fs::path target = dir / "target.txt";
  write(dir, "target.txt", "untouched");
  fs::create_symlink(target, out / "log.csv.tmp");
  fs::create_symlink(target, out / "summary.json.tmp");
  const Result r = run("run " + kPaper + " -q --set duration=0.3 --out " + out.string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(target), "untouched");
  EXPECT_EQ(slurp(out / "notes.txt"), "mine");
  EXPECT_EQ(slurp(out / "plots/x.png"), "png");
  EXPECT_EQ(rows_of(slurp(out / "log.csv")), 301);
  EXPECT_EQ(pair_mismatch(out), "");
  EXPECT_TRUE(staging_folders(dir).empty());
  EXPECT_FALSE(fs::exists(out / ".delta-sim.lock"));
  // A planted log.csv symlink is replaced, not written through.
  fs::remove(out / "log.csv");
  fs::create_symlink(target, out / "log.csv");
  ASSERT_EQ(run("run " + kPaper + " -q --set duration=0.1 --out " + out.string(), dir).exit_code, 0);
  EXPECT_EQ(slurp(target), "untouched");
  EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(out / "log.csv")));
}

TEST(Outputs, DevicesAreNeverReplaced) {
  const fs::path dir = scratch("devnull");
  Result r = run("run " + kPaper + " -q --set duration=0.1 --out /dev/null", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/dev/null: exists and is not a folder"), std::string::npos) << r.err;
  // identify --out /dev/null writes to the device as it is (the report is discarded).
  const std::string golden = (kSourceDir / "tests/data/identify/lumped-0.60.csv").string();
  r = run("identify " + golden + " -q --default-mechanism --out /dev/null", dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  struct stat st {};
  ASSERT_EQ(stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  r = run("identify " + golden + " -q --default-mechanism --out " + dir.string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is a folder"), std::string::npos) << r.err;
  r = run("run " + kPaper + " -q --set duration=0.1 --out .", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is the working folder"), std::string::npos) << r.err;
}

TEST(Outputs, ASecondWriterFailsAtOnceNamingTheHolderOrWaits) {
  const fs::path dir = scratch("busy");
  const fs::path out = dir / "out";
  // The holder: a run far longer than the test (1000 s of simulated time), stopped by SIGINT below.
  Spawned holder({"run", kPaper, "-q", "--set", "duration=1000", "--set", "output.decimation=100", "--out", out.string()},
                 dir, "holder");
  ASSERT_TRUE(eventually([&] { return fs::exists(out / ".delta-sim.lock"); }));
  const Result second = run("run " + kPaper + " -q --set duration=0.1 --out " + out.string(), dir);
  EXPECT_EQ(second.exit_code, 2);
  EXPECT_NE(second.err.find(fs::canonical(out).string() + ": in use by pid " + std::to_string(holder.pid())),
            std::string::npos) << second.err;
  EXPECT_EQ(std::count(second.err.begin(), second.err.end(), '\n'), 1) << second.err;
  Spawned waiter({"run", kPaper, "-q", "--wait", "--set", "duration=0.2", "--out", out.string()}, dir, "waiter");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the waiter is blocked on the lock
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  holder.signal(SIGINT);
  EXPECT_EQ(holder.wait().exit_code, 130);
  const Result waited = waiter.wait();
  EXPECT_EQ(waited.exit_code, 0) << waited.err;
  EXPECT_EQ(rows_of(slurp(out / "log.csv")), 201);  // the waiter ran last
  EXPECT_EQ(pair_mismatch(out), "");
}

// Writers in a loop, each waiting for the folder, and a reader that reads the pair through an open
// folder handle (as a careful reader would): every pair read is whole.
TEST(Outputs, ConcurrentWritersNeverLeaveAMixedPair) {
  const fs::path dir = scratch("concurrent");
  const fs::path out = dir / "out";
  ASSERT_EQ(run("run " + kPaper + " -q --set duration=0.05 --out " + out.string(), dir).exit_code, 0);
  std::atomic<bool> writing{true};
  std::atomic<int> pairs_read{0}, mixed{0};
  std::string first_mix;
  std::thread reader([&] {
    while (writing) {
      const int folder = open(out.c_str(), O_RDONLY | O_DIRECTORY);
      if (folder < 0) continue;
      auto read_at = [&](const char* name, std::string& text) {
        const int file = openat(folder, name, O_RDONLY);
        if (file < 0) return false;
        text.clear();
        char buffer[65536];
        for (ssize_t got; (got = read(file, buffer, sizeof buffer)) > 0;) text.append(buffer, static_cast<std::size_t>(got));
        close(file);
        return true;
      };
      std::string summary, log;
      if (read_at("summary.json", summary) && read_at("log.csv", log)) {
        ++pairs_read;
        const Json s = Json::parse(summary, nullptr, false);
        if (s.is_discarded() || s["log"]["bytes"] != log.size() || s["log"]["rows"] != rows_of(log)) {
          if (mixed++ == 0) first_mix = summary.substr(0, 200);
        }
      }
      close(folder);
    }
  });
  constexpr int kRounds = 12;
  std::vector<std::unique_ptr<Spawned>> writers;
  for (int round = 0; round < kRounds; ++round) {
    for (int w = 0; w < 3; ++w) {
      const std::string duration = "duration=" + std::to_string(0.05 + 0.01 * (3 * round + w));
      writers.push_back(std::make_unique<Spawned>(
          std::vector<std::string>{"run", kPaper, "-q", "--wait", "--set", duration, "--out", out.string()}, dir,
          "writer" + std::to_string(w)));
    }
    for (auto& writer : writers) EXPECT_EQ(writer->wait().exit_code, 0);
    writers.clear();
  }
  writing = false;
  reader.join();
  EXPECT_EQ(mixed.load(), 0) << first_mix;
  EXPECT_GT(pairs_read.load(), 0);
  EXPECT_EQ(pair_mismatch(out), "");
  EXPECT_TRUE(staging_folders(dir).empty());
}

TEST(Outputs, SigintAndSigtermStopAtATickKeepTheLogAndSayInterrupted) {
  const fs::path dir = scratch("sigint");
  for (const auto& [signal, code] : {std::pair{SIGINT, 130}, std::pair{SIGTERM, 143}}) {
    const fs::path out = dir / ("out" + std::to_string(signal));
    Spawned runner({"run", kPaper, "--set", "duration=1000", "--set", "output.decimation=10", "--out", out.string()},
                   dir, "runner");
    ASSERT_TRUE(eventually([&] { return staging_folders(dir).size() == 1; }));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    runner.signal(signal);
    const Result r = runner.wait();
    EXPECT_EQ(r.exit_code, code) << r.err;
    EXPECT_NE(r.err.find("interrupted by SIG"), std::string::npos) << r.err;
    const Json summary = Json::parse(slurp(out / "summary.json"));
    EXPECT_EQ(summary["status"], "interrupted");
    EXPECT_NE(summary["error"].get<std::string>().find(signal == SIGINT ? "SIGINT" : "SIGTERM"), std::string::npos);
    const long rows = rows_of(slurp(out / "log.csv"));
    EXPECT_GT(rows, 1);
    EXPECT_LT(rows, 100001);
    EXPECT_EQ(summary["steps"].get<long>() / 10 + 1, rows);  // every 10th tick integrated was logged
    EXPECT_EQ(pair_mismatch(out), "");
    EXPECT_TRUE(staging_folders(dir).empty());
  }
}

TEST(Outputs, AKillLeavesThePreviousPairAndAStagingFolderTheNextRunRemoves) {
  const fs::path dir = scratch("kill");
  const fs::path out = dir / "out";
  ASSERT_EQ(run("run " + kPaper + " -q --set duration=0.1 --out " + out.string(), dir).exit_code, 0);
  write(out, "notes.txt", "mine");
  Spawned runner({"run", kPaper, "-q", "--set", "duration=1000", "--set", "output.decimation=100", "--out", out.string()},
                 dir, "runner");
  ASSERT_TRUE(eventually([&] { return staging_folders(dir).size() == 1; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  runner.signal(SIGKILL);
  EXPECT_EQ(runner.wait().exit_code, 128 + SIGKILL);
  EXPECT_EQ(rows_of(slurp(out / "log.csv")), 101);  // the previous pair, whole
  EXPECT_EQ(pair_mismatch(out), "");
  EXPECT_EQ(staging_folders(dir).size(), 1u);
  ASSERT_EQ(run("run " + kPaper + " -q --set duration=0.2 --out " + out.string(), dir).exit_code, 0);
  EXPECT_TRUE(staging_folders(dir).empty());
  EXPECT_EQ(rows_of(slurp(out / "log.csv")), 201);
  EXPECT_EQ(slurp(out / "notes.txt"), "mine");
}

// A stale staging folder holding the old files after a swap (a kill right after it): subfolders
// the target lacks are moved back before it is removed.
TEST(Outputs, StaleStagingFoldersGiveBackSubfoldersBeforeRemoval) {
  const fs::path dir = scratch("stale");
  fs::create_directories(dir / "out");
  fs::create_directories(dir / ".out.staging-abc123/plots");
  write(dir / ".out.staging-abc123/plots", "a.png", "png");
  write(dir / ".out.staging-abc123", "log.csv", "old");
  {
    StagedFolder staged(dir / "out", LockWait::fail, {"log.csv", "summary.json"});
    write(staged.staging(), "summary.json", "{}");
    staged.commit();
  }
  EXPECT_EQ(slurp(dir / "out/plots/a.png"), "png");
  EXPECT_FALSE(fs::exists(dir / "out/log.csv"));  // owned names come from the new set only
  EXPECT_EQ(slurp(dir / "out/summary.json"), "{}");
  EXPECT_TRUE(staging_folders(dir).empty());
}

TEST(Outputs, WithoutCommitTheTargetIsUnchanged) {
  const fs::path dir = scratch("nocommit");
  fs::create_directories(dir / "out");
  write(dir / "out", "log.csv", "old");
  {
    StagedFolder staged(dir / "out", LockWait::fail, {"log.csv"});
    write(staged.staging(), "log.csv", "new");
  }
  EXPECT_EQ(slurp(dir / "out/log.csv"), "old");
  EXPECT_TRUE(staging_folders(dir).empty());
  EXPECT_FALSE(fs::exists(dir / "out/.delta-sim.lock"));
  // A lock on a folder it made, with nothing committed, leaves no folder behind.
  { FolderLock lock(dir / "fresh", LockWait::fail); }
  EXPECT_FALSE(fs::exists(dir / "fresh"));
}

TEST(Outputs, AFullStandardOutputIsAnError) {
  const fs::path dir = scratch("stdout_full");
  const std::string command = kExe + " export-mjcf " + kPaper + " >/dev/full 2>" + (dir / "stderr").string();
  const int status = std::system(command.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 3);
  EXPECT_NE(slurp(dir / "stderr").find("standard output: cannot write: No space left on device"), std::string::npos)
      << slurp(dir / "stderr");
}

// An output that is one of the command's inputs is refused (exit 2), the input left as it was.
TEST(Outputs, AnOutputThatIsAnInputIsRefused) {
  const fs::path dir = scratch("output_is_input");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  fs::copy_file(kPaper, out / "summary.json");  // a config named summary.json inside its own --out
  const std::string config = slurp(out / "summary.json");
  Result r = run("run " + (out / "summary.json").string() + " -q --set duration=0.1 --out " + out.string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("summary.json: is also an input of this command (the config"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(out / "summary.json"), config);
  EXPECT_FALSE(fs::exists(out / "log.csv"));
  // Replaying a run's own log into its own folder.
  ASSERT_EQ(run("run " + kPaper + " -q --set duration=0.2 --out " + (dir / "first").string(), dir).exit_code, 0);
  const std::string log = slurp(dir / "first/log.csv");
  r = run("run " + kPaper + " -q --set duration=0.1 --set controller.type=open_loop --set controller.torque_file=" +
              (dir / "first/log.csv").string() + " --out " + (dir / "first").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("(a file the config reads"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "first/log.csv"), log);
  // identify LOG --out LOG, and through another name (a hard link).
  fs::create_hard_link(dir / "first/log.csv", dir / "alias.csv");
  for (const fs::path& target : {dir / "first/log.csv", dir / "alias.csv"}) {
    r = run("identify " + (dir / "first/log.csv").string() + " -q --out " + target.string(), dir);
    EXPECT_EQ(r.exit_code, 2) << target;
    EXPECT_NE(r.err.find("is also an input of this command (the log"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(dir / "first/log.csv"), log);
  }
}

// A full disk (a 256 KiB tmpfs in a private mount namespace): exit 3 with the system's reason,
// the previous pair intact, no temporary left.
TEST(Outputs, AFullDiskIsAnIoErrorThatKeepsThePreviousPair) {
  if (geteuid() != 0 || std::system("unshare -m true 2>/dev/null") != 0) {
    GTEST_SKIP() << "needs root and unshare -m (CI has both)";
  }
  const fs::path dir = scratch("full");
  const fs::path mount = dir / "mnt";
  fs::create_directories(mount);
  const std::string exe = kExe + " run " + kPaper + " -q --out " + (mount / "out").string();
  // The run's estimate of its log would refuse to start (see the next test): switched off here.
  const std::string script = "mount -t tmpfs -o size=256k tmpfs " + mount.string() + " && " + exe +
                             " --set duration=0.2 && " + exe + " --set duration=5 --set output.check_free_space=false; "
                             "echo \"exit $?\"; wc -l < " + (mount / "out/log.csv").string() + "; ls -a " + mount.string();
  const std::string command = "unshare -m sh -c '" + script + "' >" + (dir / "stdout").string() + " 2>" +
                              (dir / "stderr").string();
  ASSERT_EQ(std::system(command.c_str()), 0);
  const std::string out = slurp(dir / "stdout"), err = slurp(dir / "stderr");
  EXPECT_NE(out.find("exit 3"), std::string::npos) << out << err;
  EXPECT_NE(err.find("No space left on device"), std::string::npos) << err;
  EXPECT_NE(err.find("the previous outputs are unchanged"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(out.find("202\n"), std::string::npos) << out;     // the previous log: header + 201 rows
  EXPECT_EQ(out.find(".staging-"), std::string::npos) << out;  // no temporary left
}

// A log that cannot fit is refused before anything is written: exit 2, its estimated size and
// the free space named, the previous pair intact.
TEST(Outputs, ALogLargerThanTheFreeSpaceIsRefusedBeforeItStarts) {
  const fs::path dir = scratch("no_room");
  ASSERT_EQ(run("run " + kPaper + " -q --set duration=0.2 --out " + (dir / "out").string(), dir).exit_code, 0);
  const std::string log = slurp(dir / "out/log.csv");
  // 10^6 s at 1 kHz: 10^9 rows, about 410 GB: more than the free space of any machine the tests run on?
  struct statvfs space {};
  ASSERT_EQ(statvfs(dir.c_str(), &space), 0);
  if (static_cast<double>(space.f_bavail) * static_cast<double>(space.f_frsize) > 4e11) GTEST_SKIP() << "more than 400 GB free";
  const Result r = run("run " + kPaper + " -q --set duration=1e6 --out " + (dir / "out").string(), dir);
  EXPECT_EQ(r.exit_code, 3);  // the outputs cannot be written
  EXPECT_NE(r.err.find("duration = 1e+06 s: the log would be about 410 GB (1e+09 rows of ~410 bytes), more than the "),
            std::string::npos) << r.err;
  EXPECT_NE(r.err.find("; shorten the run, raise output.decimation, write output.format \"csv.gz\" or fewer output.precision digits, or free space"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "out/log.csv"), log);
  // The duration itself is checked first: 10^12 ticks is not a run.
  const Result absurd = run("run " + kPaper + " -q --set duration=1e18 --out " + (dir / "out").string(), dir);
  EXPECT_EQ(absurd.exit_code, 2);
  EXPECT_NE(absurd.err.find("duration = 1e+18 s is 1e+21 control periods of 0.001 s, more than the 1e+09 a run may have"),
            std::string::npos) << absurd.err;
}

}  // namespace
}  // namespace delta
