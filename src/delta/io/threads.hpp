#pragma once
// Worker threads for the parallel commands (sweep, workspace): how many, and starting them so that
// a refused thread (a memory or process limit) is a message, not std::terminate.
#include <cstddef>
#include <functional>
#include <thread>
#include <vector>

namespace delta {

/// The most worker threads any command starts, whatever --jobs asks: far above the cores of one
/// machine, far below what a process limit allows.
inline constexpr int kMaxThreads = 256;

/// Worker threads when none are asked for: one per core.
int default_jobs();

/// Threads for `work_items` items when `requested` were asked for (0: default_jobs()): at least 1,
/// at most the items and kMaxThreads.
int worker_count(int requested, std::size_t work_items);

/// Starts `count` threads running body(t), t = 0..count-1, appended to `threads`. A thread the
/// system refuses ends the starting: the ones started keep running (the work must be shared
/// dynamically, not by t), and a line on stderr says how many run and why. Returns how many started.
int start_threads(std::vector<std::thread>& threads, int count, const std::function<void(int)>& body);

}  // namespace delta
