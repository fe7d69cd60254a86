// No heap allocation in the control tick or the ODE right-hand side (STYLE.md): the number of
// allocations made by simulate() must not grow with the number of ticks.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "delta/config.hpp"
#include "delta/simulation.hpp"
#include "delta/workspace.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// GCC cannot see that these replace the global pair, and warns about free() on new's memory.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
// The other forms too, so that every new is paired with this delete (valijson allocates with
// the nothrow form; AddressSanitizer reports a mismatch otherwise).
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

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

}  // namespace
}  // namespace delta
