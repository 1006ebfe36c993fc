// HttpGateway: the browser viewer's HTTP endpoint. Serves the page's
// static files from one directory and a JSON API whose every handler calls
// MotionDbService through the gRPC server's in-process channel, with the
// request's `Authorization` header forwarded as metadata: validation,
// limits, the token and error codes are exactly gRPC's. API routes (all
// JSON; docs/server.md has curl examples):
//   GET  /api/motions?label=&page_size=&page_token=   ListMotions
//   GET  /api/motions/NAME                             GetMotion
//   GET  /api/motions/NAME/frames[?segment=I]          Reconstruct
//   GET  /api/motions/NAME/recording                   the kept recording
//   POST /api/query   {"motion", "segment", "k", "weights", "label", "offset"}
// Errors: {"error": {"code": GRPC_CODE_NAME, "message": ...}} with the HTTP
// status of server/http_json.h HttpStatusFor. On a loopback address a
// request whose Host is not a loopback name is 403 (DNS rebinding).
#ifndef MOTIONDB_SERVER_HTTP_GATEWAY_H_
#define MOTIONDB_SERVER_HTTP_GATEWAY_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <grpcpp/grpcpp.h>

#include "core/base/status.h"
#include "index/motion_store.h"
#include "motiondb.grpc.pb.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace motiondb {

struct HttpOptions {
  // The page's files; only regular files directly in it or in its
  // subfolders are served, any other path is 404.
  std::string static_dir;
  // Largest accepted request body; larger is 413 (the gRPC receive limit).
  int64_t max_body_bytes = int64_t{257} << 20;
};

// The HTTP address of `--http`: "HOST:PORT", or "PORT" alone for
// 127.0.0.1; a v6 HOST in brackets. False when malformed.
bool ParseHttpAddress(const std::string& text, std::string* host, int* port);

class HttpGateway {
 public:
  // `grpc_server` serves MotionDbService; `store` is read for recordings
  // only after a GetMotion call through gRPC allowed the request. Both
  // must outlive the gateway. The handlers call through the server's
  // in-process channel.
  HttpGateway(grpc::Server* grpc_server, MotionStore* store, HttpOptions options);
  // The same over any channel to that service (a TCP one lets TSan see the
  // hand-over of every reply, which the in-process transport hides).
  HttpGateway(std::shared_ptr<grpc::Channel> channel, MotionStore* store, HttpOptions options);
  ~HttpGateway();  // Stop()
  HttpGateway(const HttpGateway&) = delete;
  HttpGateway& operator=(const HttpGateway&) = delete;

  // Binds host:port (0 picks one, set in *bound_port) and serves on a
  // thread of its own. IOError when it cannot bind.
  Status Start(const std::string& host, int port, int* bound_port);
  // Stops accepting and waits for the serving thread; idempotent, and safe
  // to call from several threads at once (a signal handler's and main's).
  void Stop();

 private:
  void Route();
  void HandleList(const httplib::Request& req, httplib::Response& res);
  // GET /api/motions/NAME[/frames|recording|extend|generate]: one of the
  // handlers below with the decoded NAME.
  void HandleMotion(const httplib::Request& req, httplib::Response& res);
  void HandleGet(const httplib::Request& req, httplib::Response& res, const std::string& motion);
  void HandleFrames(const httplib::Request& req, httplib::Response& res,
                    const std::string& motion);
  void HandleRecording(const httplib::Request& req, httplib::Response& res,
                       const std::string& motion);
  void HandleExtend(const httplib::Request& req, httplib::Response& res,
                    const std::string& motion);
  void HandleGenerate(const httplib::Request& req, httplib::Response& res,
                      const std::string& motion);
  void HandleQuery(const httplib::Request& req, httplib::Response& res);
  void HandleStatic(const httplib::Request& req, httplib::Response& res);

  std::shared_ptr<v1::MotionDb::Stub> stub_;
  MotionStore* store_;
  HttpOptions options_;
  bool loopback_ = false;  // bound to a loopback address (Host check)
  std::unique_ptr<httplib::Server> http_;
  std::mutex stop_mu_;  // one joiner of thread_
  std::thread thread_;
  std::atomic<bool> listen_returned_{false};
};

}  // namespace motiondb

#endif  // MOTIONDB_SERVER_HTTP_GATEWAY_H_
