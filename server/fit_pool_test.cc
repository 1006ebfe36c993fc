// FitPool with threads of its own and no gRPC: many callers at once, each
// getting its own fit's Status; fits never run on more threads than the
// pool has; exceptions reach their caller; one idle thread serves a
// queue. Run under ThreadSanitizer too (scripts/sanitize.sh tsan).
#include "server/fit_pool.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace motiondb {
namespace {

TEST(FitPoolConcurrencyTest, ManyCallersEachGetTheirOwnResult) {
  constexpr int kThreads = 3;
  constexpr int kCallers = 8;
  constexpr int kFitsPerCaller = 40;
  FitPool pool(kThreads, FitPriority::kNormal);
  std::atomic<int> running{0};
  std::atomic<int> most_running{0};
  std::vector<int> sums(kCallers, 0);  // each written by its caller's fits only
  std::vector<int> wrong(kCallers, 0);
  std::vector<std::thread> callers;
  for (int c = 0; c < kCallers; ++c) {
    callers.emplace_back([&, c] {
      for (int i = 0; i < kFitsPerCaller; ++i) {
        // The fit writes the caller's locals: Run must order that write
        // before it returns (the pool's contract).
        int local = 0;
        Status st = pool.Run([&] {
          const int now = running.fetch_add(1) + 1;
          int seen = most_running.load();
          while (now > seen && !most_running.compare_exchange_weak(seen, now)) {
          }
          local = c * 1000 + i;
          running.fetch_sub(1);
          return (i % 5 == 0) ? Status::InvalidArgument("fit " + std::to_string(i))
                              : Status::OK();
        });
        if (local != c * 1000 + i) ++wrong[c];
        if ((i % 5 == 0) != (st.code() == Status::Code::kInvalidArgument)) ++wrong[c];
        if (i % 5 == 0 && st.message() != "fit " + std::to_string(i)) ++wrong[c];
        sums[c] += local;
      }
    });
  }
  for (std::thread& t : callers) t.join();
  for (int c = 0; c < kCallers; ++c) {
    EXPECT_EQ(wrong[c], 0) << "caller " << c;
    EXPECT_EQ(sums[c], c * 1000 * kFitsPerCaller + kFitsPerCaller * (kFitsPerCaller - 1) / 2);
  }
  EXPECT_GE(most_running.load(), 1);
  EXPECT_LE(most_running.load(), kThreads);
}

TEST(FitPoolConcurrencyTest, AnExceptionReachesItsCallerOnly) {
  FitPool pool(2, FitPriority::kNormal);
  std::atomic<int> thrown{0}, fine{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c) {
    callers.emplace_back([&, c] {
      for (int i = 0; i < 20; ++i) {
        try {
          Status st = pool.Run([&]() -> Status {
            if ((c + i) % 3 == 0) throw std::runtime_error("bad fit");
            return Status::OK();
          });
          if (st.ok()) fine.fetch_add(1);
        } catch (const std::runtime_error& e) {
          if (std::string(e.what()) == "bad fit") thrown.fetch_add(1);
        }
      }
    });
  }
  for (std::thread& t : callers) t.join();
  int expected_throws = 0;
  for (int c = 0; c < 4; ++c)
    for (int i = 0; i < 20; ++i) expected_throws += (c + i) % 3 == 0;
  EXPECT_EQ(thrown.load(), expected_throws);
  EXPECT_EQ(fine.load(), 80 - expected_throws);
}

// One idle-priority thread serves callers queued at once, in turn.
TEST(FitPoolConcurrencyTest, OneIdleThreadServesQueuedCallers) {
  std::atomic<int> done{0};
  std::vector<std::thread> callers;
  {
    FitPool pool(1, FitPriority::kIdle);
    std::atomic<int> started{0};
    for (int c = 0; c < 4; ++c) {
      callers.emplace_back([&] {
        started.fetch_add(1);
        Status st = pool.Run([&] {
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
          return Status::OK();
        });
        if (st.ok()) done.fetch_add(1);
      });
    }
    while (started.load() < 4) std::this_thread::yield();
    for (std::thread& t : callers) t.join();
  }
  EXPECT_EQ(done.load(), 4);
}

}  // namespace
}  // namespace motiondb
