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
// again and again under new names with their features jittered (2% noise
// per dimension), so the kd-tree sees distinct, clustered points. A
// database already holding at least that many segments is reused as is.
//
// Reproduce (Release-like build, nothing else running, numbers in
// bench/README.md):
//   cmake --build build --target load_bench motiondb-server
//   build/load_bench --db /tmp/load.sqlite                # 100k, 8+32, 60 s
//   build/load_bench --db /tmp/load.sqlite --ingest-streams 0 --seconds 20
//   build/load_bench --db /tmp/load.sqlite --rate 0       # closed loop
// Exit status: 0 when no request failed and none was dropped, 1 otherwise,
// 2 on bad flags.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <absl/synchronization/mutex.h>
#include <grpcpp/grpcpp.h>

#include "core/features/features.h"
#include "core/model/fit.h"
#include "core/io/motion_io.h"
#include "core/synth/synth.h"
#include "index/catalog.h"
#include "motiondb.grpc.pb.h"

namespace {

using Clock = std::chrono::steady_clock;
using motiondb::Status;
namespace v1 = motiondb::v1;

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
};

const char kUsage[] =
    "usage: load_bench [--seconds S] [--warmup S] [--ingest-streams N]\n"
    "                  [--query-clients N] [-k N] [--prepopulate SEGMENTS]\n"
    "                  [--segments N] [--prepopulate-satellites N] [--db PATH]\n"
    "                  [--server-bin PATH] [--server-threads N] [--fit-priority P]\n"
    "                  [--clip-seconds S] [--seed N] [--query-by motion|features|none]\n"
    "                  [--rate QPS] [--max-outstanding N] [--connections N]\n"
    "  defaults: 60 s, 2 s warm-up, 8 ingest streams, 32 query clients, k 10,\n"
    "  100000 segments in motions of 10, 16 satellites, a temporary database,\n"
    "  motiondb-server beside this binary, 4 s clips, open loop at 10000\n"
    "  queries/s over all clients (--rate 0: closed loop), at most 16\n"
    "  queries in flight per client, a connection per query client\n"
    "  (--connections N: the clients share N connections round-robin).\n";

bool ParseFlags(int argc, char** argv, Flags* f) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (i + 1 >= argc) return false;
    const char* v = argv[++i];
    if (a == "--seconds") f->seconds = std::atof(v);
    else if (a == "--warmup") f->warmup = std::atof(v);
    else if (a == "--ingest-streams") f->ingest_streams = std::atoi(v);
    else if (a == "--query-clients") f->query_clients = std::atoi(v);
    else if (a == "-k") f->k = std::atoi(v);
    else if (a == "--prepopulate") f->prepopulate = std::atoll(v);
    else if (a == "--segments") f->segments = std::atoi(v);
    else if (a == "--prepopulate-satellites") f->prepopulate_satellites = std::atoi(v);
    else if (a == "--db") f->db = v;
    else if (a == "--server-bin") f->server_bin = v;
    else if (a == "--server-threads") f->server_threads = std::atoi(v);
    else if (a == "--fit-priority") f->fit_priority = v;
    else if (a == "--clip-seconds") f->clip_seconds = std::atof(v);
    else if (a == "--seed") f->seed = std::strtoull(v, nullptr, 10);
    else if (a == "--query-by") f->query_by = v;
    else if (a == "--rate") f->rate = std::atof(v);
    else if (a == "--max-outstanding") f->max_outstanding = std::atoi(v);
    else if (a == "--connections") f->connections = std::atoi(v);
    else return false;
  }
  return f->seconds > 0 && f->warmup >= 0 && f->ingest_streams >= 0 &&
         f->query_clients >= 1 && f->k >= 1 && f->prepopulate >= 0 &&
         f->segments >= 1 && f->prepopulate_satellites >= 1 &&
         f->clip_seconds >= 1 && (f->query_by == "motion" || f->query_by == "features" ||
                                  f->query_by == "none") &&
         f->rate >= 0 && f->max_outstanding >= 1 && f->connections >= 0;
}

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// --- pre-population ----------------------------------------------------------

// A fitted synthetic motion with `segments` equal segments.
Status FitTemplate(const std::string& style, uint64_t seed, int segments,
                   int satellites, double fps, motiondb::StoredMotion* out) {
  motiondb::SynthStyleInfo info;
  MOTIONDB_RETURN_IF_ERROR(motiondb::GetSynthStyleInfo(style, &info));
  const double seconds = 2.0 * segments;  // 2 s per segment
  std::string bvh;
  MOTIONDB_RETURN_IF_ERROR(motiondb::GenerateSynthBvh(
      style, 0.5 * (info.min_tempo_hz + info.max_tempo_hz), info.nominal_stride,
      seconds, fps, seed, &bvh));
  motiondb::Motion motion;
  MOTIONDB_RETURN_IF_ERROR(motiondb::ParseMotion(bvh, style + ".bvh",
                                                 motiondb::ReadOptions(), &motion));
  motiondb::FitOptions fit;
  fit.satellites = satellites;
  const int frames = motion.frames();
  for (int s = 1; s < segments; ++s) fit.cuts.push_back(frames * s / segments);
  motiondb::StoredMotion& m = *out;
  MOTIONDB_RETURN_IF_ERROR(motiondb::FitMotion(motion, fit, &m.model));
  m.segment_features.resize(m.model.segments.size());
  for (size_t i = 0; i < m.model.segments.size(); ++i) {
    MOTIONDB_RETURN_IF_ERROR(motiondb::ComputeSegmentFeatures(
        motion, m.model.segments[i], &m.segment_features[i]));
  }
  m.label = "synthetic-" + style;
  m.source_file = style + ".bvh";
  m.source_format = motion.source_format;
  m.fps = motion.fps;
  m.frames = frames;
  m.point_names = motion.point_names;
  m.point_parts = motion.point_parts;
  m.fit_settings_json = "{\"satellites\": " + std::to_string(satellites) + "}";
  return Status::OK();
}

// Adds motions of flags.segments segments until the database holds at
// least flags.prepopulate segments.
Status Prepopulate(const Flags& flags) {
  std::unique_ptr<motiondb::Catalog> catalog;
  MOTIONDB_RETURN_IF_ERROR(motiondb::Catalog::Open(flags.db, &catalog));
  motiondb::CatalogStats stats;
  MOTIONDB_RETURN_IF_ERROR(catalog->Stats(&stats));
  if (stats.segments >= flags.prepopulate) {
    std::printf("database %s already holds %lld segments; reused\n",
                flags.db.c_str(), static_cast<long long>(stats.segments));
    return Status::OK();
  }
  const auto start = Clock::now();
  std::vector<motiondb::StoredMotion> templates;
  const std::vector<std::string>& styles = motiondb::SynthStyles();
  for (size_t i = 0; i < styles.size(); ++i) {
    motiondb::StoredMotion m;
    MOTIONDB_RETURN_IF_ERROR(FitTemplate(styles[i], flags.seed + i, flags.segments,
                                         flags.prepopulate_satellites, 30, &m));
    templates.push_back(std::move(m));
  }
  std::printf("fitted %zu template motions in %.1f s\n", templates.size(), Since(start));
  std::mt19937_64 rng(flags.seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  int64_t segments = stats.segments;
  int64_t n = stats.motions;
  const auto put_start = Clock::now();
  while (segments < flags.prepopulate) {
    motiondb::StoredMotion m = templates[n % templates.size()];
    m.id = 0;
    m.name = "prepop_" + std::to_string(n);
    m.content_hash = "prepop-" + std::to_string(n);
    m.created_unix = 0;
    for (std::vector<float>& f : m.segment_features)
      for (float& x : f) x += 0.02f * (std::fabs(x) + 1.0f) * noise(rng);
    MOTIONDB_RETURN_IF_ERROR(catalog->PutMotion(&m));
    segments += static_cast<int64_t>(m.segment_features.size());
    ++n;
    if (n % 2000 == 0) {
      std::printf("  %lld segments stored (%.0f s)\n", static_cast<long long>(segments),
                  Since(put_start));
      std::fflush(stdout);
    }
  }
  std::printf("pre-populated %lld segments in %lld motions in %.1f s\n",
              static_cast<long long>(segments), static_cast<long long>(n), Since(start));
  return Status::OK();
}

// --- the server process --------------------------------------------------------

struct ServerProcess {
  pid_t pid = -1;
  int port = 0;
};

// Starts motiondb-server and reads its "listening on HOST:PORT" line.
bool StartServer(const Flags& flags, ServerProcess* server) {
  int out[2];
  if (pipe(out) != 0) return false;
  std::vector<std::string> args = {flags.server_bin, "--db", flags.db, "--listen",
                                   "127.0.0.1:0"};
  if (!flags.fit_priority.empty()) {
    args.push_back("--fit-priority");
    args.push_back(flags.fit_priority);
  }
  if (flags.server_threads > 0) {
    args.push_back("--threads");
    args.push_back(std::to_string(flags.server_threads));
  }
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    close(out[0]);
    close(out[1]);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    std::fprintf(stderr, "load_bench: cannot run %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  close(out[1]);
  server->pid = pid;
  std::string line;
  char c;
  while (read(out[0], &c, 1) == 1) {
    if (c == '\n') {
      const std::string prefix = "listening on ";
      if (line.rfind(prefix, 0) == 0) {
        server->port = std::atoi(line.c_str() + line.rfind(':') + 1);
        break;
      }
      line.clear();
    } else {
      line.push_back(c);
    }
  }
  close(out[0]);  // the server ignores SIGPIPE; later output is dropped
  return server->port > 0;
}

void StopServer(const ServerProcess& server) {
  if (server.pid <= 0) return;
  kill(server.pid, SIGTERM);
  int status = 0;
  waitpid(server.pid, &status, 0);
}

int64_t RssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atoll(line.c_str() + 6);
  }
  return -1;
}

// utime + stime of a process, seconds.
double CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t close_paren = text.rfind(')');
  if (close_paren == std::string::npos) return 0;
  // Fields after "pid (comm) ": state is field 3; utime 14, stime 15.
  const char* p = text.c_str() + close_paren + 2;
  unsigned long long utime = 0, stime = 0;
  if (std::sscanf(p, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &utime,
                  &stime) != 2)
    return 0;
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// --- clients -----------------------------------------------------------------

std::shared_ptr<grpc::Channel> NewChannel(int port) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  // A connection of its own per client, not one shared subchannel.
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port),
                                   grpc::InsecureChannelCredentials(), args);
}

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
  void CountOk(Clock::time_point done) {
    const auto second = std::chrono::duration_cast<std::chrono::seconds>(done - start).count();
    if (second >= 0 && second < full_seconds) per_second[second].fetch_add(1);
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
struct QueryStats {
  std::mutex mu;
  std::vector<double> latencies_us;  // OK replies
  int64_t ok_in_window = 0;          // OK replies completed inside the window
  int64_t sent = 0;                  // open loop: scheduled inside the window and sent
  int64_t dropped = 0;               // open loop: scheduled inside, not sent
  int64_t errors = 0;
  int64_t short_replies = 0;  // fewer than k hits
};

// Random queries: a random stored motion's random segment (or its stored
// features), k = flags.k, six random part weights in [0, 2).
class QueryMaker {
 public:
  QueryMaker(int id, const Flags& flags, const std::vector<Target>& targets)
      : flags_(flags),
        targets_(targets),
        rng_(flags.seed * 1000003 + static_cast<uint64_t>(id)),
        pick_(0, targets.size() - 1),
        weight_(0.0, 2.0) {}

  // Fills *request; returns the queried motion's name (for error messages).
  const std::string& Next(v1::QueryRequest* request) {
    static const char* kParts[] = {"head",      "trunk",    "left_arm",
                                   "right_arm", "left_leg", "right_leg"};
    const Target& t = targets_[pick_(rng_)];
    const int segment = static_cast<int>(rng_() % static_cast<uint64_t>(t.segments));
    if (flags_.query_by == "none") {
      // No target: answered INVALID_ARGUMENT (see Flags::query_by).
    } else if (t.features.empty()) {
      request->set_motion(t.motion);
      request->set_has_segment(true);
      request->set_segment(segment);
    } else {
      const std::vector<float>& f = t.features[static_cast<size_t>(segment)];
      request->mutable_features()->mutable_values()->Add(f.begin(), f.end());
    }
    request->set_k(flags_.k);
    for (const char* part : kParts) (*request->mutable_weights())[part] = weight_(rng_);
    return t.motion;
  }

  std::mt19937_64& rng() { return rng_; }

 private:
  const Flags& flags_;
  const std::vector<Target>& targets_;
  std::mt19937_64 rng_;
  std::uniform_int_distribution<size_t> pick_;
  std::uniform_real_distribution<double> weight_;
};

constexpr auto kQueryDeadline = std::chrono::seconds(10);

// Whether a query got the answer it asks for: hits, or with --query-by
// none the server's INVALID_ARGUMENT for a query without a target.
bool Answered(const Flags& flags, const grpc::Status& st) {
  if (flags.query_by != "none") return st.ok();
  return st.error_code() == grpc::StatusCode::INVALID_ARGUMENT &&
         st.error_message().find("needs a target") != std::string::npos;
}

// Hits a reply should carry: k, or none with --query-by none.
int ExpectedHits(const Flags& flags) { return flags.query_by == "none" ? 0 : flags.k; }

std::string QueryError(const std::string& motion, const grpc::Status& st) {
  return "query " + motion + ": " + std::to_string(st.error_code()) + " " + st.error_message();
}

// Closed loop (--rate 0): blocking unary Query calls, one after another.
// A reply counts when it completes inside the window.
void ClosedLoopClient(int id, std::shared_ptr<grpc::Channel> channel, const Flags& flags,
                      const std::vector<Target>& targets, Shared* shared, QueryStats* stats) {
  auto stub = v1::MotionDb::NewStub(channel);
  QueryMaker maker(id, flags, targets);
  stats->latencies_us.reserve(1 << 20);
  while (!shared->stop.load(std::memory_order_relaxed)) {
    v1::QueryRequest request;
    const std::string& motion = maker.Next(&request);
    v1::QueryReply reply;
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + kQueryDeadline);
    const auto t0 = Clock::now();
    const grpc::Status st = stub->Query(&ctx, request, &reply);
    const auto done = Clock::now();
    if (!shared->window.Contains(done)) continue;
    if (!Answered(flags, st)) {
      ++stats->errors;
      shared->errors.Add(QueryError(motion, st));
      continue;
    }
    if (reply.hits_size() != ExpectedHits(flags)) ++stats->short_replies;
    stats->latencies_us.push_back(std::chrono::duration<double, std::micro>(done - t0).count());
    ++stats->ok_in_window;
    shared->window.CountOk(done);
  }
}

// Queries of one open-loop client that are in flight; shared with the
// completion callbacks so that the last one may finish after the client's
// thread stopped waiting.
struct InFlight {
  std::mutex mu;
  std::condition_variable idle;
  int count = 0;
};

struct PendingQuery {
  grpc::ClientContext ctx;
  v1::QueryRequest request;
  v1::QueryReply reply;
  Clock::time_point scheduled;
  std::string motion;
};

// Open loop: each client sends flags.rate / flags.query_clients queries per
// second on a fixed schedule from schedule_start (random phase) over its own
// channel, with the callback API so that up to flags.max_outstanding can be
// in flight. One dispatcher thread sends for every client: it wakes every
// kDispatchTick and sends each query whose time has come, so the bench
// spends ~4k wake-ups a second instead of one per query (a context switch
// each, as costly as a query on this 2-core host). Latency runs from the
// scheduled send time, so the dispatch delay (< kDispatchTick) and any
// lateness of a sender that fell behind are part of it. Returns when every
// sent query finished.
constexpr auto kDispatchTick = std::chrono::microseconds(250);

void OpenLoopDispatcher(const std::vector<std::shared_ptr<grpc::Channel>>& channels,
                        const Flags& flags, const std::vector<Target>& targets,
                        Clock::time_point schedule_start, Shared* shared,
                        std::vector<QueryStats>* all_stats) {
  struct Client {
    std::unique_ptr<v1::MotionDb::Stub> stub;
    std::unique_ptr<QueryMaker> maker;
    double phase = 0;
    int64_t n = 0;
    Clock::time_point next;
    QueryStats* stats = nullptr;
  };
  const double interval_s = flags.query_clients / flags.rate;
  const Window& window = shared->window;
  auto in_flight = std::make_shared<InFlight>();
  std::vector<int> client_in_flight(static_cast<size_t>(flags.query_clients), 0);
  std::vector<Client> clients(static_cast<size_t>(flags.query_clients));
  auto at = [&](const Client& c) {
    return schedule_start + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(interval_s * (c.n + c.phase)));
  };
  for (int i = 0; i < flags.query_clients; ++i) {
    Client& c = clients[static_cast<size_t>(i)];
    c.stub = v1::MotionDb::NewStub(channels[static_cast<size_t>(i) % channels.size()]);
    c.maker = std::make_unique<QueryMaker>(i, flags, targets);
    c.phase = std::uniform_real_distribution<double>(0.0, 1.0)(c.maker->rng());
    c.next = at(c);
    c.stats = &(*all_stats)[static_cast<size_t>(i)];
    c.stats->latencies_us.reserve(static_cast<size_t>(flags.seconds / interval_s * 1.1) + 1024);
  }
  while (true) {
    const Clock::time_point now = Clock::now();
    bool any_left = false;
    for (int i = 0; i < flags.query_clients; ++i) {
      Client& c = clients[static_cast<size_t>(i)];
      for (; c.next < window.end && c.next <= now; ++c.n, c.next = at(c)) {
        const Clock::time_point scheduled = c.next;
        const bool measured = window.Contains(scheduled);
        QueryStats* stats = c.stats;
        {
          std::lock_guard<std::mutex> lock(in_flight->mu);
          if (client_in_flight[static_cast<size_t>(i)] >= flags.max_outstanding) {
            if (measured) {
              std::lock_guard<std::mutex> stats_lock(stats->mu);
              ++stats->dropped;
            }
            continue;
          }
          ++client_in_flight[static_cast<size_t>(i)];
          ++in_flight->count;
        }
        if (measured) {
          std::lock_guard<std::mutex> stats_lock(stats->mu);
          ++stats->sent;
        }
        auto* call = new PendingQuery;
        call->scheduled = scheduled;
        call->motion = c.maker->Next(&call->request);
        call->ctx.set_deadline(std::chrono::system_clock::now() + kQueryDeadline);
        int* mine = &client_in_flight[static_cast<size_t>(i)];
        c.stub->async()->Query(
            &call->ctx, &call->request, &call->reply,
            [call, in_flight, mine, shared, stats, &flags](grpc::Status st) {
              const auto done = Clock::now();
              const bool ok = Answered(flags, st);
              if (ok && shared->window.Contains(done)) shared->window.CountOk(done);
              {
                std::lock_guard<std::mutex> lock(stats->mu);
                if (ok && shared->window.Contains(done)) ++stats->ok_in_window;
                if (shared->window.Contains(call->scheduled)) {
                  if (!ok) {
                    ++stats->errors;
                  } else {
                    if (call->reply.hits_size() != ExpectedHits(flags)) ++stats->short_replies;
                    stats->latencies_us.push_back(
                        std::chrono::duration<double, std::micro>(done - call->scheduled)
                            .count());
                  }
                }
              }
              if (!ok && shared->window.Contains(call->scheduled))
                shared->errors.Add(QueryError(call->motion, st));
              delete call;
              std::lock_guard<std::mutex> lock(in_flight->mu);
              --*mine;
              if (--in_flight->count == 0) in_flight->idle.notify_all();
            });
      }
      any_left = any_left || c.next < window.end;
    }
    if (!any_left) break;
    std::this_thread::sleep_until(now + kDispatchTick);
  }
  std::unique_lock<std::mutex> lock(in_flight->mu);
  in_flight->idle.wait(lock, [&] { return in_flight->count == 0; });
}

struct IngestCounters {
  std::atomic<int64_t> ok{0};
  std::atomic<int64_t> segments{0};
  std::atomic<int64_t> bytes{0};
};

// One ingest stream: synthetic BVH files uploaded one after another.
void IngestStream(int id, int port, const Flags& flags, Shared* shared,
                  IngestCounters* counters) {
  auto stub = v1::MotionDb::NewStub(NewChannel(port));
  const std::vector<std::string>& styles = motiondb::SynthStyles();
  // Per run: a database reused from an earlier run must not already hold
  // these files' bytes, or the server skips them as duplicates.
  const uint64_t run_nonce = static_cast<uint64_t>(
      std::chrono::system_clock::now().time_since_epoch().count());
  const std::string run_tag = std::to_string(run_nonce % 1000000007);
  for (int64_t n = 0; !shared->stop.load(); ++n) {
    const std::string& style = styles[static_cast<size_t>(n + id) % styles.size()];
    motiondb::SynthStyleInfo info;
    std::string bvh;
    const uint64_t seed = (flags.seed * 7919 + static_cast<uint64_t>(id) * 1000003 +
                           static_cast<uint64_t>(n)) ^
                          (run_nonce * 0x9E3779B97F4A7C15ull);
    Status gen = motiondb::GetSynthStyleInfo(style, &info);
    if (gen.ok()) {
      const double tempo = info.min_tempo_hz +
                           (info.max_tempo_hz - info.min_tempo_hz) * ((seed % 97) / 96.0);
      gen = motiondb::GenerateSynthBvh(style, tempo, info.nominal_stride,
                                       flags.clip_seconds, 30, seed, &bvh);
    }
    if (!gen.ok()) {
      shared->errors.Add("synth: " + gen.message());
      return;
    }
    const std::string name = "load_" + run_tag + "_" + std::to_string(id) + "_" +
                             std::to_string(n);
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(300));
    v1::IngestReply reply;
    auto writer = stub->Ingest(&ctx, &reply);
    v1::IngestRequest header;
    header.mutable_header()->set_name(name);
    header.mutable_header()->set_file_name(name + ".bvh");
    header.mutable_header()->set_label("synthetic-" + style);
    header.mutable_header()->set_total_bytes(static_cast<int64_t>(bvh.size()));
    bool sent = writer->Write(header);
    constexpr size_t kChunk = 64 * 1024;
    for (size_t off = 0; sent && off < bvh.size(); off += kChunk) {
      v1::IngestRequest chunk;
      chunk.set_chunk(bvh.substr(off, kChunk));
      sent = writer->Write(chunk);
    }
    writer->WritesDone();
    const grpc::Status st = writer->Finish();
    if (!st.ok()) {
      // A run cut short by the end of the bench is not an error.
      if (shared->stop.load()) return;
      shared->errors.Add("ingest " + name + ": " + std::to_string(st.error_code()) + " " +
                         st.error_message());
      continue;
    }
    if (reply.skipped()) {
      shared->errors.Add("ingest " + name + ": unexpectedly skipped");
      continue;
    }
    counters->ok.fetch_add(1);
    counters->segments.fetch_add(reply.motion().segment_count());
    counters->bytes.fetch_add(static_cast<int64_t>(bvh.size()));
  }
}

double Percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  const size_t i = std::min(sorted.size() - 1,
                            static_cast<size_t>(p / 100.0 * static_cast<double>(sorted.size())));
  return sorted[i];
}

std::string DefaultServerBin(const char* argv0) {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  std::string path = n > 0 ? std::string(self, static_cast<size_t>(n)) : argv0;
  const size_t slash = path.rfind('/');
  return (slash == std::string::npos ? std::string(".") : path.substr(0, slash)) +
         "/motiondb-server";
}

}  // namespace

int main(int argc, char** argv) {
  // As in motiondb-server: Debian's abseil checks every gRPC mutex for
  // deadlock cycles, which would inflate the clients' CPU.
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  Flags flags;
  if (!ParseFlags(argc, argv, &flags)) {
    std::fputs(kUsage, stderr);
    return 2;
  }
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
  std::printf("server pid %d on 127.0.0.1:%d (opened the database in %.1f s)\n",
              static_cast<int>(server.pid), server.port, Since(open_start));

  // Targets: every stored motion with its segment count.
  std::vector<Target> targets;
  int64_t stored_segments = 0;
  {
    auto stub = v1::MotionDb::NewStub(NewChannel(server.port));
    grpc::ClientContext ctx;
    v1::ListMotionsReply list;
    const grpc::Status ls = stub->ListMotions(&ctx, v1::ListMotionsRequest(), &list);
    if (!ls.ok()) {
      std::fprintf(stderr, "load_bench: ListMotions: %s\n", ls.error_message().c_str());
      StopServer(server);
      return 1;
    }
    for (const v1::MotionInfo& m : list.motions()) {
      if (m.segment_count() > 0) targets.push_back({m.name(), m.segment_count(), {}});
      stored_segments += m.segment_count();
    }
  }
  if (targets.empty()) {
    std::fprintf(stderr, "load_bench: the database holds no motions to query\n");
    StopServer(server);
    return 1;
  }
  if (flags.query_by == "features") {
    // 2000 random motions with their stored segment features.
    auto stub = v1::MotionDb::NewStub(NewChannel(server.port));
    std::mt19937_64 rng(flags.seed);
    std::shuffle(targets.begin(), targets.end(), rng);
    targets.resize(std::min<size_t>(targets.size(), 2000));
    for (Target& t : targets) {
      grpc::ClientContext ctx;
      v1::GetMotionRequest request;
      request.set_motion(t.motion);
      v1::MotionInfo info;
      const grpc::Status gs = stub->GetMotion(&ctx, request, &info);
      if (!gs.ok() || info.segments_size() != t.segments) {
        std::fprintf(stderr, "load_bench: GetMotion %s: %s\n", t.motion.c_str(),
                     gs.error_message().c_str());
        StopServer(server);
        return 1;
      }
      for (const v1::SegmentInfo& seg : info.segments())
        t.features.emplace_back(seg.features().begin(), seg.features().end());
    }
  }
  std::printf("%zu motions, %lld segments stored; %d ingest streams + %d query clients, "
              "k=%d, by %s, %.0f s (+%.0f s warm-up), %u CPUs, %d query connections\n",
              targets.size(), static_cast<long long>(stored_segments), flags.ingest_streams,
              flags.query_clients, flags.k, flags.query_by.c_str(), flags.seconds,
              flags.warmup, std::thread::hardware_concurrency(),
              flags.connections > 0 ? flags.connections : flags.query_clients);
  std::fflush(stdout);

  const bool open_loop = flags.rate > 0;
  if (open_loop) {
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

  const auto schedule_start = Clock::now();
  Shared shared(Window(schedule_start + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(flags.warmup)),
                       flags.seconds));
  const Window& window = shared.window;
  IngestCounters ingest;
  std::vector<QueryStats> query_stats(static_cast<size_t>(flags.query_clients));
  std::vector<std::shared_ptr<grpc::Channel>> query_channels(
      static_cast<size_t>(flags.connections > 0 ? flags.connections : flags.query_clients));
  for (auto& c : query_channels) c = NewChannel(server.port);
  std::vector<std::thread> threads;
  for (int i = 0; i < flags.ingest_streams; ++i)
    threads.emplace_back(IngestStream, i, server.port, std::cref(flags), &shared, &ingest);
  if (open_loop) {
    threads.emplace_back(OpenLoopDispatcher, std::cref(query_channels), std::cref(flags),
                         std::cref(targets),
                         schedule_start, &shared, &query_stats);
  } else {
    for (int i = 0; i < flags.query_clients; ++i) {
      threads.emplace_back(ClosedLoopClient, i,
                           query_channels[static_cast<size_t>(i) % query_channels.size()],
                           std::cref(flags), std::cref(targets), &shared, &query_stats[i]);
    }
  }

  std::this_thread::sleep_until(window.start);
  const auto run_start = Clock::now();
  const double server_cpu0 = CpuSeconds(server.pid);
  rusage self0;
  getrusage(RUSAGE_SELF, &self0);
  std::vector<std::pair<double, int64_t>> rss;  // (seconds, kB)
  while (Clock::now() < window.end) {
    rss.emplace_back(Since(run_start), RssKb(server.pid));
    std::this_thread::sleep_until(std::min(window.end, Clock::now() + std::chrono::seconds(1)));
  }
  const double elapsed = Since(run_start);
  const double server_cpu = CpuSeconds(server.pid) - server_cpu0;
  rusage self1;
  getrusage(RUSAGE_SELF, &self1);
  rss.emplace_back(elapsed, RssKb(server.pid));
  const int64_t ingested = ingest.ok.load();
  const int64_t ingested_segments = ingest.segments.load();
  const int64_t ingested_bytes = ingest.bytes.load();
  // Open-loop clients return by themselves once their queries in flight
  // finished (each within its deadline).
  shared.stop = true;
  const auto drain_start = Clock::now();
  for (std::thread& t : threads) t.join();
  const double drain_seconds = Since(drain_start);

  // Not the Stats RPC: its integrity_check reads the whole database.
  const int64_t end_segments = stored_segments + ingest.segments.load();
  StopServer(server);

  std::vector<double> all;
  int64_t shorts = 0, ok_in_window = 0, sent = 0, dropped = 0, query_errors = 0;
  for (QueryStats& s : query_stats) {
    all.insert(all.end(), s.latencies_us.begin(), s.latencies_us.end());
    shorts += s.short_replies;
    ok_in_window += s.ok_in_window;
    sent += s.sent;
    dropped += s.dropped;
    query_errors += s.errors;
  }
  std::sort(all.begin(), all.end());
  int64_t second_min = 0, second_max = 0;
  for (int i = 0; i < window.full_seconds; ++i) {
    const int64_t n = window.per_second[i].load();
    second_min = i == 0 ? n : std::min(second_min, n);
    second_max = std::max(second_max, n);
  }
  auto tv = [](const timeval& t) { return t.tv_sec + t.tv_usec * 1e-6; };
  const double client_cpu = tv(self1.ru_utime) - tv(self0.ru_utime) + tv(self1.ru_stime) -
                            tv(self0.ru_stime);
  const double window_seconds = std::chrono::duration<double>(window.end - window.start).count();

  std::printf("\n%-28s %12s\n", open_loop ? "query (open loop)" : "query (closed loop)", "");
  if (open_loop) {
    std::printf("%-28s %12.0f\n", "  target rate (queries/s)", flags.rate);
    std::printf("%-28s %12lld\n", "  sent", static_cast<long long>(sent));
    std::printf("%-28s %12lld\n", "  dropped (too many queued)", static_cast<long long>(dropped));
  }
  std::printf("%-28s %12lld\n", "  ok replies", static_cast<long long>(all.size()));
  std::printf("%-28s %12lld\n", "  errors", static_cast<long long>(query_errors));
  std::printf("%-28s %12.0f\n", "  achieved QPS",
              static_cast<double>(ok_in_window) / window_seconds);
  if (window.full_seconds > 0) {
    std::printf("%-28s %5lld / %lld\n", "  QPS per second min / max",
                static_cast<long long>(second_min), static_cast<long long>(second_max));
  }
  std::printf("%-28s %12.3f\n", "  p50 latency (ms)", Percentile(all, 50) / 1000);
  std::printf("%-28s %12.3f\n", "  p90 latency (ms)", Percentile(all, 90) / 1000);
  std::printf("%-28s %12.3f\n", "  p99 latency (ms)", Percentile(all, 99) / 1000);
  std::printf("%-28s %12.3f\n", "  p99.9 latency (ms)", Percentile(all, 99.9) / 1000);
  std::printf("%-28s %12.3f\n", "  max latency (ms)", all.empty() ? 0.0 : all.back() / 1000);
  std::printf("%-28s %12lld\n", "  replies with < k hits", static_cast<long long>(shorts));
  std::printf("%-28s %12.1f\n", "  drain after the window (s)", drain_seconds);
  std::printf("%-28s %12s\n", "ingest", "");
  std::printf("%-28s %12lld\n", "  motions stored", static_cast<long long>(ingested));
  std::printf("%-28s %12.2f\n", "  motions / s", static_cast<double>(ingested) / elapsed);
  std::printf("%-28s %12lld\n", "  segments stored", static_cast<long long>(ingested_segments));
  std::printf("%-28s %12.1f\n", "  MiB uploaded",
              static_cast<double>(ingested_bytes) / (1 << 20));
  std::printf("%-28s %12lld\n", "segments stored at end", static_cast<long long>(end_segments));
  std::printf("%-28s %12.2f\n", "server CPU (cores)", server_cpu / elapsed);
  std::printf("%-28s %12.2f\n", "bench client CPU (cores)", client_cpu / elapsed);
  if (flags.ingest_streams == 0 && ok_in_window > 0) {
    // Without ingest nearly all of it is query work (the floor of a call
    // with --query-by none).
    const double per_query_us = 1e6 / static_cast<double>(ok_in_window);
    std::printf("%-28s %12.0f\n", "  server CPU / query (us)", server_cpu * per_query_us);
    std::printf("%-28s %12.0f\n", "  bench CPU / query (us)", client_cpu * per_query_us);
  }
  const size_t mid = rss.size() / 2;
  int64_t max_rss = 0;
  for (const auto& s : rss) max_rss = std::max(max_rss, s.second);
  std::printf("%-28s %12.1f\n", "server RSS start (MiB)", rss.front().second / 1024.0);
  std::printf("%-28s %12.1f\n", "server RSS middle (MiB)", rss[mid].second / 1024.0);
  std::printf("%-28s %12.1f\n", "server RSS end (MiB)", rss.back().second / 1024.0);
  std::printf("%-28s %12.1f\n", "server RSS max (MiB)", max_rss / 1024.0);
  std::printf("%-28s %12lld\n", "errors", static_cast<long long>(shared.errors.count));
  if (open_loop) std::printf("%-28s %12lld\n", "dropped", static_cast<long long>(dropped));
  for (const std::string& e : shared.errors.first) std::printf("  %s\n", e.c_str());
  std::printf("server RSS every second (MiB):");
  for (size_t i = 0; i < rss.size(); ++i) std::printf(" %.0f", rss[i].second / 1024.0);
  std::printf("\n");

  if (!temp_dir.empty()) {
    unlink(flags.db.c_str());
    unlink((flags.db + "-wal").c_str());
    unlink((flags.db + "-shm").c_str());
    rmdir(temp_dir.c_str());
  }
  return shared.errors.count == 0 && dropped == 0 ? 0 : 1;
}
