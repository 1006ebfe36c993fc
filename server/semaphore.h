// CountingSemaphore: bounds how many callers hold a permit at once (used to
// cap concurrent fits so N uploads do not oversubscribe the CPU).
#ifndef MOTIONDB_SERVER_SEMAPHORE_H_
#define MOTIONDB_SERVER_SEMAPHORE_H_

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>

namespace motiondb {

class CountingSemaphore {
 public:
  // `permits` < 1 is treated as 1.
  explicit CountingSemaphore(int permits) : available_(permits < 1 ? 1 : permits) {}
  CountingSemaphore(const CountingSemaphore&) = delete;
  CountingSemaphore& operator=(const CountingSemaphore&) = delete;

  // Blocks until a permit is free and takes it (returns true), or returns
  // false without a permit once `give_up()` is true; `give_up` is polled
  // every `poll` while waiting.
  bool Acquire(const std::function<bool()>& give_up,
               std::chrono::milliseconds poll = std::chrono::milliseconds(20)) {
    std::unique_lock<std::mutex> lock(mu_);
    while (available_ == 0) {
      if (give_up && give_up()) return false;
      cv_.wait_for(lock, poll);
    }
    --available_;
    return true;
  }

  // Takes a permit if one is free right now.
  bool TryAcquire() {
    std::lock_guard<std::mutex> lock(mu_);
    if (available_ == 0) return false;
    --available_;
    return true;
  }

  // Returns a permit taken by Acquire/TryAcquire.
  void Release() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++available_;
    }
    cv_.notify_one();
  }

  int available() const {
    std::lock_guard<std::mutex> lock(mu_);
    return available_;
  }

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  int available_;
};

// Holds one permit of a CountingSemaphore for its lifetime.
class SemaphorePermit {
 public:
  SemaphorePermit() = default;
  explicit SemaphorePermit(CountingSemaphore* sem) : sem_(sem) {}
  ~SemaphorePermit() {
    if (sem_ != nullptr) sem_->Release();
  }
  SemaphorePermit(const SemaphorePermit&) = delete;
  SemaphorePermit& operator=(const SemaphorePermit&) = delete;

 private:
  CountingSemaphore* sem_ = nullptr;
};

}  // namespace motiondb

#endif  // MOTIONDB_SERVER_SEMAPHORE_H_
