// identify --recording: a log in a lab's own columns and units (motor-side encoder counts behind a
// reduction, motor currents, ms stamps, a joint's sign flipped, zeroed at a homing pose) gives the
// same fit as the same log in delta-sim's columns; stamps that jitter and dropped rows are read
// as a clock's ticks and gaps (docs/identification.md, "Identifying your own device").
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <fstream>
#include <numbers>
#include <random>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/identify/recording.hpp"
#include "delta/plot/plot.hpp"

namespace delta {
namespace {

using Json = nlohmann::json;
namespace fs = std::filesystem;

TEST(Recording, CountsAndCurrentsBehindAReductionIdentifyAsTheNativeLogDoes) {
  const fs::path dir = test::scratch("recording");
  const double kCountsPerRev = 16384, kRatio = 20, kTorqueConstant = 0.0302;
  const double sign[3] = {1, -1, 1}, zero_counts[3] = {1000, -2000, 500}, zero_theta = 0.3;
  std::ifstream in(test::kSourceDir / "tests/data/identify/rigid.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream s(line); std::getline(s, line, ',');) header.push_back(line);
  const auto column = [&](const std::string& name) { return std::find(header.begin(), header.end(), name) - header.begin(); };
  std::ofstream out(dir / "rec.csv");
  out << "time_ms,enc_a,enc_b,enc_c,cur_a,cur_b,cur_c\n";
  char text[256];
  while (std::getline(in, line)) {
    std::vector<double> v;
    for (std::stringstream s(line); std::getline(s, line, ',');) v.push_back(std::stod(line));
    double counts[3], current[3];
    for (int i = 0; i < 3; ++i) {
      const double theta = v[static_cast<std::size_t>(column("theta" + std::to_string(i + 1)))];
      counts[i] = std::round(zero_counts[i] + sign[i] * (theta - zero_theta) * kCountsPerRev * kRatio / (2 * std::numbers::pi));
      current[i] = sign[i] * v[static_cast<std::size_t>(column("tau" + std::to_string(i + 1)))] / (kRatio * kTorqueConstant);
    }
    std::snprintf(text, sizeof text, "%.6f,%.0f,%.0f,%.0f,%.9f,%.9f,%.9f\n", 1e3 * v[static_cast<std::size_t>(column("t"))], counts[0],
                  counts[1], counts[2], current[0], current[1], current[2]);
    out << text;
  }
  out.close();
  const Json map = {{"time", {{"column", "time_ms"}, {"unit", "ms"}}},
                    {"theta", {{"columns", {"enc_a", "enc_b", "enc_c"}}, {"unit", "counts"}, {"counts_per_rev", kCountsPerRev},
                               {"ratio", kRatio}, {"sign", {1, -1, 1}}, {"zero_counts", {1000, -2000, 500}},
                               {"zero_theta_deg", zero_theta * 180 / std::numbers::pi}}},
                    {"torque", {{"columns", {"cur_a", "cur_b", "cur_c"}}, {"unit", "A"}, {"torque_constant", kTorqueConstant},
                                {"ratio", kRatio}, {"sign", {1, -1, 1}}}}};
  test::write(dir, "map.json", map.dump(1));
  const std::string config = (test::kSourceDir / "data/identify-rigid.json").string();
  test::Result r = test::run("identify " + (dir / "rec.csv").string() + " --recording " + (dir / "map.json").string() + " --config " +
                                 config + " -q --out " + (dir / "rec.json").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run("identify " + (test::kSourceDir / "tests/data/identify/rigid.csv").string() + " --estimate-derivatives --config " +
                    config + " -q --out " + (dir / "native.json").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json rec = Json::parse(test::slurp(dir / "rec.json"))["rod_split"];
  const Json native = Json::parse(test::slurp(dir / "native.json"))["rod_split"];
  for (const char* split : {"joint", "inertial", "gravity"}) {
    const double a = rec[split]["value"], b = native[split]["value"];
    const double half_width = native[split]["ci95"][1].get<double>() - b;
    EXPECT_LT(std::abs(a - b), half_width) << split << ": " << a << " vs " << b;  // within one interval
  }
  EXPECT_EQ(rec["verdict"], native["verdict"]);
  // A map that names a column the recording lacks: the usual file:line message.
  test::write(dir, "bad.json", Json{{"time", {{"rate_hz", 1000}}}, {"theta", {{"columns", {"a", "b", "c"}}}},
                                    {"torque", {{"columns", {"x", "y", "z"}}}}}.dump());
  r = test::run("identify " + (dir / "rec.csv").string() + " --recording " + (dir / "bad.json").string() + " --config " + config, dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("rec.csv:1: missing column(s) a, b, c, x, y, z"), std::string::npos) << r.err;
  // A current without a torque constant is refused, naming the key.
  test::write(dir, "no-kt.json", Json{{"time", {{"rate_hz", 1000}}}, {"theta", {{"columns", {"enc_a", "enc_b", "enc_c"}}}},
                                      {"torque", {{"columns", {"cur_a", "cur_b", "cur_c"}}, {"unit", "A"}}}}.dump());
  r = test::run("identify " + (dir / "rec.csv").string() + " --recording " + (dir / "no-kt.json").string() + " --config " + config, dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no-kt.json: torque.torque_constant: missing"), std::string::npos) << r.err;
}

// A lab's recording made from a delta-sim log (docs/identification.md, "Identifying your own
// device"): motor-side counts (16384 per revolution behind 20:1, zeroed at the first row's pose
// plus an offset), motor currents (K_t 0.0302 N*m/A, 20:1, 2 mA noise), joint 2's sign flipped,
// stamps in ms with uniform jitter of +-20 us, and some rows dropped. With `sampled_at_stamps`
// the angles are those at the jittered instants (cubic interpolation of the log), as when the
// logger samples late, not only stamps late.
struct DeviceRecording {
  double counts_per_rev = 16384, ratio = 20, torque_constant = 0.0302, current_noise_A = 0.002, jitter_s = 20e-6;
  std::array<double, 3> sign{1, -1, 1}, zero_counts{1200, -3400, 560};
  std::set<long> dropped{1000, 2000, 3000};
  bool sampled_at_stamps = false;
  unsigned seed = 27;
  std::array<double, 3> zero_theta{};  // [rad], the pose at zero_counts: set from the first row

  Json map() const {
    const auto degrees = [](double rad) { return rad * 180 / std::numbers::pi; };
    return {{"description", "a recording of a simulated device: counts behind 20:1, motor currents, ms stamps with jitter"},
            {"time", {{"column", "time_ms"}, {"unit", "ms"}}},
            {"theta", {{"columns", {"enc_a", "enc_b", "enc_c"}}, {"unit", "counts"}, {"counts_per_rev", counts_per_rev},
                       {"ratio", ratio}, {"sign", sign}, {"zero_counts", zero_counts},
                       {"zero_theta_deg", {degrees(zero_theta[0]), degrees(zero_theta[1]), degrees(zero_theta[2])}}}},
            {"torque", {{"columns", {"cur_a", "cur_b", "cur_c"}}, {"unit", "A"}, {"torque_constant", torque_constant},
                        {"ratio", ratio}, {"sign", sign}}}};
  }

  // Reads the log (t, theta1..3, tau1..3 by name) and writes the recording; returns the rows written.
  long write(const fs::path& log, const fs::path& recording) {
    std::vector<std::array<double, 7>> rows;
    for (const std::vector<double>& v : test::csv_columns(log, {"t", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3"})) {
      std::array<double, 7> row{};
      std::copy(v.begin(), v.end(), row.begin());
      rows.push_back(row);
    }
    for (int i = 0; i < 3; ++i) zero_theta[static_cast<std::size_t>(i)] = rows.front()[static_cast<std::size_t>(1 + i)];
    std::mt19937 random(seed);
    std::uniform_real_distribution<double> jitter(-jitter_s, jitter_s);
    std::normal_distribution<double> noise(0, current_noise_A);
    std::ofstream out(recording);
    out << "time_ms,enc_a,enc_b,enc_c,cur_a,cur_b,cur_c\n";
    char text[256];
    long written = 0;
    const double dt = rows[1][0] - rows[0][0];
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const double delta = k == 0 ? 0 : jitter(random);
      double current[3], counts[3];
      for (std::size_t i = 0; i < 3; ++i) current[i] = sign[i] * rows[k][4 + i] / (ratio * torque_constant) + noise(random);
      for (std::size_t i = 0; i < 3; ++i) {
        double theta = rows[k][1 + i];
        if (sampled_at_stamps && k >= 1 && k + 2 < rows.size()) {  // Catmull-Rom between rows k and k + 1 (or k - 1)
          const double u = delta / dt;
          const std::size_t b = u >= 0 ? k : k - 1;
          const double x = u >= 0 ? u : 1 + u;
          const double p0 = rows[b - (b > 0 ? 1 : 0)][1 + i], p1 = rows[b][1 + i], p2 = rows[b + 1][1 + i], p3 = rows[b + 2][1 + i];
          theta = p1 + 0.5 * x * (p2 - p0 + x * (2 * p0 - 5 * p1 + 4 * p2 - p3 + x * (3 * (p1 - p2) + p3 - p0)));
        }
        counts[i] = std::round(zero_counts[i] + sign[i] * (theta - zero_theta[i]) * counts_per_rev * ratio / (2 * std::numbers::pi));
      }
      if (dropped.count(static_cast<long>(k))) continue;
      std::snprintf(text, sizeof text, "%.3f,%.0f,%.0f,%.0f,%.6f,%.6f,%.6f\n", 1e3 * (rows[k][0] + delta), counts[0], counts[1],
                    counts[2], current[0], current[1], current[2]);
      out << text;
      ++written;
    }
    return written;
  }
};

// The simulated device of the proof (data/identify-lumped-0.60.json: lumped plant, rod split
// 0.6) logged at 1 kHz without torque noise (the recording's current noise is the noise).
fs::path simulated_device_log(const fs::path& dir) {
  const test::Result r = test::run("run " + (test::kSourceDir / "data/identify-lumped-0.60.json").string() +
                                       " --set output.decimation=1 --set sensors.tau_noise_std=0 -q --out " + (dir / "run").string(),
                                   dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return dir / "run";
}

Json identify_report(const fs::path& dir, const std::string& arguments, const std::string& name) {
  const test::Result r = test::run("identify " + arguments + " -q --out " + (dir / name).string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return r.exit_code == 0 ? Json::parse(test::slurp(dir / name)) : Json::object();
}

// Every split's 95 % interval covers the simulated 0.6, and the recording's split is the native
// log's within one interval (the wider of the two: the recording's, which has the current noise
// and the quantisation the native log lacks).
void expect_recovered(const Json& recording, const Json& native, const std::string& what) {
  for (const char* split : {"joint", "inertial", "gravity"}) {
    const Json& r = recording["rod_split"][split];
    const Json& n = native["rod_split"][split];
    ASSERT_TRUE(r.contains("value") && n.contains("value")) << what << " " << split << ": " << r;
    EXPECT_LE(r["ci95"][0].get<double>(), 0.6) << what << " " << split << " = " << r["value"];
    EXPECT_GE(r["ci95"][1].get<double>(), 0.6) << what << " " << split << " = " << r["value"];
    const double half_width = std::max(r["ci95"][1].get<double>() - r["value"].get<double>(),
                                       n["ci95"][1].get<double>() - n["value"].get<double>());
    EXPECT_LT(std::abs(r["value"].get<double>() - n["value"].get<double>()), half_width)
        << what << " " << split << ": " << r["value"] << " vs native " << n["value"];
  }
  EXPECT_TRUE(recording["rod_split"]["doubts"].empty()) << recording["rod_split"]["doubts"];
}

TEST(Recording, ASimulatedDeviceRecordedInCountsAndCurrentsWithJitterAndDropsGivesItsSplit) {
  const fs::path dir = test::scratch("recording-proof");
  const fs::path run = simulated_device_log(dir);
  const std::string config = " --config " + (run / "config.json").string();
  const Json native = identify_report(dir, (run / "log.csv").string() + " --estimate-derivatives" + config, "native.json");
  DeviceRecording device;
  EXPECT_EQ(device.write(run / "log.csv", dir / "rec.csv"), 4001 - 3);
  test::write(dir, "map.json", device.map().dump(1));
  const Json recording = identify_report(dir, (dir / "rec.csv").string() + " --recording " + (dir / "map.json").string() + config,
                                         "rec.json");
  expect_recovered(recording, native, "stamps late");
  const Json& sampling = recording["derivatives"]["sampling"];
  EXPECT_EQ(sampling["gaps"], 3);
  EXPECT_EQ(sampling["missing_samples"], 3);
  EXPECT_EQ(sampling["segments"], 4);
  EXPECT_EQ(sampling["rows"], 4001 - 3);
  EXPECT_NEAR(sampling["period_s"].get<double>(), 0.001, 1e-8);
  // Uniform on +-20 us, stamped to 1 us: rms 20/sqrt(3) = 11.5 us, the largest near 20 us.
  EXPECT_NEAR(sampling["jitter_rms_s"].get<double>(), 20e-6 / std::sqrt(3.0), 1.5e-6);
  EXPECT_GT(sampling["jitter_max_s"].get<double>(), 18e-6);
  EXPECT_LT(sampling["jitter_max_s"].get<double>(), 21e-6);
  // 3 gaps, 4 segments: each loses 2 M rows.
  const long m = recording["derivatives"]["half_width"];
  EXPECT_EQ(recording["samples"].get<long>(), 4001 - 3 - 4 * 2 * m);
  bool said = false;
  for (const Json& note : recording["statements"]) said = said || note.get<std::string>().find("3 gap(s)") != std::string::npos;
  EXPECT_TRUE(said) << recording["statements"];

  // The logger sampled at the jittered instants (the stamps are the truth): read on the grid, the
  // angles are off by |dtheta| * 20 us at most, and the answer holds.
  device.sampled_at_stamps = true;
  device.write(run / "log.csv", dir / "late.csv");
  const Json late = identify_report(dir, (dir / "late.csv").string() + " --recording " + (dir / "map.json").string() + config,
                                    "late.json");
  expect_recovered(late, native, "samples late");

  // A torque sign the map gets wrong is a doubt, said before any number.
  Json wrong = device.map();
  wrong["torque"]["sign"] = {1, 1, 1};
  test::write(dir, "wrong-sign.json", wrong.dump());
  const Json doubted = identify_report(dir, (dir / "rec.csv").string() + " --recording " + (dir / "wrong-sign.json").string() + config,
                                       "wrong.json");
  EXPECT_FALSE(doubted["rod_split"]["doubts"].empty());
  EXPECT_EQ(doubted["rod_split"]["statement"].get<std::string>().rfind("Not a finding about the paper's rod split", 0), 0u)
      << doubted["rod_split"]["statement"];

  // The same recording with --from/--to and as csv.gz, and as a validation log.
  const Json window = identify_report(dir, (dir / "rec.csv").string() + " --recording " + (dir / "map.json").string() + config +
                                               " --from 0.5 --to 3.5", "window.json");
  EXPECT_GE(window["window"][0].get<double>(), 0.5);
  EXPECT_LE(window["window"][1].get<double>(), 3.5);
  ASSERT_EQ(std::system(("gzip -kf " + (dir / "rec.csv").string()).c_str()), 0);
  const Json gz = identify_report(dir, (dir / "rec.csv.gz").string() + " --recording " + (dir / "map.json").string() + config +
                                           " --validate " + (dir / "late.csv").string(), "gz.json");
  EXPECT_EQ(gz["rod_split"]["joint"]["value"], recording["rod_split"]["joint"]["value"]);  // the same rows, bit for bit
  ASSERT_TRUE(gz.contains("validation"));
  EXPECT_EQ(gz["validation"]["samples"], late["samples"]);
  // Both recordings pooled: each alone and together, from one map.
  const Json pooled = identify_report(dir, (dir / "rec.csv").string() + " " + (dir / "late.csv").string() + " --recording " +
                                               (dir / "map.json").string() + config, "pooled.json");
  ASSERT_EQ(pooled["logs"].size(), 2u);
  EXPECT_EQ(pooled["logs"][0]["joint"]["value"], recording["rod_split"]["joint"]["value"]);
}

// The example recording shipped in data/ (docs/identification.md, "Identifying your own device")
// identifies as its simulated device: every split covers 0.6, and the gaps and jitter are seen.
TEST(Recording, TheShippedExampleRecordingGivesItsSplit) {
  const fs::path dir = test::scratch("recording-example");
  const fs::path data = test::kSourceDir / "data";
  const Json report = identify_report(dir, (data / "device-recording.csv").string() + " --recording " +
                                               (data / "device-recording.map.json").string() + " --config " +
                                               (data / "identify-lumped-0.60.json").string(), "example.json");
  for (const char* split : {"joint", "inertial", "gravity"}) {
    EXPECT_LE(report["rod_split"][split]["ci95"][0].get<double>(), 0.6) << split;
    EXPECT_GE(report["rod_split"][split]["ci95"][1].get<double>(), 0.6) << split;
  }
  EXPECT_EQ(report["rod_split"]["verdict"], "rejected");
  EXPECT_EQ(report["derivatives"]["sampling"]["gaps"], 3);
  EXPECT_GT(report["derivatives"]["sampling"]["jitter_max_s"].get<double>(), 18e-6);
  // The report names its map, so plot reads the recording again through it; each curve breaks at
  // the 3 gaps (a NaN row), where the segments were differentiated apart.
  EXPECT_EQ(report["recording"], (data / "device-recording.map.json").string());
  const std::vector<TorquePredictions> predictions = report_predictions(report, dir / "example.json");
  ASSERT_EQ(predictions.size(), 1u);
  EXPECT_EQ(static_cast<long>(predictions[0].t.size()), report["samples"].get<long>());
  const std::vector<Figure> figures = identification_figures(report, "example.json", predictions);
  ASSERT_FALSE(figures.empty());
  const std::string& script = figures.front().commands;
  int breaks = 0;
  for (std::size_t at = 0; (at = script.find(" NaN NaN", at)) != std::string::npos; at = script.find('\n', at)) ++breaks;
  EXPECT_EQ(breaks, 3) << figures.front().name;
  EXPECT_EQ(test::run("plot " + (dir / "example.json").string(), dir).exit_code, 0);
  EXPECT_TRUE(fs::exists(dir / "identify-torques.png"));
  // A bad value in a mapped column: the file's line and the recording's column, with what it became.
  std::string text = test::slurp(data / "device-recording.csv");
  std::size_t at = 0;
  for (int line = 1; line < 21; ++line) at = text.find('\n', at) + 1;  // the start of line 21
  text.replace(at, text.find(',', text.find(',', at) + 1) - at, "19.0,900000000000");  // time_ms, enc_a = 9e11 counts
  test::write(dir, "corrupt.csv", text);
  const test::Result r = test::run("identify " + (dir / "corrupt.csv").string() + " --recording " +
                                       (data / "device-recording.map.json").string() + " --config " +
                                       (data / "identify-lumped-0.60.json").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("corrupt.csv:21: column enc_a (as theta1) = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("beyond any physical value"), std::string::npos) << r.err;
}

// Writes the example recording above (run by hand, with --gtest_also_run_disabled_tests): the
// recording of the proof. Its map, data/device-recording.map.json, is written by hand for
// reading; it says what this test's DeviceRecording does.
TEST(Recording, DISABLED_WriteTheShippedExample) {
  const fs::path dir = test::scratch("recording-write-example");
  const fs::path run = simulated_device_log(dir);
  DeviceRecording device;
  device.write(run / "log.csv", test::kSourceDir / "data/device-recording.csv");
  // The hand-written map is this recording's.
  const Json shipped = Json::parse(test::slurp(test::kSourceDir / "data/device-recording.map.json"));
  const Json map = device.map();
  for (const char* part : {"theta", "torque"}) {
    for (const char* key : {"counts_per_rev", "ratio", "sign", "zero_counts", "torque_constant"}) {
      if (map[part].contains(key)) {
        EXPECT_EQ(shipped[part][key], map[part][key]) << part << "." << key;
      }
    }
  }
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(shipped["theta"]["zero_theta_deg"][i].get<double>(), map["theta"]["zero_theta_deg"][i].get<double>(), 1e-9);
}

TEST(Recording, StampsOffTheClockAndGapsTooLongToFitAreRefusedNamingTheLine) {
  const fs::path dir = test::scratch("recording-stamps");
  std::string text = "time_ms,a,b,c,x,y,z\n";
  for (int k = 0; k < 400; ++k) {
    const double t = k + (k >= 200 ? 0.4 : 0.0);  // from row 200 on, half a period late: no clock's tick
    text += std::to_string(t) + ",0.1,0.2,0.3,0,0,0\n";
  }
  test::write(dir, "off.csv", text);
  const Json map = {{"time", {{"column", "time_ms"}, {"unit", "ms"}}},
                    {"theta", {{"columns", {"a", "b", "c"}}}},
                    {"torque", {{"columns", {"x", "y", "z"}}}}};
  test::write(dir, "map.json", map.dump());
  const std::string config = " --config " + (test::kSourceDir / "data/identify-rigid.json").string();
  test::Result r = test::run("identify " + (dir / "off.csv").string() + " --recording " + (dir / "map.json").string() + config, dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("off.csv:202: column time_ms (as t [s]) = 0.2004: spacing"), std::string::npos) << r.err;
  // A gap every 10 rows leaves no segment long enough for the differentiator.
  text = "time_ms,a,b,c,x,y,z\n";
  for (int k = 0; k < 400; ++k) {
    if (k % 10 != 9) text += std::to_string(k) + ",0.1,0.2,0.3,0,0,0\n";
  }
  test::write(dir, "holes.csv", text);
  r = test::run("identify " + (dir / "holes.csv").string() + " --recording " + (dir / "map.json").string() + config, dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("0 usable sample(s) (39 gap(s) in the stamps cut the log into 40 segments"), std::string::npos) << r.err;
  // A hostile column name (an escape sequence, in the header and the map) is shown escaped.
  test::write(dir, "hostile.csv", "time_ms,a,b,c\x1b[31mX,x,y,z\n0,0,0,1e9,0,0,0\n1,0,0,0,0,0,0\n");
  test::write(dir, "hostile.json", Json{{"time", {{"column", "time_ms"}, {"unit", "ms"}}}, {"theta", {{"columns", {"a", "b", "c\x1b[31mX"}}}},
                                        {"torque", {{"columns", {"x", "y", "z"}}}}}.dump());
  r = test::run("identify " + (dir / "hostile.csv").string() + " --recording " + (dir / "hostile.json").string() + config, dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("hostile.csv:2: column c\\x1b[31mX (as theta3) = "), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos);
  // The schema names what is wrong with a map.
  test::write(dir, "typo.json", Json{{"time", {{"column", "time_ms"}, {"unit", "minutes"}}}, {"theta", {{"columns", {"a", "b", "c"}}}},
                                     {"torque", {{"columns", {"x", "y", "z"}}}}}.dump());
  r = test::run("identify " + (dir / "holes.csv").string() + " --recording " + (dir / "typo.json").string() + config, dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("typo.json: time.unit"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace delta

namespace delta {
namespace {

// The shipped example recording, its rows rewritten by `edit` (fields of one row, from the
// first data row 0), and its map with `map_edit` applied: the identify report's m_e and exit.
struct Edited {
  test::Result result;
  double m_e = 0;
};
Edited identify_edited(const std::string& name, const std::function<void(long, std::vector<std::string>&)>& edit,
                       const std::function<void(Json&)>& map_edit = {}) {
  const fs::path dir = test::scratch("recording_" + name);
  std::ifstream in(test::kSourceDir / "data/device-recording.csv");
  std::ofstream out(dir / "rec.csv");
  std::string line;
  std::getline(in, line);
  out << line << "\n";
  for (long row = 0; std::getline(in, line); ++row) {
    std::vector<std::string> fields;
    for (std::stringstream s(line); std::getline(s, line, ',');) fields.push_back(line);
    edit(row, fields);
    for (std::size_t c = 0; c < fields.size(); ++c) out << (c ? "," : "") << fields[c];
    out << "\n";
  }
  out.close();
  Json map = Json::parse(test::slurp(test::kSourceDir / "data/device-recording.map.json"));
  map.erase("$schema");
  if (map_edit) map_edit(map);
  test::write(dir, "map.json", map.dump(1));
  Edited edited;
  edited.result = test::run("identify " + (dir / "rec.csv").string() + " --recording " + (dir / "map.json").string() + " --config " +
                                (test::kSourceDir / "data/identify-lumped-0.60.json").string() + " -q --out " + (dir / "r.json").string(),
                            dir);
  if (edited.result.exit_code == 0) edited.m_e = Json::parse(test::slurp(dir / "r.json"))["parameters"]["m_e"]["value"];
  return edited;
}

TEST(RecordingChecks, AWrappingCounterIsUnwrappedOnlyWhenTheMapSaysSo) {
  // Encoder a read by a 16-bit counter that starts near its top and wraps within the first rows.
  const Edited plain = identify_edited("plain", [](long, std::vector<std::string>&) {});
  ASSERT_EQ(plain.result.exit_code, 0) << plain.result.err;
  const auto wrap = [](long, std::vector<std::string>& fields) {
    fields[1] = std::to_string((std::stol(fields[1]) + 64036) % 65536);  // 1200 + 64036 = 65236: wraps 300 counts on
  };
  const Edited undeclared = identify_edited("undeclared", wrap);
  EXPECT_EQ(undeclared.result.exit_code, 2);
  EXPECT_NE(undeclared.result.err.find("a counter that wraps (theta.counter_bits, e.g. 16)"), std::string::npos) << undeclared.result.err;
  const Edited declared = identify_edited("declared", wrap, [](Json& map) {
    map["theta"]["counter_bits"] = 16;
    map["theta"]["zero_counts"][0] = 65236;
  });
  ASSERT_EQ(declared.result.exit_code, 0) << declared.result.err;
  EXPECT_NEAR(declared.m_e, plain.m_e, 1e-12 * plain.m_e) << "unwrapped, the counts are the same angles";
}

TEST(RecordingChecks, FractionalCountsAndHugeCurrentsAreWarnedOfOnce) {
  const Edited fraction = identify_edited("fraction", [](long row, std::vector<std::string>& fields) {
    if (row >= 4 && row < 8) fields[2] += ".5";
  });
  ASSERT_EQ(fraction.result.exit_code, 0) << fraction.result.err;
  EXPECT_NE(fraction.result.err.find("rec.csv:6: enc_b = -3398.5: encoder counts are whole numbers"), std::string::npos)
      << fraction.result.err;
  EXPECT_EQ(std::count(fraction.result.err.begin(), fraction.result.err.end(), '\n'), 1) << fraction.result.err;
  const Edited current = identify_edited("current", [](long row, std::vector<std::string>& fields) {
    if (row == 10) fields[4] = "1e6";
  });
  ASSERT_EQ(current.result.exit_code, 0) << current.result.err;
  EXPECT_NE(current.result.err.find("rec.csv:12: cur_a = 1e+06 A: no haptic device's motor draws more than 100 A"), std::string::npos)
      << current.result.err;
}

}  // namespace
}  // namespace delta

namespace delta {
namespace {

TEST(RecordingChecks, ASignAndAnOffsetGiveSignTimesValueMinusOffset) {
  // docs/formats.md: tau = sign * value - offset. 1 N*m recorded on joint 1, sign -1, offset 0.1
  // N*m: -1.1 N*m; joint 2 in mN*m would be the map's unit for all three, so here N*m, sign +1.
  RecordingMap map;
  map.time_column = "t";
  map.theta_columns = {"a", "b", "c"};
  map.torque_columns = {"x", "y", "z"};
  map.torque_sign = Eigen::Vector3d(-1, 1, 1);
  map.torque_offset_Nm = Eigen::Vector3d(0.1, 0, -0.2);
  const double values[7] = {0.5, 0.1, 0.2, 0.3, 1.0, 2.0, 3.0};
  const std::array<double, 7> row = recording_row(map, values, 0);
  EXPECT_DOUBLE_EQ(row[4], -1.1);
  EXPECT_DOUBLE_EQ(row[5], 2.0);
  EXPECT_DOUBLE_EQ(row[6], 3.2);
  EXPECT_DOUBLE_EQ(row[0], 0.5);  // s
}

TEST(RecordingChecks, StampsInMicrosecondsGiveTheReportOfTheSameStampsInMilliseconds) {
  const Edited ms = identify_edited("stamps_ms", [](long, std::vector<std::string>&) {});
  ASSERT_EQ(ms.result.exit_code, 0) << ms.result.err;
  const Edited us = identify_edited(
      "stamps_us",
      [](long, std::vector<std::string>& fields) {
        char text[64];
        std::snprintf(text, sizeof text, "%.0f", std::round(std::stod(fields[0]) * 1000));  // the same instants in us
        fields[0] = text;
      },
      [](Json& map) { map["time"]["unit"] = "us"; });
  ASSERT_EQ(us.result.exit_code, 0) << us.result.err;
  EXPECT_NEAR(us.m_e, ms.m_e, 1e-9 * ms.m_e);
}

}  // namespace
}  // namespace delta
