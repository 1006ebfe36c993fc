// OpenReporter: what the server says while MotionStore::Open runs. It turns
// the store's progress reports into startup lines ("opening: indexing 2000
// of 10000 motions, 1.2 s") and into the message every RPC fails with
// meanwhile ("opening the store: indexing 2000 of 10000 motions").
#ifndef MOTIONDB_SERVER_OPEN_PROGRESS_H_
#define MOTIONDB_SERVER_OPEN_PROGRESS_H_

#include <chrono>
#include <ostream>
#include <string>

#include "core/base/status.h"
#include "index/motion_store.h"
#include "server/service.h"

namespace motiondb {

// "recomputing the features of 20 of 100 motions", "indexing 5 of 9 motions".
std::string DescribeOpenProgress(const OpenProgress& progress);

class OpenReporter {
 public:
  // Lines go to `out`: each stage's first and last report, and between them
  // at most one per `interval`. `service` (may be null) gets every report.
  OpenReporter(MotionDbService* service, std::ostream* out,
               std::chrono::steady_clock::duration interval);
  OpenReporter(const OpenReporter&) = delete;
  OpenReporter& operator=(const OpenReporter&) = delete;

  // Takes one report of StoreOptions::progress; always OK.
  Status Report(const OpenProgress& progress);

 private:
  MotionDbService* service_;
  std::ostream* out_;
  std::chrono::steady_clock::duration interval_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_line_;
};

}  // namespace motiondb

#endif  // MOTIONDB_SERVER_OPEN_PROGRESS_H_
