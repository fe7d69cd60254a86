#include "delta/io/threads.hpp"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <sstream>
#include <mutex>
#include <system_error>

#include "delta/io/interrupt.hpp"

namespace delta {

std::optional<double> cgroup_cpu_limit(const std::string& cpu_max) {
  std::istringstream in(cpu_max);
  std::string quota;
  double period = 0;
  if (!(in >> quota) || quota == "max") return std::nullopt;
  if (!(in >> period)) period = 100000;  // the kernel's default period
  char* end = nullptr;
  const double microseconds = std::strtod(quota.c_str(), &end);
  if (end == quota.c_str() || *end != '\0' || !(microseconds > 0) || !(period > 0)) return std::nullopt;
  return microseconds / period;
}

namespace {

std::string first_line(const std::string& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line;
}

// The tightest CPU quota on this process's cgroup and its ancestors (cgroup v2 cpu.max, else v1
// cpu.cfs_quota_us / cpu.cfs_period_us), in CPUs; nullopt when there is none or it cannot be read.
std::optional<double> cgroup_quota() {
  std::optional<double> tightest;
  const auto take = [&](std::optional<double> limit) {
    if (limit && (!tightest || *limit < *tightest)) tightest = limit;
  };
  std::ifstream membership("/proc/self/cgroup");
  for (std::string line; std::getline(membership, line);) {
    if (line.rfind("0::", 0) == 0) {  // v2: walk from the process's group up to the root
      for (std::string path = line.substr(3);; path = path.substr(0, path.rfind('/'))) {
        take(cgroup_cpu_limit(first_line("/sys/fs/cgroup" + path + "/cpu.max")));
        if (path.empty() || path == "/") break;
      }
    }
  }
  const std::string v1_quota = first_line("/sys/fs/cgroup/cpu/cpu.cfs_quota_us");
  const std::string v1_period = first_line("/sys/fs/cgroup/cpu/cpu.cfs_period_us");
  if (!v1_quota.empty() && v1_quota != "-1") take(cgroup_cpu_limit(v1_quota + " " + v1_period));
  return tightest;
}

}  // namespace

int jobs_for(int affinity_cpus, std::optional<double> quota_cpus) {
  int jobs = std::max(affinity_cpus, 1);
  if (quota_cpus) jobs = std::min(jobs, std::max(1, static_cast<int>(std::ceil(*quota_cpus - 1e-9))));
  return std::min(jobs, kMaxThreads);
}

int default_jobs() {
  int cpus = 0;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) cpus = CPU_COUNT(&set);
  if (cpus <= 0) cpus = static_cast<int>(std::thread::hardware_concurrency());
  return jobs_for(cpus, cgroup_quota());
}

int worker_count(int requested, std::size_t work_items) {
  const int wanted = requested > 0 ? requested : default_jobs();
  const std::size_t cap = std::min<std::size_t>(static_cast<std::size_t>(kMaxThreads), std::max<std::size_t>(work_items, 1));
  return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(wanted), cap));
}

int start_threads(std::vector<std::thread>& threads, int count, const std::function<void(int)>& body) {
  for (int t = 0; t < count; ++t) {
    try {
      threads.emplace_back(body, t);
    } catch (const std::system_error& error) {
      std::fprintf(stderr, "delta-sim: could start only %d of %d worker threads (%s); going on with %d\n", t, count,
                   error.code().message().c_str(), t);
      return t;
    }
  }
  return count;
}

void parallel_for(std::size_t n, int jobs, const std::function<void(std::size_t)>& body, const ParallelOptions& options) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr first_error;
  std::mutex error_mutex;
  const auto stopped = [&] {
    if (failed.load()) return true;
    return options.stop ? options.stop() : interrupt_flag().load() != 0;
  };
  // A worker: takes items until none is left or the taking stops; an exception is kept, not let go.
  const auto work = [&] {
    try {
      for (std::size_t i = next++; i < n && !stopped(); i = next++) body(i);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (!first_error) first_error = std::current_exception();
      failed = true;
    }
  };
  const int threads_wanted = worker_count(jobs, n);
  std::vector<std::thread> threads;
  std::atomic<int> running{0};
  std::atomic<bool> finished{false};
  if (options.monitor) {
    running = threads_wanted;
    const int started = start_threads(threads, threads_wanted, [&](int) {
      work();
      if (--running == 0) finished = true;
    });
    if (started == 0) {
      running = 0;
      work();  // no worker: the caller works, then the monitor sees the end
      finished = true;
    } else if (running.fetch_sub(threads_wanted - started) == threads_wanted - started) {
      finished = true;  // the started ones ended before the count was corrected
    }
    try {
      options.monitor(finished);
    } catch (...) {  // the workers stop taking items; they end before the exception leaves
      failed = true;
      for (std::thread& thread : threads) thread.join();
      throw;
    }
  } else {
    start_threads(threads, threads_wanted - 1, [&](int) { work(); });
    work();
  }
  for (std::thread& thread : threads) thread.join();
  if (first_error) std::rethrow_exception(first_error);
}

}  // namespace delta
