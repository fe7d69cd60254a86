// Identification of a 100,000-sample log (100 s at 1 kHz of the rigid plant under the
// data/identify-rigid.json excitation), everything included: the regressor, the identifiability
// analysis, the Ceres fits with their covariance, the split fits and the model comparison.
// Reading the CSV is not included (see README for the command-line figure with hyperfine).
//   build/release/bench/delta_sim_bench --benchmark_filter=Identify
#include <benchmark/benchmark.h>

#include "delta/config.hpp"
#include "delta/identify_command.hpp"
#include "delta/simulation.hpp"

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

void BM_Identify100k(benchmark::State& state) { identify_samples(state, false, "none"); }
void BM_Identify100kFriction(benchmark::State& state) { identify_samples(state, true, "none"); }
void BM_Identify100kHuber(benchmark::State& state) { identify_samples(state, false, "huber:0.001"); }

}  // namespace

BENCHMARK(BM_Identify100k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Identify100kFriction)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Identify100kHuber)->Unit(benchmark::kMillisecond)->Iterations(2);
