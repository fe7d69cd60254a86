// Identification of a 100,000-sample log (100 s at 1 kHz of the rigid plant under the
// data/identify-rigid.json excitation), everything included: the regressor, the identifiability
// analysis, the Ceres fits with their covariance, the split fits and the model comparison.
// BM_Identify100k*: the samples in memory (InMemoryRegression: every row kept, as --loss does).
// BM_IdentifyLog100k*: what `delta-sim identify` does, from a 13-column CSV (t, theta, dtheta,
// ddtheta, tau) written once: parsing, the passes over the spooled samples, the streamed fits.
//   build/release/bench/delta_sim_bench --benchmark_filter=Identify
#include <benchmark/benchmark.h>

#include <filesystem>

#include "delta/commands/config.hpp"
#include "delta/io/csv.hpp"
#include "delta/identify/identify.hpp"
#include "delta/commands/identify_command.hpp"
#include "delta/loop/simulation.hpp"

namespace {

class SampleSink final : public delta::LogSink {
 public:
  void write(const delta::LogRow& row) override {
    samples.push_back(row.t, row.theta, row.dtheta, row.ddtheta, row.tau, static_cast<long>(samples.size()) + 2);
  }
  delta::IdentificationSamples samples;
};

const delta::IdentificationSamples& hundred_thousand_samples() {
  static const delta::IdentificationSamples samples = [] {
    const std::string config = std::string(DELTA_SOURCE_DIR) + "/data/identify-rigid.json";
    // 99.999 s: t = 0 .. 99.999 at 1 ms is exactly 100,000 rows.
    const delta::LoadedConfig loaded = delta::load_config(config, {"duration=99.999"});
    SampleSink sink;
    sink.samples.source = "simulated";
    delta::simulate(loaded.scenario, &sink);
    return sink.samples;
  }();
  return samples;
}

void identify_samples(benchmark::State& state, bool friction, const std::string& loss) {
  const delta::IdentificationSamples& samples = hundred_thousand_samples();
  const delta::Mechanism mechanism =
      delta::load_mechanism(std::string(DELTA_SOURCE_DIR) + "/data/identify-rigid.json");
  delta::IdentifyOptions options;
  options.friction = friction;
  options.loss = delta::parse_loss(loss);
  for (auto _ : state) {
    const delta::IdentificationResult result = delta::identify(samples, mechanism, options);
    benchmark::DoNotOptimize(result.joint.value);
  }
  state.counters["samples"] = static_cast<double>(samples.size());
}

// The samples as a CSV file with the columns identify reads, written once.
const std::string& hundred_thousand_sample_log() {
  static const std::string file = [] {
    const delta::IdentificationSamples& samples = hundred_thousand_samples();
    const std::string name = (std::filesystem::temp_directory_path() / "delta_sim_bench_identify.csv").string();
    std::filesystem::remove(name);
    delta::CsvWriter out(name, {"t", "theta1", "theta2", "theta3", "dtheta1", "dtheta2", "dtheta3", "ddtheta1",
                                "ddtheta2", "ddtheta3", "tau1", "tau2", "tau3"});
    for (std::size_t k = 0; k < samples.size(); ++k) {
      double values[13] = {samples.t[k]};
      for (int j = 0; j < 3; ++j) {
        values[1 + j] = samples.theta[k][j];
        values[4 + j] = samples.dtheta[k][j];
        values[7 + j] = samples.ddtheta[k][j];
        values[10 + j] = samples.tau[k][j];
      }
      out.write_row(values, 13);
    }
    out.close();
    return name;
  }();
  return file;
}

void identify_log(benchmark::State& state, bool friction) {
  const std::string& file = hundred_thousand_sample_log();
  const delta::Mechanism mechanism =
      delta::load_mechanism(std::string(DELTA_SOURCE_DIR) + "/data/identify-rigid.json");
  delta::IdentifyOptions options;
  options.friction = friction;
  for (auto _ : state) {
    const delta::IdentificationLog log(file, delta::LogReadOptions{});
    const delta::IdentificationResult result =
        delta::identify(delta::StreamingRegression({&log}, mechanism, friction), mechanism, options);
    benchmark::DoNotOptimize(result.joint.value);
  }
}

void BM_Identify100k(benchmark::State& state) { identify_samples(state, false, "none"); }
void BM_IdentifyLog100k(benchmark::State& state) { identify_log(state, false); }
void BM_IdentifyLog100kFriction(benchmark::State& state) { identify_log(state, true); }
void BM_Identify100kFriction(benchmark::State& state) { identify_samples(state, true, "none"); }
void BM_Identify100kHuber(benchmark::State& state) { identify_samples(state, false, "huber:0.001"); }

}  // namespace

BENCHMARK(BM_Identify100k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IdentifyLog100k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IdentifyLog100kFriction)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Identify100kFriction)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Identify100kHuber)->Unit(benchmark::kMillisecond)->Iterations(2);
