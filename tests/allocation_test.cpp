// No heap allocation in the control tick or the ODE right-hand side (STYLE.md): the number of
// allocations made by simulate() must not grow with the number of ticks.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include <malloc.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "delta/commands/config.hpp"
#include "delta/io/csv.hpp"
#include "delta/commands/identify_command.hpp"
#include "delta/loop/simulation.hpp"
#include "delta/design/workspace.hpp"

namespace {
std::atomic<long> g_allocations{0};
// Bytes allocated and not yet freed, and the most at any time since the last reset.
std::atomic<long> g_live_bytes{0};
std::atomic<long> g_peak_bytes{0};

void count_allocation(void* p) {
  if (p == nullptr) return;
  const long live = g_live_bytes.fetch_add(static_cast<long>(malloc_usable_size(p)), std::memory_order_relaxed) +
                    static_cast<long>(malloc_usable_size(p));
  long peak = g_peak_bytes.load(std::memory_order_relaxed);
  while (live > peak && !g_peak_bytes.compare_exchange_weak(peak, live, std::memory_order_relaxed)) {
  }
}
void release(void* p) {
  if (p != nullptr) g_live_bytes.fetch_sub(static_cast<long>(malloc_usable_size(p)), std::memory_order_relaxed);
  std::free(p);
}
}  // namespace

// GCC cannot see that these replace the global pair, and warns about free() on new's memory.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) {
    count_allocation(p);
    return p;
  }
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t) noexcept { release(p); }
void* operator new(std::size_t size, std::align_val_t alignment) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const auto align = static_cast<std::size_t>(alignment);
  if (void* p = std::aligned_alloc(align, (size + align - 1) / align * align)) {
    count_allocation(p);
    return p;
  }
  throw std::bad_alloc();
}
void operator delete(void* p, std::align_val_t) noexcept { release(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { release(p); }
// The other forms too, so that every new is paired with this delete (valijson allocates with
// the nothrow form; AddressSanitizer reports a mismatch otherwise).
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  void* p = std::malloc(size == 0 ? 1 : size);
  count_allocation(p);
  return p;
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void operator delete(void* p, const std::nothrow_t&) noexcept { release(p); }
void operator delete[](void* p) noexcept { release(p); }
void operator delete[](void* p, std::size_t) noexcept { release(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { release(p); }

namespace delta {
namespace {

struct CountingSink final : LogSink {
  long rows = 0;
  void write(const LogRow&) override { ++rows; }
};

long allocations_during_run(const std::vector<std::string>& overrides) {
  const LoadedConfig config = load_config(std::string(DELTA_SOURCE_DIR) + "/data/paper.json", overrides);
  CountingSink sink;
  const long before = g_allocations.load();
  const RunOutcome outcome = simulate(config.scenario, &sink);
  const long after = g_allocations.load();
  EXPECT_TRUE(outcome.ok) << outcome.error;
  return after - before;
}

TEST(Allocation, TheControlLoopDoesNotAllocate) {
  for (const std::string plant : {"\"rigid\"", "\"lumped\""}) {
    for (const std::string method : {"\"rk4\"", "\"dopri5\""}) {
      const std::vector<std::string> common{"plant.model=" + plant, "plant.integrator.method=" + method};
      std::vector<std::string> short_run = common, long_run = common;
      short_run.push_back("duration=0.1");
      long_run.push_back("duration=2");
      EXPECT_EQ(allocations_during_run(short_run), 0) << plant << " " << method;
      EXPECT_EQ(allocations_during_run(long_run), 0) << plant << " " << method;
    }
  }
#ifdef DELTA_HAVE_MUJOCO
  // MuJoCo allocates its model and data once; its steps allocate nothing.
  EXPECT_EQ(allocations_during_run({"plant.model=\"mujoco\"", "duration=0.1"}),
            allocations_during_run({"plant.model=\"mujoco\"", "duration=1"}));
#endif
  // The counter is live: loading a config allocates.
  const long before = g_allocations.load();
  load_config(std::string(DELTA_SOURCE_DIR) + "/data/paper.json");
  EXPECT_GT(g_allocations.load(), before);
  // Noisy sensors with a differenced velocity too.
  EXPECT_EQ(allocations_during_run({"duration=1", "sensors.theta_noise_std=1e-5", "sensors.velocity=\"difference\""}), 0);
}

TEST(Allocation, AWorkspacePointDoesNotAllocateInReachOrOutOfIt) {
  const LoadedConfig config = load_config(std::string(DELTA_SOURCE_DIR) + "/data/paper.json", {"plant.actuator.torque_limit=2"});
  long reachable = 0;
  const long before = g_allocations.load();
  for (double x = 0.0; x <= 0.4; x += 0.02) {
    for (double y = -0.3; y <= 0.3; y += 0.05) reachable += workspace_point(config, Eigen::Vector3d(x, y, 0.01)).reachable;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(reachable, 20);
  EXPECT_LT(reachable, 21 * 13 - 20);
}

// A log of `samples` rows at 1 kHz with the columns identify reads (smooth joint motions and their
// exact derivatives, a torque that is not any model's: the fit is meaningless, the work real).
std::filesystem::path synthetic_log(const std::filesystem::path& file, long samples) {
  std::filesystem::remove(file);
  CsvWriter out(file, {"t", "theta1", "theta2", "theta3", "dtheta1", "dtheta2", "dtheta3", "ddtheta1", "ddtheta2",
                       "ddtheta3", "tau1", "tau2", "tau3"});
  for (long k = 0; k < samples; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    double values[13] = {t};
    for (int j = 0; j < 3; ++j) {
      const double w = 2 * M_PI * (0.5 + 0.3 * j);
      values[1 + j] = 0.3 + 0.2 * std::sin(w * t);
      values[4 + j] = 0.2 * w * std::cos(w * t);
      values[7 + j] = -0.2 * w * w * std::sin(w * t);
      values[10 + j] = 0.05 * std::sin(w * t + 1) + 0.01 * std::cos(3 * w * t);
    }
    out.write_row(values, 13);
  }
  out.close();
  return file;
}

// The most heap identify holds at once, beyond what was live before it.
long identify_peak_bytes(const std::filesystem::path& log) {
  IdentifyRequest request;
  request.log = log;
  request.default_mechanism = true;
  g_peak_bytes.store(g_live_bytes.load());
  const long before = g_live_bytes.load();
  const IdentifyOutcome outcome = run_identification(request);
  EXPECT_EQ(outcome.result.samples, outcome.report["samples"].get<long>());
  return g_peak_bytes.load() - before;
}

TEST(Allocation, IdentifyMemoryDoesNotGrowWithTheLog) {
  // Least squares streams the log: the heap it needs is the same for 10^5 and 10^6 samples.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "delta_sim_allocation_identify";
  std::filesystem::create_directories(dir);
  const std::filesystem::path small = synthetic_log(dir / "small.csv", 100000);
  const std::filesystem::path large = synthetic_log(dir / "large.csv", 1000000);
  const long at_small = identify_peak_bytes(small);
  const long at_large = identify_peak_bytes(large);
  std::printf("identify peak heap: %.2f MB at 1e5 samples, %.2f MB at 1e6\n", static_cast<double>(at_small) / 1e6,
              static_cast<double>(at_large) / 1e6);
  // Spilled to its temporary file, the spool reads back through a 1 MiB buffer.
  EXPECT_LT(at_large, at_small + (2L << 20)) << "grows with the log";
  EXPECT_LT(at_large, 40L << 20);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace delta
