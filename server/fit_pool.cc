#include "server/fit_pool.h"

#ifdef __linux__
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <thread>

namespace motiondb {

namespace {

// Sets the calling thread's CPU priority. Unprivileged threads may lower
// their own, so this normally succeeds; if not, it says so on stderr (once
// per process) and the thread keeps the priority it has.
void SetFitThreadPriority(FitPriority priority) {
#ifdef __linux__
  int error = 0;
  if (priority == FitPriority::kIdle) {
    sched_param param{};
    param.sched_priority = 0;
    error = pthread_setschedparam(pthread_self(), SCHED_IDLE, &param);
  } else if (priority == FitPriority::kLow) {
    // On Linux a thread id names just that thread, not the process.
    const id_t tid = static_cast<id_t>(syscall(SYS_gettid));
    if (setpriority(PRIO_PROCESS, tid, 19) != 0) error = errno;
  }
  if (error != 0) {
    static std::once_flag logged;
    std::call_once(logged, [&] {
      std::fprintf(stderr,
                   "motiondb-server: cannot lower the fit threads to priority "
                   "'%s' (%s); fits run at normal priority\n",
                   FitPriorityName(priority), std::strerror(error));
    });
  }
#else
  (void)priority;
#endif
}

}  // namespace

bool ParseFitPriority(const std::string& text, FitPriority* priority) {
  for (FitPriority p : {FitPriority::kIdle, FitPriority::kLow, FitPriority::kNormal}) {
    if (text == FitPriorityName(p)) {
      *priority = p;
      return true;
    }
  }
  return false;
}

const char* FitPriorityName(FitPriority priority) {
  switch (priority) {
    case FitPriority::kIdle: return "idle";
    case FitPriority::kLow: return "low";
    case FitPriority::kNormal: return "normal";
  }
  return "normal";
}

int DefaultFitWorkers() {
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()) - 1);
}

FitPool::FitPool(int threads, FitPriority priority) {
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this, priority] { Loop(priority); });
  std::unique_lock<std::mutex> lock(mu_);
  started_cv_.wait(lock, [&] { return started_ == static_cast<int>(threads_.size()); });
}

FitPool::~FitPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  work_cv_.notify_all();
  for (std::thread& t : threads_) t.join();
}

struct FitPool::Job {
  const std::function<Status()>* fit = nullptr;
  Status status;             // guarded by mu_
  std::exception_ptr error;  // guarded by mu_
  bool done = false;         // guarded by mu_
};

Status FitPool::Run(const std::function<Status()>& fit) {
  Job job;
  job.fit = &fit;
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(&job);
  }
  work_cv_.notify_one();
  std::unique_lock<std::mutex> lock(mu_);
  done_cv_.wait(lock, [&] { return job.done; });
  if (job.error) std::rethrow_exception(std::move(job.error));
  return std::move(job.status);
}

void FitPool::Loop(FitPriority priority) {
  SetFitThreadPriority(priority);
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++started_;
  }
  started_cv_.notify_all();
  for (;;) {
    Job* job = nullptr;
    {
      std::unique_lock<std::mutex> lock(mu_);
      work_cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, nothing left
      job = queue_.front();
      queue_.pop_front();
    }
    Status status;
    std::exception_ptr error;
    try {
      status = (*job->fit)();
    } catch (...) {
      error = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      job->status = std::move(status);
      job->error = std::move(error);
      job->done = true;  // the caller may return (and free *job) from here on
    }
    done_cv_.notify_all();
  }
}

}  // namespace motiondb
