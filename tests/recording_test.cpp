// identify --recording: a log in a lab's own columns and units (motor-side encoder counts behind a
// reduction, motor currents, ms stamps, a joint's sign flipped, zeroed at a homing pose) gives the
// same fit as the same log in delta-sim's columns. (Jitter and gaps are not handled yet; these
// stamps are uniform.)
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"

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

}  // namespace
}  // namespace delta
