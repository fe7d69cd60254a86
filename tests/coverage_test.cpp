// Do the 95 % intervals contain the truth 95 % of the time? 1000 logs of the lumped plant with
// known parameters (one noise seed each) are fitted, with and without the derivative columns (then
// from the default Savitzky–Golay filter); the honest (Newey–West) interval must cover every base
// parameter and split in 90 % to 99 % of them. The logs: the test's own set-up (rod split 1/2,
// torque noise 3 mN·m, 2 s at 500 Hz) with white and with AR(1) torque noise (ρ = 0.9 between
// rows), and every shipped identification config with noise, as it is (docs/identification.md,
// "Intervals"). The ordinary interval's coverage is printed beside it.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "delta/commands/config.hpp"
#include "delta/io/csv.hpp"
#include "delta/identify/identification_data.hpp"
#include "delta/identify/identify.hpp"
#include "delta/commands/identify_command.hpp"
#include "delta/model/regressor.hpp"
#include "delta/loop/simulation.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

using test::kSourceDir;
using test::RecordingSink;

// 1000 logs: a coverage's standard error is then 0.7 % (1.5 % with 200), so that a true 91 %
// does not fail the 90 % bound by chance.
constexpr int kLogs = 1000;
constexpr double kTrueSplit = 0.5;
const std::string kConfig = (kSourceDir / "data/identify-lumped-0.60.json").string();

std::vector<std::string> log_settings(int seed, long encoder_counts = 0, int decimation = 2) {
  return {"plant.rod_split=0.5", "sensors.tau_noise_std=0.003", "sensors.seed=" + std::to_string(seed), "duration=2",
          "sensors.encoder_counts_per_rev=" + std::to_string(encoder_counts), "output.decimation=" + std::to_string(decimation)};
}

// The correlation time [s] that gives AR(1) coefficient ρ between rows dt [s] apart.
std::string correlation_time(double rho, double dt) {
  return "sensors.tau_noise_correlation_time=" + std::to_string(-dt / std::log(rho));
}

// A family of logs: a config with the overrides for seed k, and its true rod split.
struct LogFamily {
  std::string config = kConfig;
  std::function<std::vector<std::string>(int seed)> settings = [](int seed) { return log_settings(seed); };
  double split = kTrueSplit;
};

// The log's rows as the table `identify` reads, with or without the derivative columns.
CsvTable table_of(const std::vector<LogRow>& rows, bool with_derivatives) {
  CsvTable table;
  table.source = "coverage.csv";
  table.names = {"t", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3"};
  if (with_derivatives) {
    for (const char* name : {"dtheta1", "dtheta2", "dtheta3", "ddtheta1", "ddtheta2", "ddtheta3"}) table.names.push_back(name);
  }
  table.data.assign(table.names.size(), {});
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const LogRow& row = rows[k];
    std::vector<double> values = {row.t, row.theta[0], row.theta[1], row.theta[2], row.tau[0], row.tau[1], row.tau[2]};
    if (with_derivatives) {
      for (int j = 0; j < 3; ++j) values.push_back(row.dtheta[j]);
      for (int j = 0; j < 3; ++j) values.push_back(row.ddtheta[j]);
    }
    for (std::size_t c = 0; c < values.size(); ++c) table.data[c].push_back(values[c]);
    table.lines.push_back(static_cast<long>(k) + 2);
  }
  return table;
}

struct Coverage {
  std::array<int, kMassParameterCount + 3> honest{}, ordinary{};  // the 5 base parameters, then 3 splits
  std::array<double, kMassParameterCount + 3> sum_std{};           // honest std, summed over the logs
  std::array<double, kMassParameterCount + 3> sum_z{}, sum_z2{};    // (estimate − truth) / honest std, summed; squared
  double lag = 0;                                                   // the bandwidths, summed
  int logs = 0;
};

void count(Coverage& coverage, std::size_t i, double value, double std, double std_ordinary, double truth) {
  constexpr double z = 1.959963984540054;
  coverage.sum_std[i] += std;
  coverage.sum_z[i] += (value - truth) / std;
  coverage.sum_z2[i] += (value - truth) * (value - truth) / (std * std);
  if (std::abs(value - truth) <= z * std) ++coverage.honest[i];
  if (std::abs(value - truth) <= z * std_ordinary) ++coverage.ordinary[i];
}

Coverage measure(bool with_derivatives, int half_width = SavitzkyGolaySettings{}.half_width, int logs = kLogs,
                 const LogFamily& family = LogFamily{}) {
  Coverage coverage;
  const Mechanism mechanism = load_mechanism(family.config, family.settings(0));
  const ParameterVector truth =
      parameter_vector(lumped_parameters(mechanism.geometry, mechanism.masses, RodSplit{family.split, family.split}, mechanism.disk),
                       ActuatorParameters{});
  LogReadOptions read;
  read.differentiator.half_width = half_width;
  for (int seed = 1; seed <= logs; ++seed) {
    const LoadedConfig config = load_config(family.config, family.settings(seed));
    RecordingSink sink;
    const RunOutcome outcome = simulate(config.scenario, &sink);
    EXPECT_TRUE(outcome.ok) << outcome.error;
    read.torque_hold_s = config.scenario.controller.period_s;  // as identify takes it from the config
    const IdentificationSamples samples = identification_samples(table_of(sink.rows, with_derivatives), read);
    const IdentificationResult r = identify(samples, mechanism, IdentifyOptions{});
    for (int j = 0; j < kMassParameterCount; ++j) {
      const ParameterEstimate& p = r.parameters[static_cast<std::size_t>(j)];
      EXPECT_TRUE(p.identifiable) << j;
      count(coverage, static_cast<std::size_t>(j), p.value, p.std, p.std_ordinary, truth[j]);
    }
    std::size_t i = kMassParameterCount;
    for (const SplitEstimate* split : {&r.joint, &r.inertial, &r.gravity}) {
      count(coverage, i++, split->value, split->std, split->std_ordinary, family.split);
    }
    coverage.lag += r.covariance_lag;
    ++coverage.logs;
  }
  return coverage;
}

void expect_honest(const Coverage& coverage, const char* what) {
  const std::array<const char*, kMassParameterCount + 3> names = {"m_e", "m_e_grav", "I_arm", "g_arm", "g_disk",
                                                                  "alpha", "alpha_I", "alpha_G"};
  std::printf("coverage of the 95%% intervals over %d logs, %s (honest / ordinary; mean bandwidth %.1f samples):\n",
              coverage.logs, what, coverage.lag / coverage.logs);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const double honest = 100.0 * coverage.honest[i] / coverage.logs;
    const double ordinary = 100.0 * coverage.ordinary[i] / coverage.logs;
    const double mean_z = coverage.sum_z[i] / coverage.logs;
    std::printf("  %-9s %5.1f %% / %5.1f %%   error / std: mean %+.2f, rms %.2f\n", names[i], honest, ordinary, mean_z,
                std::sqrt(coverage.sum_z2[i] / coverage.logs));
    EXPECT_GE(honest, 90.0) << names[i] << ", " << what;
    EXPECT_LE(honest, 99.0) << names[i] << ", " << what;
  }
}

TEST(Coverage, HonestIntervalsCoverTheTruthOfLogsWithDerivativeColumns) {
  expect_honest(measure(true), "logged derivatives");
}

TEST(Coverage, HonestIntervalsCoverTheTruthOfLogsWithoutDerivativeColumns) {
  expect_honest(measure(false), "Savitzky-Golay derivatives (default filter)");
}

// AR(1) torque noise, ρ = 0.9 between the 500 Hz rows (a correlation time of 19 ms).
LogFamily coloured_noise() {
  LogFamily family;
  family.settings = [](int seed) {
    std::vector<std::string> settings = log_settings(seed);
    settings.push_back(correlation_time(0.9, 2e-3));
    return settings;
  };
  return family;
}

TEST(Coverage, HonestIntervalsCoverTheTruthUnderColouredNoiseWithDerivativeColumns) {
  expect_honest(measure(true, SavitzkyGolaySettings{}.half_width, kLogs, coloured_noise()), "AR(1) noise, logged derivatives");
}

TEST(Coverage, HonestIntervalsCoverTheTruthUnderColouredNoiseWithoutDerivativeColumns) {
  expect_honest(measure(false, SavitzkyGolaySettings{}.half_width, kLogs, coloured_noise()), "AR(1) noise, Savitzky-Golay derivatives");
}

// A shipped config as it is (its duration, rate, noise and rod split), one seed per log.
LogFamily shipped(const std::string& name) {
  LogFamily family;
  family.config = (kSourceDir / "data" / name).string();
  family.settings = [](int seed) { return std::vector<std::string>{"sensors.seed=" + std::to_string(seed)}; };
  family.split = load_config(family.config).resolved["plant"]["rod_split"].get<double>();
  return family;
}

// Every shipped identification config with torque noise (the rigid ones have none: their logs do
// not vary, and their lumped fit has no true value; identify-still.json excites nothing).
void expect_honest_on_shipped(const char* name) {
  for (const bool derivatives : {true, false}) {
    const std::string what = std::string(name) + (derivatives ? ", logged derivatives" : ", Savitzky-Golay derivatives");
    expect_honest(measure(derivatives, SavitzkyGolaySettings{}.half_width, kLogs, shipped(name)), what.c_str());
  }
}

TEST(Coverage, HonestIntervalsCoverTheTruthOfTheShippedLumpedConfig) { expect_honest_on_shipped("identify-lumped-0.60.json"); }

TEST(Coverage, HonestIntervalsCoverTheTruthOfTheShippedPaperSplitConfig) { expect_honest_on_shipped("identify-lumped-paper.json"); }

// The filter-width study of docs/identification.md (run by hand: --gtest_also_run_disabled_tests
// --gtest_filter='*FilterWidth*'): honest interval widths and coverage per Savitzky–Golay half-width.
TEST(Coverage, DISABLED_FilterWidthStudy) {
  for (int decimation : {2, 1}) {
  for (long counts : {0L, 16384L}) {
  for (int m : {10, 20, 30, 40, 60, 80}) {
    LogFamily family;
    family.settings = [=](int seed) { return log_settings(seed, counts, decimation); };
    const Coverage c = measure(false, m, 100, family);
    std::printf("%4d Hz, counts %5ld, M = %2d:", 1000 / decimation, counts, m);
    for (std::size_t i = 0; i < c.sum_std.size(); ++i) {
      std::printf("  %.3g (%.0f%%)", 1.96 * c.sum_std[i] / c.logs, 100.0 * c.honest[i] / c.logs);
    }
    std::printf("\n");
  }
  }
  }
}

}  // namespace
}  // namespace delta
