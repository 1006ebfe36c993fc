#include "bench/load_clients.h"

#include <chrono>
#include <algorithm>
#include <condition_variable>
#include <random>
#include <thread>

#include "core/synth/synth.h"
#include "motiondb.grpc.pb.h"

namespace motiondb {
namespace bench {
namespace load {

namespace v1 = motiondb::v1;

std::shared_ptr<grpc::Channel> NewChannel(int port) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  // A connection of its own per client, not one shared subchannel.
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port),
                                   grpc::InsecureChannelCredentials(), args);
}

namespace {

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

// One call's request and reply: a unary Query, or a QueryBatch of
// flags.batch queries.
struct QueryCall {
  v1::QueryRequest request;
  v1::QueryReply reply;
  v1::QueryBatchRequest batch_request;
  v1::QueryBatchReply batch_reply;
  std::string motion;  // the first query's, for error messages

  void Make(const Flags& flags, QueryMaker* maker) {
    if (flags.batch <= 1) {
      motion = maker->Next(&request);
      return;
    }
    for (int i = 0; i < flags.batch; ++i) {
      const std::string& m = maker->Next(batch_request.add_queries());
      if (i == 0) motion = m;
    }
  }
};

// What a finished call answered: queries answered as asked, failed ones
// (the first failure's message in *error), and answered ones short of hits.
struct CallOutcome {
  int64_t answered = 0, failed = 0, shorts = 0;
  std::string error;
};

CallOutcome Judge(const Flags& flags, const QueryCall& call, const grpc::Status& st) {
  CallOutcome o;
  if (flags.batch <= 1) {
    const bool ok = Answered(flags, st);
    o.answered = ok ? 1 : 0;
    o.failed = ok ? 0 : 1;
    o.shorts = ok && call.reply.hits_size() != ExpectedHits(flags) ? 1 : 0;
    if (!ok) o.error = QueryError(call.motion, st);
    return o;
  }
  if (!st.ok() || call.batch_reply.results_size() != flags.batch) {
    o.failed = flags.batch;
    o.error = "batch from " + call.motion + ": " + std::to_string(st.error_code()) + " " +
              st.error_message() + " (" + std::to_string(call.batch_reply.results_size()) +
              " results)";
    return o;
  }
  for (const v1::QueryBatchResult& r : call.batch_reply.results()) {
    const grpc::Status one(static_cast<grpc::StatusCode>(r.code()), r.message());
    if (!Answered(flags, one)) {
      ++o.failed;
      if (o.error.empty()) o.error = "batch entry: " + QueryError(call.motion, one);
      continue;
    }
    ++o.answered;
    if (r.hits_size() != ExpectedHits(flags)) ++o.shorts;
  }
  return o;
}

grpc::Status CallBlocking(v1::MotionDb::Stub* stub, const Flags& flags, grpc::ClientContext* ctx,
                          QueryCall* call) {
  if (flags.batch <= 1) return stub->Query(ctx, call->request, &call->reply);
  return stub->QueryBatch(ctx, call->batch_request, &call->batch_reply);
}

}  // namespace

void ClosedLoopClient(int id, std::shared_ptr<grpc::Channel> channel, const Flags& flags,
                      const std::vector<Target>& targets, Shared* shared, QueryStats* stats) {
  auto stub = v1::MotionDb::NewStub(channel);
  QueryMaker maker(id, flags, targets);
  stats->latencies_us.reserve(1 << 20);
  while (!shared->stop.load(std::memory_order_relaxed)) {
    QueryCall call;
    call.Make(flags, &maker);
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + kQueryDeadline);
    const auto t0 = Clock::now();
    const grpc::Status st = CallBlocking(stub.get(), flags, &ctx, &call);
    const auto done = Clock::now();
    if (!shared->window.Contains(done)) continue;
    const CallOutcome o = Judge(flags, call, st);
    stats->errors += o.failed;
    if (o.failed > 0) shared->errors.Add(o.error);
    stats->short_replies += o.shorts;
    if (o.failed == 0) {
      stats->latencies_us.push_back(std::chrono::duration<double, std::micro>(done - t0).count());
    }
    stats->ok_in_window += o.answered;
    shared->window.CountOk(done, o.answered);
  }
}

namespace {

// Open-loop queries in flight, in total and per client; shared with the
// completion callbacks so that the last one may finish after the
// dispatcher stopped waiting.
struct InFlight {
  explicit InFlight(int clients) : per_client(static_cast<size_t>(clients), 0) {}
  std::mutex mu;
  std::condition_variable idle;
  int count = 0;
  std::vector<int> per_client;
};

struct PendingQuery {
  grpc::ClientContext ctx;
  QueryCall call;
  Clock::time_point scheduled;
  size_t client = 0;
  QueryStats* stats = nullptr;
};

// One open-loop client: its stub, queries and fixed schedule.
struct ScheduledClient {
  std::unique_ptr<v1::MotionDb::Stub> stub;
  std::unique_ptr<QueryMaker> maker;
  double phase = 0;
  int64_t n = 0;  // index of the next slot
  Clock::time_point next;
  QueryStats* stats = nullptr;
};

// The completion callback: records the reply in its client's stats (when
// scheduled inside the window) and frees the call.
void FinishQuery(PendingQuery* call, const grpc::Status& st, const Flags& flags, Shared* shared,
                 InFlight* in_flight) {
  const auto done = Clock::now();
  const CallOutcome o = Judge(flags, call->call, st);
  const bool measured = shared->window.Contains(call->scheduled);
  const bool counted = shared->window.Contains(done);
  if (counted) shared->window.CountOk(done, o.answered);
  {
    QueryStats* stats = call->stats;
    std::lock_guard<std::mutex> lock(stats->mu);
    if (counted) stats->ok_in_window += o.answered;
    if (measured) {
      stats->errors += o.failed;
      stats->short_replies += o.shorts;
      if (o.failed == 0) {
        stats->latencies_us.push_back(
            std::chrono::duration<double, std::micro>(done - call->scheduled).count());
      }
    }
  }
  if (o.failed > 0 && measured) shared->errors.Add(o.error);
  const size_t client = call->client;
  delete call;
  std::lock_guard<std::mutex> lock(in_flight->mu);
  --in_flight->per_client[client];
  if (--in_flight->count == 0) in_flight->idle.notify_all();
}

// Sends client's query of the slot at `scheduled`, or drops it when the
// client already has flags.max_outstanding in flight.
void SendScheduled(ScheduledClient* c, size_t client, Clock::time_point scheduled,
                   const Flags& flags, Shared* shared,
                   const std::shared_ptr<InFlight>& in_flight) {
  const bool measured = shared->window.Contains(scheduled);
  QueryStats* stats = c->stats;
  {
    std::lock_guard<std::mutex> lock(in_flight->mu);
    if (in_flight->per_client[client] >= flags.max_outstanding) {
      if (measured) {
        std::lock_guard<std::mutex> stats_lock(stats->mu);
        stats->dropped += std::max(1, flags.batch);
      }
      return;
    }
    ++in_flight->per_client[client];
    ++in_flight->count;
  }
  if (measured) {
    std::lock_guard<std::mutex> stats_lock(stats->mu);
    stats->sent += std::max(1, flags.batch);
  }
  auto* call = new PendingQuery;
  call->scheduled = scheduled;
  call->call.Make(flags, c->maker.get());
  call->client = client;
  call->stats = stats;
  call->ctx.set_deadline(std::chrono::system_clock::now() + kQueryDeadline);
  auto done = [call, in_flight, shared, &flags](grpc::Status st) {
    FinishQuery(call, st, flags, shared, in_flight.get());
  };
  if (flags.batch <= 1) {
    c->stub->async()->Query(&call->ctx, &call->call.request, &call->call.reply, done);
  } else {
    c->stub->async()->QueryBatch(&call->ctx, &call->call.batch_request,
                                 &call->call.batch_reply, done);
  }
}

// The dispatcher wakes every kDispatchTick and sends each query whose time
// has come, so the bench spends ~4k wake-ups a second instead of one per
// query (a context switch each, as costly as a query on this 2-core host).
// The dispatch delay (< kDispatchTick) and any lateness of a sender that
// fell behind are part of the latency.
constexpr auto kDispatchTick = std::chrono::microseconds(250);

}  // namespace

void OpenLoopDispatcher(const std::vector<std::shared_ptr<grpc::Channel>>& channels,
                        const Flags& flags, const std::vector<Target>& targets,
                        Clock::time_point schedule_start, Shared* shared,
                        std::vector<QueryStats>* all_stats) {
  // Calls, not queries, are scheduled: a batch call carries flags.batch.
  const double interval_s = flags.query_clients * std::max(1, flags.batch) / flags.rate;
  const Window& window = shared->window;
  auto in_flight = std::make_shared<InFlight>(flags.query_clients);
  std::vector<ScheduledClient> clients(static_cast<size_t>(flags.query_clients));
  auto at = [&](const ScheduledClient& c) {
    return schedule_start + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(interval_s * (c.n + c.phase)));
  };
  for (size_t i = 0; i < clients.size(); ++i) {
    ScheduledClient& c = clients[i];
    c.stub = v1::MotionDb::NewStub(channels[i % channels.size()]);
    c.maker = std::make_unique<QueryMaker>(static_cast<int>(i), flags, targets);
    c.phase = std::uniform_real_distribution<double>(0.0, 1.0)(c.maker->rng());
    c.next = at(c);
    c.stats = &(*all_stats)[i];
    c.stats->latencies_us.reserve(static_cast<size_t>(flags.seconds / interval_s * 1.1) + 1024);
  }
  while (true) {
    const Clock::time_point now = Clock::now();
    bool any_left = false;
    for (size_t i = 0; i < clients.size(); ++i) {
      ScheduledClient& c = clients[i];
      for (; c.next < window.end && c.next <= now; ++c.n, c.next = at(c)) {
        SendScheduled(&c, i, c.next, flags, shared, in_flight);
      }
      any_left = any_left || c.next < window.end;
    }
    if (!any_left) break;
    std::this_thread::sleep_until(now + kDispatchTick);
  }
  std::unique_lock<std::mutex> lock(in_flight->mu);
  in_flight->idle.wait(lock, [&] { return in_flight->count == 0; });
}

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

}  // namespace load
}  // namespace bench
}  // namespace motiondb
