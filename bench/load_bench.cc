// Load run against the real motiondb-server over loopback gRPC: concurrent
// ingest streams (synthetic BVH from core/synth/synth.h, uploaded as file bytes,
// one after another for the whole run) plus query clients (a random stored
// motion's random segment, random body-part weights, k = 10), for a fixed
// time. Prints query QPS and latency percentiles, ingest throughput, every
// error, and the server's RSS sampled once a second (start/middle/end/max).
//
// Queries run open loop by default (--rate QPS, as wrk2 does): each client
// sends rate/clients queries per second on a fixed schedule (evenly spaced,
// a random phase per client) through the async callback API, so requests
// pile up instead of slowing the sender when the server lags, and a
// query's latency runs from its scheduled send time to its completion (no
// coordinated omission). Latency, errors and drops cover the queries
// scheduled inside the measured window (the ones still in flight at its
// end are waited for, each bounded by its 10 s deadline); achieved QPS and
// its per-second min/max count OK replies completed inside the window. A
// client with --max-outstanding queries in flight skips a slot ("dropped",
// which fails the run like an error). --rate 0 is the closed loop: each
// client waits for its reply before the next query, which measures
// saturation (latency = clients / QPS by Little's law), not latency at a
// given rate.
//
// The server is a separate process (motiondb-server, by default the one
// beside this binary) started on 127.0.0.1 with port 0 and a database that
// is pre-populated first, so the run starts at --prepopulate stored
// segments. Pre-population writes catalog rows directly through
// index/catalog.h (no gRPC, no fit per row): a few synthetic motions are
// fitted for real (--segments per motion, --prepopulate-satellites
// satellites, kept small so 100k segments stay ~1 GB on disk), then stored
// again and again under new names with their segment vectors jittered (2%
// noise per dimension: distinct, clustered query vectors); the whole-motion
// and window vectors (what the server indexes) are the template's, of the
// current layout, so the server's first Open has nothing to recompute. A
// database already holding at least that many segments is reused as is.
//
// Reproduce (Release-like build, nothing else running, numbers in
// bench/README.md):
//   cmake --build build --target load_bench motiondb-server
//   build/load_bench --db /tmp/load.sqlite                # 100k, 8+32, 60 s
//   build/load_bench --db /tmp/load.sqlite --ingest-streams 0 --seconds 20
//   build/load_bench --db /tmp/load.sqlite --rate 0       # closed loop
//   build/load_bench --db /tmp/load.sqlite --batch 32     # QueryBatch calls
// Exit status: 0 when no request failed and none was dropped, 1 otherwise,
// 2 on bad flags.
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <absl/synchronization/mutex.h>
#include <grpcpp/grpcpp.h>

#include "bench/bench_flags.h"
#include "bench/load_clients.h"
#include "bench/load_flags.h"
#include "bench/load_setup.h"
#include "motiondb.grpc.pb.h"

namespace {

using namespace motiondb::bench::load;
using motiondb::Status;
namespace v1 = motiondb::v1;

// Fills *f from argv; -1 to go on, else the exit status.
int ParseLoadFlags(int argc, char** argv, Flags* f) {
  CLI::App app("Load run against the real motiondb-server over loopback gRPC", "load_bench");
  motiondb::bench::ShowDefaults(&app);
  app.add_option("--seconds", f->seconds, "measured seconds")->check(motiondb::bench::Above(0));
  app.add_option("--warmup", f->warmup, "warm-up seconds")->check(motiondb::bench::AtLeast(0));
  app.add_option("--ingest-streams", f->ingest_streams, "concurrent ingest streams")
      ->check(motiondb::bench::AtLeast(0));
  app.add_option("--query-clients", f->query_clients, "query clients")
      ->check(motiondb::bench::Above(0));
  app.add_option("-k", f->k, "hits per query")->check(motiondb::bench::Above(0));
  app.add_option("--prepopulate", f->prepopulate, "stored segments before the run")
      ->check(motiondb::bench::AtLeast(0));
  app.add_option("--segments", f->segments, "segments per pre-populated motion")
      ->check(motiondb::bench::Above(0));
  app.add_option("--prepopulate-satellites", f->prepopulate_satellites,
                 "satellites of the pre-populated fits")
      ->check(motiondb::bench::Above(0));
  app.add_option("--db", f->db, "database (default: a temporary one)");
  app.add_option("--server-bin", f->server_bin, "server binary (default: the one beside this)");
  app.add_option("--server-threads", f->server_threads, "the server's --threads (0: its default)");
  app.add_option("--fit-priority", f->fit_priority, "the server's --fit-priority");
  app.add_option("--clip-seconds", f->clip_seconds, "length of each ingested synthetic BVH")
      ->check(motiondb::bench::AtLeast(1));
  app.add_option("--seed", f->seed, "random seed");
  app.add_option("--query-by", f->query_by, "what a query names")
      ->check(CLI::IsMember({"motion", "features", "none"}));
  app.add_option("--rate", f->rate, "open-loop queries/s over all clients (0: closed loop)")
      ->check(motiondb::bench::AtLeast(0));
  app.add_option("--max-outstanding", f->max_outstanding, "queries in flight per client")
      ->check(motiondb::bench::Above(0));
  app.add_option("--connections", f->connections,
                 "connections the query clients share (0: one per client)")
      ->check(motiondb::bench::AtLeast(0));
  app.add_option("--batch", f->batch,
                 "queries per call: 1 = unary Query, more = QueryBatch")
      ->check(CLI::Range(1, 1024));
  return motiondb::bench::ParseBenchFlags(&app, argc, argv);
}

double Percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  const size_t i = std::min(sorted.size() - 1,
                            static_cast<size_t>(p / 100.0 * static_cast<double>(sorted.size())));
  return sorted[i];
}

// Every stored motion with its segment count, and the stored segments.
bool ListTargets(int port, std::vector<Target>* targets, int64_t* stored_segments) {
  auto stub = v1::MotionDb::NewStub(NewChannel(port));
  v1::ListMotionsRequest req;
  do {
    grpc::ClientContext ctx;
    v1::ListMotionsReply list;
    const grpc::Status ls = stub->ListMotions(&ctx, req, &list);
    if (!ls.ok()) {
      std::fprintf(stderr, "load_bench: ListMotions: %s\n", ls.error_message().c_str());
      return false;
    }
    for (const v1::MotionInfo& m : list.motions()) {
      if (m.segment_count() > 0) targets->push_back({m.name(), m.segment_count(), {}});
      *stored_segments += m.segment_count();
    }
    req.set_page_token(list.next_page_token());
  } while (!req.page_token().empty());
  if (targets->empty()) {
    std::fprintf(stderr, "load_bench: the database holds no motions to query\n");
    return false;
  }
  return true;
}

// --query-by features: 2000 random motions with their stored segment features.
bool FetchFeatures(int port, uint64_t seed, std::vector<Target>* targets) {
  auto stub = v1::MotionDb::NewStub(NewChannel(port));
  std::mt19937_64 rng(seed);
  std::shuffle(targets->begin(), targets->end(), rng);
  targets->resize(std::min<size_t>(targets->size(), 2000));
  for (Target& t : *targets) {
    grpc::ClientContext ctx;
    v1::GetMotionRequest request;
    request.set_motion(t.motion);
    v1::MotionInfo info;
    const grpc::Status gs = stub->GetMotion(&ctx, request, &info);
    if (!gs.ok() || info.segments_size() != t.segments) {
      std::fprintf(stderr, "load_bench: GetMotion %s: %s\n", t.motion.c_str(),
                   gs.error_message().c_str());
      return false;
    }
    for (const v1::SegmentInfo& seg : info.segments())
      t.features.emplace_back(seg.features().begin(), seg.features().end());
  }
  return true;
}

void PrintSetup(const Flags& flags, const std::vector<Target>& targets, int64_t stored_segments) {
  std::printf("%zu motions, %lld segments stored; %d ingest streams + %d query clients, "
              "k=%d, by %s, %.0f s (+%.0f s warm-up), %u CPUs, %d query connections\n",
              targets.size(), static_cast<long long>(stored_segments), flags.ingest_streams,
              flags.query_clients, flags.k, flags.query_by.c_str(), flags.seconds,
              flags.warmup, std::thread::hardware_concurrency(),
              flags.connections > 0 ? flags.connections : flags.query_clients);
  if (flags.batch > 1) {
    std::printf("calls: QueryBatch of %d queries each (rates and QPS count queries, "
                "latency is per call)\n", flags.batch);
  }
  std::fflush(stdout);
  if (flags.rate > 0) {
    std::printf("mode: open loop, target %.0f queries/s over %d clients (%.1f/s each, "
                "fixed schedule, latency from the scheduled send time), at most %d in "
                "flight per client\n",
                flags.rate, flags.query_clients, flags.rate / flags.query_clients,
                flags.max_outstanding);
  } else {
    std::printf("mode: closed loop (--rate 0), %d clients each waiting for its reply\n",
                flags.query_clients);
  }
  std::fflush(stdout);
}

// What the measured window gave, beside the clients' own stats.
struct Measurement {
  double elapsed = 0, drain_seconds = 0, server_cpu = 0, client_cpu = 0;
  std::vector<std::pair<double, int64_t>> rss;  // (seconds, kB)
  int64_t ingested = 0, ingested_segments = 0, ingested_bytes = 0;  // inside the window
  int64_t segments_after_drain = 0;  // ingested once every client stopped
};

double CpuOf(const rusage& r) {
  auto tv = [](const timeval& t) { return t.tv_sec + t.tv_usec * 1e-6; };
  return tv(r.ru_utime) + tv(r.ru_stime);
}

// Starts the ingest streams and query clients, samples the server during
// the window, then stops and joins them.
void RunClients(const Flags& flags, const std::vector<Target>& targets,
                const ServerProcess& server, Clock::time_point schedule_start,
                Shared* shared, std::vector<QueryStats>* query_stats, Measurement* out) {
  const Window& window = shared->window;
  IngestCounters ingest;
  std::vector<std::shared_ptr<grpc::Channel>> query_channels(
      static_cast<size_t>(flags.connections > 0 ? flags.connections : flags.query_clients));
  for (auto& c : query_channels) c = NewChannel(server.port);
  std::vector<std::thread> threads;
  for (int i = 0; i < flags.ingest_streams; ++i)
    threads.emplace_back(IngestStream, i, server.port, std::cref(flags), shared, &ingest);
  if (flags.rate > 0) {
    threads.emplace_back(OpenLoopDispatcher, std::cref(query_channels), std::cref(flags),
                         std::cref(targets), schedule_start, shared, query_stats);
  } else {
    for (int i = 0; i < flags.query_clients; ++i) {
      threads.emplace_back(ClosedLoopClient, i,
                           query_channels[static_cast<size_t>(i) % query_channels.size()],
                           std::cref(flags), std::cref(targets), shared, &(*query_stats)[i]);
    }
  }

  std::this_thread::sleep_until(window.start);
  const auto run_start = Clock::now();
  const double server_cpu0 = CpuSeconds(server.pid);
  rusage self0;
  getrusage(RUSAGE_SELF, &self0);
  while (Clock::now() < window.end) {
    out->rss.emplace_back(Since(run_start), RssKb(server.pid));
    std::this_thread::sleep_until(std::min(window.end, Clock::now() + std::chrono::seconds(1)));
  }
  out->elapsed = Since(run_start);
  out->server_cpu = CpuSeconds(server.pid) - server_cpu0;
  rusage self1;
  getrusage(RUSAGE_SELF, &self1);
  out->client_cpu = CpuOf(self1) - CpuOf(self0);
  out->rss.emplace_back(out->elapsed, RssKb(server.pid));
  out->ingested = ingest.ok.load();
  out->ingested_segments = ingest.segments.load();
  out->ingested_bytes = ingest.bytes.load();
  // Open-loop clients return by themselves once their queries in flight
  // finished (each within its deadline).
  shared->stop = true;
  const auto drain_start = Clock::now();
  for (std::thread& t : threads) t.join();
  out->drain_seconds = Since(drain_start);
  out->segments_after_drain = ingest.segments.load();
}

// The query clients' stats summed.
struct QueryTotals {
  std::vector<double> latencies_us;  // sorted
  int64_t shorts = 0, ok_in_window = 0, sent = 0, dropped = 0, errors = 0;
};

QueryTotals SumQueryStats(std::vector<QueryStats>* query_stats) {
  QueryTotals t;
  for (QueryStats& s : *query_stats) {
    t.latencies_us.insert(t.latencies_us.end(), s.latencies_us.begin(), s.latencies_us.end());
    t.shorts += s.short_replies;
    t.ok_in_window += s.ok_in_window;
    t.sent += s.sent;
    t.dropped += s.dropped;
    t.errors += s.errors;
  }
  std::sort(t.latencies_us.begin(), t.latencies_us.end());
  return t;
}

void PrintQueryReport(const Flags& flags, const Window& window, const QueryTotals& q) {
  const bool open_loop = flags.rate > 0;
  const std::vector<double>& all = q.latencies_us;
  int64_t second_min = 0, second_max = 0;
  for (int i = 0; i < window.full_seconds; ++i) {
    const int64_t n = window.per_second[i].load();
    second_min = i == 0 ? n : std::min(second_min, n);
    second_max = std::max(second_max, n);
  }
  const double window_seconds = std::chrono::duration<double>(window.end - window.start).count();
  std::printf("\n%-28s %12s\n", open_loop ? "query (open loop)" : "query (closed loop)", "");
  if (open_loop) {
    std::printf("%-28s %12.0f\n", "  target rate (queries/s)", flags.rate);
    std::printf("%-28s %12lld\n", "  sent", static_cast<long long>(q.sent));
    std::printf("%-28s %12lld\n", "  dropped (too many queued)", static_cast<long long>(q.dropped));
  }
  std::printf("%-28s %12lld\n", flags.batch > 1 ? "  ok calls" : "  ok replies",
              static_cast<long long>(all.size()));
  std::printf("%-28s %12lld\n", "  errors", static_cast<long long>(q.errors));
  std::printf("%-28s %12.0f\n", "  achieved QPS",
              static_cast<double>(q.ok_in_window) / window_seconds);
  if (window.full_seconds > 0) {
    std::printf("%-28s %5lld / %lld\n", "  QPS per second min / max",
                static_cast<long long>(second_min), static_cast<long long>(second_max));
  }
  std::printf("%-28s %12.3f\n", "  p50 latency (ms)", Percentile(all, 50) / 1000);
  std::printf("%-28s %12.3f\n", "  p90 latency (ms)", Percentile(all, 90) / 1000);
  std::printf("%-28s %12.3f\n", "  p99 latency (ms)", Percentile(all, 99) / 1000);
  std::printf("%-28s %12.3f\n", "  p99.9 latency (ms)", Percentile(all, 99.9) / 1000);
  std::printf("%-28s %12.3f\n", "  max latency (ms)", all.empty() ? 0.0 : all.back() / 1000);
  if (flags.batch > 1) {
    // Every query of a batch is answered when its call is; per query, the
    // call's latency spread over the batch.
    std::printf("%-28s %12.4f\n", "  p50 per query (ms)", Percentile(all, 50) / 1000 / flags.batch);
    std::printf("%-28s %12.4f\n", "  p99 per query (ms)", Percentile(all, 99) / 1000 / flags.batch);
  }
  std::printf("%-28s %12lld\n", "  replies with < k hits", static_cast<long long>(q.shorts));
}

void PrintServerReport(const Flags& flags, const Measurement& m, int64_t end_segments,
                       const QueryTotals& q, const Errors& errors) {
  const double elapsed = m.elapsed;
  std::printf("%-28s %12.1f\n", "  drain after the window (s)", m.drain_seconds);
  std::printf("%-28s %12s\n", "ingest", "");
  std::printf("%-28s %12lld\n", "  motions stored", static_cast<long long>(m.ingested));
  std::printf("%-28s %12.2f\n", "  motions / s", static_cast<double>(m.ingested) / elapsed);
  std::printf("%-28s %12lld\n", "  segments stored", static_cast<long long>(m.ingested_segments));
  std::printf("%-28s %12.1f\n", "  MiB uploaded",
              static_cast<double>(m.ingested_bytes) / (1 << 20));
  std::printf("%-28s %12lld\n", "segments stored at end", static_cast<long long>(end_segments));
  std::printf("%-28s %12.2f\n", "server CPU (cores)", m.server_cpu / elapsed);
  std::printf("%-28s %12.2f\n", "bench client CPU (cores)", m.client_cpu / elapsed);
  if (flags.ingest_streams == 0 && q.ok_in_window > 0) {
    // Without ingest nearly all of it is query work (the floor of a call
    // with --query-by none).
    const double per_query_us = 1e6 / static_cast<double>(q.ok_in_window);
    std::printf("%-28s %12.0f\n", "  server CPU / query (us)", m.server_cpu * per_query_us);
    std::printf("%-28s %12.0f\n", "  bench CPU / query (us)", m.client_cpu * per_query_us);
  }
  const auto& rss = m.rss;
  const size_t mid = rss.size() / 2;
  int64_t max_rss = 0;
  for (const auto& s : rss) max_rss = std::max(max_rss, s.second);
  std::printf("%-28s %12.1f\n", "server RSS start (MiB)", rss.front().second / 1024.0);
  std::printf("%-28s %12.1f\n", "server RSS middle (MiB)", rss[mid].second / 1024.0);
  std::printf("%-28s %12.1f\n", "server RSS end (MiB)", rss.back().second / 1024.0);
  std::printf("%-28s %12.1f\n", "server RSS max (MiB)", max_rss / 1024.0);
  std::printf("%-28s %12lld\n", "errors", static_cast<long long>(errors.count));
  if (flags.rate > 0) std::printf("%-28s %12lld\n", "dropped", static_cast<long long>(q.dropped));
  for (const std::string& e : errors.first) std::printf("  %s\n", e.c_str());
  std::printf("server RSS every second (MiB):");
  for (size_t i = 0; i < rss.size(); ++i) std::printf(" %.0f", rss[i].second / 1024.0);
  std::printf("\n");
}

// Pre-populates, starts the server, runs the window and reports; the exit
// status.
int RunLoad(const Flags& flags) {
  Status st = Prepopulate(flags);
  if (!st.ok()) {
    std::fprintf(stderr, "load_bench: pre-populating %s: %s\n", flags.db.c_str(),
                 st.message().c_str());
    return 1;
  }
  ServerProcess server;
  const auto open_start = Clock::now();
  if (!StartServer(flags, &server)) {
    std::fprintf(stderr, "load_bench: %s did not start\n", flags.server_bin.c_str());
    StopServer(server);
    return 1;
  }
  std::printf("server pid %d on 127.0.0.1:%d (opened the database in %.1f s, %.1f s CPU)\n",
              static_cast<int>(server.pid), server.port, Since(open_start),
              CpuSeconds(server.pid));
  std::vector<Target> targets;
  int64_t stored_segments = 0;
  if (!ListTargets(server.port, &targets, &stored_segments) ||
      (flags.query_by == "features" && !FetchFeatures(server.port, flags.seed, &targets))) {
    StopServer(server);
    return 1;
  }
  PrintSetup(flags, targets, stored_segments);

  const auto schedule_start = Clock::now();
  Shared shared(Window(schedule_start + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(flags.warmup)),
                       flags.seconds));
  std::vector<QueryStats> query_stats(static_cast<size_t>(flags.query_clients));
  Measurement m;
  RunClients(flags, targets, server, schedule_start, &shared, &query_stats, &m);
  // Not the Stats RPC: its integrity_check reads the whole database.
  const int64_t end_segments = stored_segments + m.segments_after_drain;
  StopServer(server);

  const QueryTotals q = SumQueryStats(&query_stats);
  PrintQueryReport(flags, shared.window, q);
  PrintServerReport(flags, m, end_segments, q, shared.errors);
  return shared.errors.count == 0 && q.dropped == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  // As in motiondb-server: Debian's abseil checks every gRPC mutex for
  // deadlock cycles, which would inflate the clients' CPU.
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  Flags flags;
  const int parsed = ParseLoadFlags(argc, argv, &flags);
  if (parsed >= 0) return parsed;
  if (flags.server_bin.empty()) flags.server_bin = DefaultServerBin(argv[0]);
  std::string temp_dir;
  if (flags.db.empty()) {
    char tmpl[] = "/tmp/motiondb_load_XXXXXX";
    if (mkdtemp(tmpl) == nullptr) {
      std::perror("mkdtemp");
      return 1;
    }
    temp_dir = tmpl;
    flags.db = temp_dir + "/load.sqlite";
  }
  signal(SIGPIPE, SIG_IGN);
  const int status = RunLoad(flags);
  if (!temp_dir.empty()) {
    unlink(flags.db.c_str());
    unlink((flags.db + "-wal").c_str());
    unlink((flags.db + "-shm").c_str());
    rmdir(temp_dir.c_str());
  }
  return status;
}
