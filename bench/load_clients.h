// load_bench's gRPC clients: query clients (closed loop, or one open-loop
// dispatcher for all) and ingest streams, and what they measure.
#ifndef MOTIONDB_BENCH_LOAD_CLIENTS_H_
#define MOTIONDB_BENCH_LOAD_CLIENTS_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "bench/load_flags.h"

namespace motiondb {
namespace bench {
namespace load {

// A channel to 127.0.0.1:port with a connection of its own.
std::shared_ptr<grpc::Channel> NewChannel(int port);

struct Target {
  std::string motion;
  int segments = 0;
  std::vector<std::vector<float>> features;  // --query-by features only
};

struct Errors {
  std::mutex mu;
  int64_t count = 0;
  std::vector<std::string> first;  // up to 10 messages
  void Add(const std::string& what) {
    std::lock_guard<std::mutex> lock(mu);
    ++count;
    if (first.size() < 10) first.push_back(what);
  }
};

// The measured window, fixed before any client starts so that every thread
// and completion callback classifies a time point without synchronising.
struct Window {
  Clock::time_point start;
  Clock::time_point end;
  int full_seconds = 0;
  // OK replies completed in each full second of the window.
  std::unique_ptr<std::atomic<int64_t>[]> per_second;

  Window(Clock::time_point s, double seconds)
      : start(s),
        end(s + std::chrono::duration_cast<Clock::duration>(
                    std::chrono::duration<double>(seconds))),
        full_seconds(static_cast<int>(seconds)),
        per_second(new std::atomic<int64_t>[static_cast<size_t>(full_seconds) + 1]) {
    for (int i = 0; i <= full_seconds; ++i) per_second[i].store(0);
  }
  bool Contains(Clock::time_point t) const { return t >= start && t < end; }
  void CountOk(Clock::time_point done, int64_t queries = 1) {
    const auto second = std::chrono::duration_cast<std::chrono::seconds>(done - start).count();
    if (second >= 0 && second < full_seconds) per_second[second].fetch_add(queries);
  }
};

struct Shared {
  explicit Shared(Window w) : window(std::move(w)) {}
  Window window;
  std::atomic<bool> stop{false};
  Errors errors;
};

// What one query client measured. Open-loop completion callbacks of one
// client run on several gRPC threads, hence the mutex.
// Counts are of queries (a batch call carries --batch of them); latencies
// are of calls.
struct QueryStats {
  std::mutex mu;
  std::vector<double> latencies_us;  // calls whose every query was answered
  int64_t ok_in_window = 0;          // OK queries completed inside the window
  int64_t sent = 0;                  // open loop: scheduled inside the window and sent
  int64_t dropped = 0;               // open loop: scheduled inside, not sent
  int64_t errors = 0;
  int64_t short_replies = 0;  // fewer than k hits
};

struct IngestCounters {
  std::atomic<int64_t> ok{0};
  std::atomic<int64_t> segments{0};
  std::atomic<int64_t> bytes{0};
};

// Closed loop (--rate 0): blocking unary Query calls, one after another.
// A reply counts when it completes inside the window.
void ClosedLoopClient(int id, std::shared_ptr<grpc::Channel> channel, const Flags& flags,
                      const std::vector<Target>& targets, Shared* shared, QueryStats* stats);

// Open loop: each client sends flags.rate / flags.query_clients queries per
// second on a fixed schedule from schedule_start (random phase) over its own
// channel, with the callback API so that up to flags.max_outstanding can be
// in flight. One dispatcher thread sends for every client (see
// load_clients.cc). Latency runs from the scheduled send time. Returns when
// every sent query finished.
void OpenLoopDispatcher(const std::vector<std::shared_ptr<grpc::Channel>>& channels,
                        const Flags& flags, const std::vector<Target>& targets,
                        Clock::time_point schedule_start, Shared* shared,
                        std::vector<QueryStats>* all_stats);

// One ingest stream: synthetic BVH files uploaded one after another until
// shared->stop.
void IngestStream(int id, int port, const Flags& flags, Shared* shared,
                  IngestCounters* counters);

}  // namespace load
}  // namespace bench
}  // namespace motiondb

#endif  // MOTIONDB_BENCH_LOAD_CLIENTS_H_
