// Simulated seconds per wall second of the closed loop (controller + plant integration per
// control tick, no log I/O) on the paper scenario, for the rigid, lumped and MuJoCo plants.
//   build/release/bench/delta_sim_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include "delta/commands/config.hpp"
#include "delta/loop/simulation.hpp"

namespace {

void run_paper(benchmark::State& state, const std::vector<std::string>& overrides) {
  const delta::LoadedConfig config =
      delta::load_config(std::string(DELTA_SOURCE_DIR) + "/data/paper.json", overrides);
  double simulated = 0;
  long evaluations = 0, steps = 0;
  for (auto _ : state) {
    const delta::RunOutcome outcome = delta::simulate(config.scenario, nullptr);
    if (!outcome.ok) state.SkipWithError(outcome.error.c_str());
    simulated += outcome.simulated_s;
    evaluations += outcome.right_hand_side_evaluations;
    steps += outcome.steps;
    benchmark::DoNotOptimize(outcome.metrics.rms);
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["rhs_per_tick"] = static_cast<double>(evaluations) / static_cast<double>(steps);
  state.counters["ticks_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}

// Default integrator: RK4, one step per 1 ms tick.
void BM_PaperRigidPlant(benchmark::State& state) { run_paper(state, {}); }
void BM_PaperLumpedPlant(benchmark::State& state) { run_paper(state, {"plant.model=\"lumped\""}); }
// Adaptive Dormand-Prince 5(4) at abs = rel = 1e-9.
void BM_PaperRigidPlantDopri5(benchmark::State& state) {
  run_paper(state, {"plant.integrator.method=\"dopri5\""});
}
void BM_PaperLumpedPlantDopri5(benchmark::State& state) {
  run_paper(state, {"plant.model=\"lumped\"", "plant.integrator.method=\"dopri5\""});
}

#ifdef DELTA_HAVE_MUJOCO
// The MuJoCo plant at its defaults (2e-4 s steps, 5 per tick; about 4e-5 rad from the rigid plant).
void BM_PaperMujocoPlant(benchmark::State& state) { run_paper(state, {"plant.model=\"mujoco\""}); }
#endif

}  // namespace

#ifdef DELTA_HAVE_MUJOCO
BENCHMARK(BM_PaperMujocoPlant)->Unit(benchmark::kMillisecond);
#endif
BENCHMARK(BM_PaperRigidPlant)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperLumpedPlant)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRigidPlantDopri5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperLumpedPlantDopri5)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
