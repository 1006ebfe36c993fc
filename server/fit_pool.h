// Threads that run ingest fits at a CPU priority of their own, so queries
// on gRPC threads preempt a fit at once (server-internal).
#ifndef MOTIONDB_SERVER_FIT_POOL_H_
#define MOTIONDB_SERVER_FIT_POOL_H_

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/base/status.h"

namespace motiondb {

// CPU priority of the threads that fit ingested motions (Linux only;
// elsewhere they always run at normal priority).
enum class FitPriority {
  kIdle,    // SCHED_IDLE: runs only when no normal thread (a query) wants the CPU
  kLow,     // nice 19
  kNormal,  // the server's own priority
};

// "idle", "low" or "normal"; false for anything else.
bool ParseFitPriority(const std::string& text, FitPriority* priority);
const char* FitPriorityName(FitPriority priority);

// Fit threads when none are asked for: hardware threads - 1, >= 1.
int DefaultFitWorkers();

// The service takes a fit permit before Run, so there are never more fits
// than threads.
class FitPool {
 public:
  // Returns once every thread has set its priority.
  FitPool(int threads, FitPriority priority);
  // Finishes the queued fits, then joins the threads.
  ~FitPool();
  FitPool(const FitPool&) = delete;
  FitPool& operator=(const FitPool&) = delete;

  // Runs `fit` on a pool thread and returns its Status once it is done (so
  // `fit` may use the caller's locals); an exception it throws is rethrown.
  Status Run(const std::function<Status()>& fit);

 private:
  struct Job;  // one Run call's fit and result, on the caller's stack
  void Loop(FitPriority priority);

  // Everything a fit hands back passes through mu_, so ThreadSanitizer sees
  // the hand-over (std::future's exception_ptr refcount lives inside the
  // uninstrumented libstdc++, where it cannot).
  std::mutex mu_;
  std::condition_variable work_cv_;
  std::condition_variable done_cv_;
  std::condition_variable started_cv_;
  std::deque<Job*> queue_;  // guarded by mu_
  int started_ = 0;                                 // guarded by mu_
  bool stopping_ = false;                           // guarded by mu_
  std::vector<std::thread> threads_;
};

}  // namespace motiondb

#endif  // MOTIONDB_SERVER_FIT_POOL_H_
