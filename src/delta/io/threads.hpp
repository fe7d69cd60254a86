#pragma once
// Worker threads for the parallel commands (sweep, transparency, workspace, excite): how many, and
// one parallel_for that every pool goes through, so that a refused thread (a memory or process
// limit) is a message and a worker's exception reaches the caller, never std::terminate.
#include <atomic>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace delta {

/// The most worker threads any command starts, whatever --jobs asks: far above the cores of one
/// machine, far below what a process limit allows.
inline constexpr int kMaxThreads = 256;

/// Worker threads when none are asked for: one per CPU this process may run on (its affinity
/// mask: `taskset -c 0`, a Slurm step's allocation), fewer when its cgroup has a CPU quota
/// (a container's or systemd's `cpu.max`: the quota rounded up), at most kMaxThreads.
int default_jobs();

/// The rule of default_jobs, for given counts: min(affinity, ceil(quota)), at least 1.
int jobs_for(int affinity_cpus, std::optional<double> quota_cpus);

/// A cgroup `cpu.max` line ("150000 100000": 1.5 CPUs; "max 100000": none) in CPUs, or nullopt.
std::optional<double> cgroup_cpu_limit(const std::string& cpu_max);

/// Threads for `work_items` items when `requested` were asked for (0: default_jobs()): at least 1,
/// at most the items and kMaxThreads.
int worker_count(int requested, std::size_t work_items);

/// Starts `count` threads running body(t), t = 0..count-1, appended to `threads`. A thread the
/// system refuses ends the starting: the ones started keep running (the work must be shared
/// dynamically, not by t), and a line on stderr says how many run and why. Returns how many started.
int start_threads(std::vector<std::thread>& threads, int count, const std::function<void(int)>& body);

/// How parallel_for shares its items and when it stops taking them.
struct ParallelOptions {
  /// Asked before each item is taken; true stops the taking (the items under way finish).
  /// Empty: stop when SIGINT/SIGTERM arrived (interrupt_flag() != 0); the caller says what was not done.
  std::function<bool()> stop;
  /// When set, the calling thread runs monitor(finished) instead of taking items (a progress
  /// line, a file written now and then) and must return soon after `finished` becomes true: every
  /// worker has ended (the items are done, taking stopped, or one threw). When no worker thread
  /// can be started, the caller takes the items itself and then calls monitor with finished true.
  std::function<void(const std::atomic<bool>& finished)> monitor;
};

/// Runs body(i) for i in [0, n) on worker_count(jobs, n) threads, the caller's among them unless
/// options.monitor is set (then on that many workers beside it). Items are taken in order as threads
/// become free. The first exception a body throws stops the taking of items; parallel_for waits for
/// every thread to end and rethrows that exception in the caller (later ones are dropped).
void parallel_for(std::size_t n, int jobs, const std::function<void(std::size_t)>& body, const ParallelOptions& options = {});

}  // namespace delta
