#include "delta/io/threads.hpp"

#include <algorithm>
#include <cstdio>
#include <system_error>

namespace delta {

int default_jobs() {
  const unsigned cores = std::thread::hardware_concurrency();
  return cores == 0 ? 1 : static_cast<int>(std::min<unsigned>(cores, kMaxThreads));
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

}  // namespace delta
