// load_bench's settings and clock, shared by its files.
#ifndef MOTIONDB_BENCH_LOAD_FLAGS_H_
#define MOTIONDB_BENCH_LOAD_FLAGS_H_

#include <chrono>
#include <cstdint>
#include <string>

namespace motiondb {
namespace bench {
namespace load {

using Clock = std::chrono::steady_clock;

inline double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Flags {
  double seconds = 60;
  double warmup = 2;
  int ingest_streams = 8;
  int query_clients = 32;
  int k = 10;
  int64_t prepopulate = 100000;  // stored segments before the run
  int segments = 10;             // per pre-populated motion
  int prepopulate_satellites = 16;
  std::string db;
  std::string server_bin;
  int server_threads = 0;  // --threads of the server; 0 = its default
  std::string fit_priority;  // --fit-priority of the server; empty = its default
  double clip_seconds = 4;  // length of each ingested synthetic BVH
  uint64_t seed = 1;
  // "motion": by stored motion + segment (features from memory, then the
  // index search); "features": the same segments' feature vectors sent as
  // the query, to separate the two costs; "none": a Query without a target,
  // which the server answers INVALID_ARGUMENT before any work, so the run
  // measures the floor of a Query call here (gRPC, kernel, this bench).
  std::string query_by = "motion";
  // Aggregate target over all query clients, queries/s; 0 = closed loop.
  double rate = 10000;
  // Per query client, open loop only. wrk2 keeps one request in flight per
  // connection; 16 x 32 clients already queue ~50 ms of the server's work.
  int max_outstanding = 16;
  // Connections the query clients share round-robin; 0 = one per client.
  int connections = 0;
  // Queries per call: 1 = unary Query; more = one QueryBatch call carrying
  // that many (rate, QPS and errors still count queries; latency is per call).
  int batch = 1;
};

}  // namespace load
}  // namespace bench
}  // namespace motiondb

#endif  // MOTIONDB_BENCH_LOAD_FLAGS_H_
