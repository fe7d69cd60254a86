// The log writer's cost per row: the paper scenario's 5 s (5,001 rows of 22 numbers, recorded once
// in memory) written again and again by the CsvWriter a run uses, to a file in /tmp, exact
// shortest-form numbers (and with output.precision 6, gzip, and output.columns "identify"). CPU
// time per row and bytes per row.
//   build/release/bench/delta_sim_bench --benchmark_filter=LogWriter
#include <benchmark/benchmark.h>

#include <filesystem>
#include <unistd.h>

#include "delta/commands/config.hpp"
#include "delta/io/csv.hpp"
#include "delta/loop/simulation.hpp"

namespace {

struct Recorder final : delta::LogSink {
  std::vector<double> values;
  void write(const delta::LogRow& row) override {
    double flat[delta::kMaxLogValues];
    const int n = delta::flatten(row, flat);
    values.insert(values.end(), flat, flat + n);
  }
};

const std::vector<double>& paper_rows() {
  static const std::vector<double> rows = [] {
    const delta::LoadedConfig config = delta::load_config(std::string(DELTA_SOURCE_DIR) + "/data/paper.json");
    Recorder recorder;
    delta::simulate(config.scenario, &recorder);
    return recorder.values;
  }();
  return rows;
}

// `columns` of each row: all 22, or the first 13 (output.columns "identify": t, theta, dtheta,
// ddtheta, tau).
void write_log(benchmark::State& state, delta::CsvFormat format, std::size_t columns = 22) {
  const std::vector<double>& values = paper_rows();
  const std::size_t width = delta::log_columns().size();
  const std::size_t rows = values.size() / width;
  const std::vector<std::string> header(delta::log_columns().begin(), delta::log_columns().begin() + static_cast<long>(columns));
  const std::filesystem::path file = std::filesystem::temp_directory_path() / ("delta-bench-log-" + std::to_string(getpid()) + ".csv");
  long written = 0;
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    std::filesystem::remove(file);
    delta::CsvWriter writer(file, header, {}, format);
    for (std::size_t r = 0; r < rows; ++r) writer.write_row(values.data() + r * width, columns);
    bytes += writer.close().bytes;
    written += static_cast<long>(rows);
  }
  std::filesystem::remove(file);
  state.SetItemsProcessed(written);
  state.counters["bytes_per_row"] = static_cast<double>(bytes) / static_cast<double>(written);
  // CPU seconds per row (shown as e.g. 1.47u: microseconds).
  state.counters["cpu_s_per_row"] = benchmark::Counter(static_cast<double>(written), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_LogWriterExact(benchmark::State& state) { write_log(state, {}); }
void BM_LogWriterPrecision6(benchmark::State& state) { write_log(state, {6, false}); }
void BM_LogWriterGzip(benchmark::State& state) { write_log(state, {0, true}); }
void BM_LogWriterIdentifyColumns(benchmark::State& state) { write_log(state, {}, 13); }
void BM_LogWriterIdentifyColumnsPrecision6(benchmark::State& state) { write_log(state, {6, false}, 13); }

}  // namespace

BENCHMARK(BM_LogWriterExact)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LogWriterPrecision6)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LogWriterGzip)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LogWriterIdentifyColumns)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LogWriterIdentifyColumnsPrecision6)->Unit(benchmark::kMillisecond);
