// tsan_race_canary: a deliberate data race in a gRPC handler of ours, built
// only with -DMOTIONDB_TSAN=ON. scripts/sanitize.sh runs it under the same
// TSAN_OPTIONS and tsan.supp as server_tests and fails unless ThreadSanitizer
// reports the race, so a suppression that would hide our handlers' races
// breaks CI at once.
//
//   tsan_race_canary sync|callback|message
// sync: the race is on a plain counter in a synchronous handler (Stats);
// callback: the same in a callback-API unary handler (Query, as
// MotionDbService serves it); message: a synchronous handler races on a
// protobuf message field through its generated accessors, which
// tests/tsan_report_filter.cc looks through.
// Exit 0 means no race was seen (the check failed); TSan's own exit code
// (66) means it reported one; 3 means the two calls never overlapped.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include <grpcpp/grpcpp.h>

#include "motiondb.grpc.pb.h"

namespace {

using Clock = std::chrono::steady_clock;

// Each call bumps a plain counter, waits until the other call has bumped it
// too (relaxed atomics: no happens-before for TSan), and bumps it again.
class RacyService final
    : public motiondb::v1::MotionDb::WithCallbackMethod_Query<motiondb::v1::MotionDb::Service> {
 public:
  explicit RacyService(bool in_message) : in_message_(in_message) {}

  grpc::Status Stats(grpc::ServerContext*, const motiondb::v1::StatsRequest*,
                     motiondb::v1::StatsReply*) override {
    return BumpTwice() ? grpc::Status::OK
                       : grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "no overlap");
  }

  grpc::ServerUnaryReactor* Query(grpc::CallbackServerContext* ctx,
                                  const motiondb::v1::QueryRequest*,
                                  motiondb::v1::QueryReply*) override {
    grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
    reactor->Finish(BumpTwice() ? grpc::Status::OK
                                : grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "no overlap"));
    return reactor;
  }

 private:
  // The deliberate race, on an int or on a message field.
  void Bump() {
    if (in_message_) unguarded_message_.set_motions(unguarded_message_.motions() + 1);
    else ++unguarded_calls_;
  }

  bool BumpTwice() {
    Bump();
    arrived_.fetch_add(1, std::memory_order_relaxed);
    const Clock::time_point deadline = Clock::now() + std::chrono::seconds(10);
    while (arrived_.load(std::memory_order_relaxed) < 2) {
      if (Clock::now() > deadline) return false;
      std::this_thread::yield();
    }
    Bump();
    return true;
  }

  const bool in_message_;
  int unguarded_calls_ = 0;
  motiondb::v1::StatsReply unguarded_message_;
  std::atomic<int> arrived_{0};
};

// One channel (so one TCP connection) per call: no socket is shared
// between the two server threads, so no I/O orders them for TSan either.
bool CallConcurrently(int port, bool callback) {
  std::atomic<int> ok{0};
  auto call = [&](int id) {
    grpc::ChannelArguments args;
    args.SetInt("motiondb.canary_connection", id);
    auto stub = motiondb::v1::MotionDb::NewStub(grpc::CreateCustomChannel(
        "127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials(), args));
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    grpc::Status st;
    if (callback) {
      motiondb::v1::QueryRequest request;
      motiondb::v1::QueryReply reply;
      st = stub->Query(&ctx, request, &reply);
    } else {
      motiondb::v1::StatsRequest request;
      motiondb::v1::StatsReply reply;
      st = stub->Stats(&ctx, request, &reply);
    }
    if (st.ok()) ok.fetch_add(1);
    else std::fprintf(stderr, "tsan_race_canary: call %d: %s\n", id, st.error_message().c_str());
  };
  std::thread first(call, 1), second(call, 2);
  first.join();
  second.join();
  return ok.load() == 2;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc == 2 ? argv[1] : "";
  if (mode != "sync" && mode != "callback" && mode != "message") {
    std::fprintf(stderr, "usage: tsan_race_canary sync|callback|message\n");
    return 2;
  }
  const bool callback = mode == "callback";
  RacyService service(mode == "message");
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0) {
    std::fprintf(stderr, "tsan_race_canary: cannot start a server on 127.0.0.1\n");
    return 1;
  }
  const bool overlapped = CallConcurrently(port, callback);
  server->Shutdown(std::chrono::system_clock::now());
  if (!overlapped) {
    std::fprintf(stderr, "tsan_race_canary: the two %s calls never ran at once\n", argv[1]);
    return 3;
  }
  std::printf("tsan_race_canary: %s handler raced and TSan stayed silent\n", argv[1]);
  return 0;
}
