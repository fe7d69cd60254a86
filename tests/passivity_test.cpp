// Time-domain passivity (docs/haptics.md "Time-domain passivity") and force feedback from the
// handle's force sensor (docs/haptics.md "Force feedback"), against answers known without them:
// the observer's energy is the energy stored in a conservative rendered spring when the hold is
// fine (20 kHz); the passivity controller keeps a wall 4 times stiffer than the linearised limit stable;
// force feedback K_f divides the felt mass by 1 + K_f.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/commands/config.hpp"
#include "delta/design/transparency.hpp"
#include "delta/loop/simulation.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

using namespace delta::test;

const std::filesystem::path kWall = kSourceDir / "data" / "wall.json";

TEST(Passivity, TheObserversEnergyIsWhatAConservativeSpringHolds) {
  // data/wall.json's wall observed only, at 20 kHz: the sampled spring is nearly the continuous
  // one, which stores ½ K d² and gives it all back. At every tick the observer's energy is the
  // energy in the spring within 1 % of the most it holds, and after the contact it is back near 0.
  RecordingSink sink;
  const LoadedConfig config = load_config(kWall, {"controller.period=0.00005", R"(controller.passivity={"control": false})"});
  const RunOutcome outcome = simulate(config.scenario, &sink);
  ASSERT_TRUE(outcome.ok) << outcome.error;
  ASSERT_TRUE(outcome.passivity.has_value());
  const double stiffness = config.scenario.controller.wall.stiffness_N_per_m;
  double peak = 0, worst = 0;
  for (const LogRow& row : sink.rows) {
    const double depth = std::max(0.0, row.contact.penetration);
    peak = std::max(peak, 0.5 * stiffness * depth * depth);
  }
  for (const LogRow& row : sink.rows) {
    const double depth = std::max(0.0, row.contact.penetration);
    worst = std::max(worst, std::abs(row.contact.passivity_energy - 0.5 * stiffness * depth * depth));
  }
  EXPECT_GT(peak, 0.002);  // the hand (200 N/m, 15 mm) holds the handle 2.5 mm in: 3 mJ
  EXPECT_LT(worst, 0.01 * peak) << worst << " J of " << peak << " J";
  EXPECT_LT(std::abs(outcome.passivity->final_energy_J), 0.01 * peak);
  EXPECT_EQ(outcome.passivity->active_ticks, 0);  // observing only
}

TEST(Passivity, TheControllerKeepsAWallFourTimesTheLinearLimitStable) {
  // At 1 kHz the wall's linearised limit is 6565 N/m (Colgate and Schenkel's 2559 N/m). At 26,000
  // N/m the wall alone keeps oscillating and gives the hand energy; with the passivity controller
  // it settles and takes energy. The observer's energy is back to 0 at the end. At an impact it
  // dips below 0 (by 0.11 mJ here: the handle turns within the held tick, which the one-period
  // prediction cannot see), then the controller takes it back.
  const std::vector<std::string> stiff{"controller.wall.stiffness=26000"};
  const LoadedConfig alone = load_config(kWall, stiff);
  const RunOutcome wall = simulate(alone.scenario, nullptr);
  ASSERT_TRUE(wall.ok);
  EXPECT_NEAR(wall.contact.stability_limit_N_per_m, 6565, 1);
  EXPECT_FALSE(*wall.contact.stable());
  EXPECT_GT(wall.contact.energy_generated_J, 0);

  std::vector<std::string> controlled = stiff;
  controlled.push_back("controller.passivity={}");
  RecordingSink sink;
  const RunOutcome passive = simulate(load_config(kWall, controlled).scenario, &sink);
  ASSERT_TRUE(passive.ok) << passive.error;
  EXPECT_TRUE(*passive.contact.stable());
  EXPECT_LT(passive.contact.energy_generated_J, 0);
  ASSERT_TRUE(passive.passivity.has_value());
  EXPECT_GT(passive.passivity->active_ticks, 0);
  EXPECT_GT(passive.passivity->min_energy_J, -2e-4);
  EXPECT_GE(passive.passivity->final_energy_J, 0);
  EXPECT_LT(passive.passivity->final_energy_J, 1e-6);
  EXPECT_LT(passive.passivity->max_damping_Ns_per_m, 500);  // at most the handle's mass over the period
}

TEST(Passivity, TheEnergyIsLoggedAndSummarisedOnlyWhenAsked) {
  const std::filesystem::path dir = scratch("passivity");
  ASSERT_EQ(run("run " + kWall.string() + " -q --set duration=1 --set metrics.settle_time=0.5 --out " + (dir / "plain").string(), dir).exit_code, 0);
  const Result observed = run("run " + kWall.string() + " -q --set duration=1 --set metrics.settle_time=0.5 --set 'controller.passivity={\"max_damping\": 200}' --out " +
                                  (dir / "observed").string(), dir);
  ASSERT_EQ(observed.exit_code, 0) << observed.err;
  auto header = [](const std::filesystem::path& log) {
    std::ifstream in(log);
    std::string line;
    std::getline(in, line);
    return line;
  };
  EXPECT_EQ(header(dir / "plain" / "log.csv").find("passivity_energy"), std::string::npos);
  const std::string with = header(dir / "observed" / "log.csv");
  EXPECT_EQ(with.substr(with.rfind(',') + 1), "passivity_energy");
  EXPECT_FALSE(read_json_file(dir / "plain" / "summary.json").contains("passivity"));
  const nlohmann::json summary = read_json_file(dir / "observed" / "summary.json");
  EXPECT_LE(summary["passivity"]["max_damping_Ns_per_m"].get<double>(), 200);
  // Refused where nothing is rendered, and the force feedback without its sensor, in one line.
  for (const auto& [arguments, expected] : std::vector<std::pair<std::string, std::string>>{
           {(kSourceDir / "data/paper.json").string() + " --set 'controller.passivity={}'", "only the virtual_wall and impedance controllers"},
           {(kSourceDir / "data/impedance.json").string() + " --set controller.compensation.force_feedback=2", "needs sensors.handle_force"},
           {(kSourceDir / "data/paper.json").string() + " --set 'sensors.handle_force={}'", "there is no plant.hand"}}) {
    const Result result = run("run " + arguments + " --out " + (dir / "refused").string(), dir);
    EXPECT_EQ(result.exit_code, 2) << arguments;
    EXPECT_NE(result.err.find(expected), std::string::npos) << result.err;
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  }
}

TEST(ForceFeedback, ItDividesTheFeltMassByOnePlusItsGain) {
  // data/impedance.json (friction compensated, no inertia compensation) with an ideal handle
  // force sensor: the device's felt mass m / (1 + K_f), within 2 %, for K_f = 1 and 3. A noisy,
  // filtered sensor (0.05 N, 200 Hz) at K_f = 1 stays within 5 %.
  TransparencyRequest request;
  request.frequencies = 1;
  request.low_hz = request.high_hz = 10;  // the free-space fit is what is tested
  request.directions = {Eigen::Vector3d::UnitX()};
  request.compare = false;
  const double alone = measure_transparency(load_config(kSourceDir / "data/impedance.json"), request).compensated[0].free_space.mass_kg;
  EXPECT_NEAR(alone, 0.5146, 0.01);
  struct Case {
    double gain;
    std::string sensor;
    double tolerance;
  };
  for (const Case& c : {Case{1, "{}", 0.02}, Case{3, "{}", 0.02}, Case{1, R"({"noise_std": 0.05, "bandwidth_hz": 200})", 0.05}}) {
    const LoadedConfig config = load_config(kSourceDir / "data/impedance.json",
                                            {"sensors.handle_force=" + c.sensor, "controller.compensation.force_feedback=" + std::to_string(c.gain)});
    const TransparencyOutcome outcome = measure_transparency(config, request);
    ASSERT_TRUE(outcome.ok()) << c.gain << " " << c.sensor;
    EXPECT_NEAR(outcome.compensated[0].free_space.mass_kg * (1 + c.gain) / alone, 1.0, c.tolerance) << c.gain << " " << c.sensor;
  }
}

}  // namespace
}  // namespace delta
