#pragma once
// Worker threads for the parallel commands (sweep, workspace): how many, and starting them so that
// a refused thread (a memory or process limit) is a message, not std::terminate.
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

}  // namespace delta
