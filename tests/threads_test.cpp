// parallel_for (io/threads.hpp): every item once, and a worker's exception carried to the caller,
// never std::terminate. No sleeps: the workers are held by a latch where an order matters.
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "delta/errors.hpp"
#include "delta/io/threads.hpp"

namespace delta {
namespace {

TEST(ParallelFor, RunsEveryItemOnceOnEveryCountOfThreads) {
  for (const int jobs : {1, 2, 3, 8}) {
    std::vector<std::atomic<int>> seen(1000);
    parallel_for(seen.size(), jobs, [&](std::size_t i) { ++seen[i]; });
    for (std::size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i].load(), 1) << "item " << i << " with " << jobs << " threads";
  }
  parallel_for(0, 4, [](std::size_t) { FAIL() << "no item to run"; });
}

TEST(ParallelFor, AWorkersExceptionReachesTheCallerAndStopsTheTaking) {
  // Item 3 throws (on whichever thread takes it); the caller gets that exception, with its type
  // and message, after every thread ended; items taken after the throw are not run.
  for (const int jobs : {1, 2, 4}) {
    std::atomic<std::size_t> ran{0};
    try {
      parallel_for(100000, jobs, [&](std::size_t i) {
        if (i == 3) throw InputError("trajectory: t = 0.49 s: out of reach of arm 1");
        ++ran;
      });
      FAIL() << "no exception with " << jobs << " threads";
    } catch (const InputError& error) {
      EXPECT_STREQ(error.what(), "trajectory: t = 0.49 s: out of reach of arm 1");
    }
    EXPECT_LT(ran.load(), 100000u - 1) << jobs << " threads went on after the failure";
  }
}

TEST(ParallelFor, TwoWorkersThatThrowGiveOneException) {
  // Both workers throw at once (each holds an item until the other has one too): the caller gets
  // one of them, whole; the other is dropped, not std::terminate.
  std::mutex mutex;
  std::condition_variable both;
  int holding = 0;
  try {
    parallel_for(2, 2, [&](std::size_t i) {
      std::unique_lock<std::mutex> lock(mutex);
      ++holding;
      both.notify_all();
      both.wait(lock, [&] { return holding == 2; });
      throw std::runtime_error("worker " + std::to_string(i));
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& error) {
    const std::string what = error.what();
    EXPECT_TRUE(what == "worker 0" || what == "worker 1") << what;
  }
}

TEST(ParallelFor, StopEndsTheTakingOfItems) {
  std::atomic<std::size_t> ran{0};
  ParallelOptions options;
  options.stop = [&] { return ran.load() >= 10; };
  parallel_for(1000, 1, [&](std::size_t) { ++ran; }, options);
  EXPECT_EQ(ran.load(), 10u);
}

TEST(ParallelFor, AMonitorWatchesUntilTheWorkersEnd) {
  // The caller runs the monitor while `jobs` workers take the items; it sees `finished` become
  // true only once every item ran, and a worker's exception still reaches the caller.
  std::atomic<std::size_t> ran{0};
  std::size_t seen_at_end = 0;
  ParallelOptions options;
  options.monitor = [&](const std::atomic<bool>& finished) {
    while (!finished.load()) std::this_thread::yield();
    seen_at_end = ran.load();
  };
  parallel_for(500, 2, [&](std::size_t) { ++ran; }, options);
  EXPECT_EQ(seen_at_end, 500u);
  options.monitor = [&](const std::atomic<bool>& finished) {
    while (!finished.load()) std::this_thread::yield();
  };
  EXPECT_THROW(parallel_for(500, 2, [&](std::size_t i) { if (i == 250) throw RunError("diverged"); }, options), RunError);
}

}  // namespace
}  // namespace delta
