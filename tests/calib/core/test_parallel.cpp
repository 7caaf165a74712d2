#include "calib/core/parallel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace spancal {
namespace {

TEST(Parallel, WorkerCountIsBoundedByJobsAndAtLeastOne) {
  EXPECT_EQ(workerCount(4, 2), 2);
  EXPECT_EQ(workerCount(4, 0), 1);
  EXPECT_EQ(workerCount(-3, 10),
            std::max(1, static_cast<int>(std::thread::hardware_concurrency())));
  EXPECT_EQ(workerCount(3, 10), 3);
}

TEST(Parallel, EveryJobRunsOnceAndResultsEqualTheLoop) {
  const std::size_t n = 257;
  std::vector<double> serial(n), threaded(n);
  const auto job = [](std::size_t i) {
    double s = 0;
    for (std::size_t k = 1; k <= 2000 + i; ++k) s += std::sin(static_cast<double>(k * i));
    return s;
  };
  for (std::size_t i = 0; i < n; ++i) serial[i] = job(i);
  std::vector<std::atomic<int>> calls(n);
  std::mutex m;
  std::set<std::thread::id> ids;
  parallelFor(n, 4, [&](std::size_t i) {
    threaded[i] = job(i);
    ++calls[i];
    const std::lock_guard<std::mutex> lock(m);
    ids.insert(std::this_thread::get_id());
  });
  EXPECT_EQ(serial, threaded);  // bit-identical: each slot is computed by the same code
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(calls[i].load(), 1) << "job " << i;
  EXPECT_GE(ids.size(), 1U);
  EXPECT_LE(ids.size(), 4U);
}

TEST(Parallel, LowestThrowingJobIsRethrownAfterEveryJobRan) {
  std::atomic<int> ran{0};
  try {
    parallelFor(50, 3, [&](std::size_t i) {
      ++ran;
      if (i == 31 || i == 7 || i == 44) throw std::runtime_error("job " + std::to_string(i));
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "job 7");
  }
  EXPECT_EQ(ran.load(), 50);
}

TEST(Parallel, SingleThreadRunsOnTheCaller) {
  const auto caller = std::this_thread::get_id();
  parallelFor(5, 1, [&](std::size_t) { EXPECT_EQ(std::this_thread::get_id(), caller); });
  parallelFor(0, 4, [&](std::size_t) { FAIL() << "no job to run"; });
}

}  // namespace
}  // namespace spancal
