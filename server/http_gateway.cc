#include "server/http_gateway.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "server/http_json.h"
#include "server/service.h"

namespace motiondb {

namespace {

using nlohmann::json;

// Every API call through the in-process channel ends within this.
constexpr int kCallDeadlineSeconds = 120;

void SendJson(httplib::Response& res, const json& body) {
  res.status = 200;
  res.set_content(body.dump(), "application/json");
}

void SendError(httplib::Response& res, const grpc::Status& status) {
  res.status = HttpStatusFor(status);
  res.set_content(ErrorJson(status), "application/json");
}

grpc::Status BadRequest(const std::string& message) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message);
}

// Sets up a call for `req`: its Authorization header (if any) goes to the
// service unchanged, which alone decides whether the token is right. A
// header gRPC metadata cannot carry is refused as a wrong token.
grpc::Status PrepareContext(const httplib::Request& req, grpc::ClientContext* ctx) {
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::seconds(kCallDeadlineSeconds));
  if (!req.has_header("Authorization")) return grpc::Status::OK;
  const std::string value = req.get_header_value("Authorization");
  for (char c : value) {
    if (c < 0x20 || c > 0x7e) {
      return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                          "missing or wrong bearer token");
    }
  }
  ctx->AddMetadata("authorization", value);
  return grpc::Status::OK;
}

// A decimal int32 query parameter, or INVALID_ARGUMENT naming it.
grpc::Status IntParam(const httplib::Request& req, const char* name, int* out) {
  const std::string text = req.get_param_value(name);
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0 || value < INT_MIN || value > INT_MAX) {
    return BadRequest(std::string(name) + ": must be an integer (got '" + text + "')");
  }
  *out = static_cast<int>(value);
  return grpc::Status::OK;
}

grpc::Status DoubleParam(const httplib::Request& req, const char* name, double* out) {
  const std::string text = req.get_param_value(name);
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno != 0) {
    return BadRequest(std::string(name) + ": must be a number (got '" + text + "')");
  }
  *out = value;
  return grpc::Status::OK;
}

// A positions stream (Reconstruct, Extend, Generate) answered as one
// FramesToJson object, or as its error; `decorate` may add keys from the
// stream's first chunk.
void SendFramesStream(
    std::unique_ptr<grpc::ClientReader<v1::ReconstructChunk>> reader, httplib::Response& res,
    const std::function<void(const v1::ReconstructChunk& head, json* out)>& decorate = nullptr) {
  v1::ReconstructChunk chunk, head;
  bool first = true;
  std::vector<double> positions;
  while (reader->Read(&chunk)) {
    if (first) head = chunk;
    first = false;
    positions.insert(positions.end(), chunk.positions().begin(), chunk.positions().end());
  }
  const grpc::Status st = reader->Finish();
  if (!st.ok()) return SendError(res, st);
  const std::vector<std::string> names(head.point_names().begin(), head.point_names().end());
  const size_t per_frame = names.size() * 3;
  const int frames = per_frame == 0 ? 0 : static_cast<int>(positions.size() / per_frame);
  json out = FramesToJson(names, head.fps(), head.first_frame(), frames, positions.data());
  if (decorate) decorate(head, &out);
  SendJson(res, out);
}

// "NAME" or "NAME:SEGMENT" as a part of a Generate sequence.
void AddGeneratePart(const std::string& text, v1::GenerateRequest* request) {
  v1::GeneratePart* part = request->add_parts();
  const size_t colon = text.rfind(':');
  const std::string segment = colon == std::string::npos ? "" : text.substr(colon + 1);
  if (!segment.empty() && segment.find_first_not_of("0123456789") == std::string::npos &&
      segment.size() < 10) {
    part->set_motion(text.substr(0, colon));
    part->set_segment(std::stoi(segment));
    part->set_has_segment(true);
  } else {
    part->set_motion(text);
  }
}

// True when `path` (URL path, decoded) names a file under the static
// directory: segments of letters, digits, '-', '_' and '.', none starting
// with '.', so no "..", hidden file or absolute path can be reached.
bool SafeRelativePath(const std::string& path, std::string* relative) {
  if (path.empty() || path[0] != '/') return false;
  std::string rel = path.substr(1);
  if (rel.empty()) rel = "index.html";
  std::stringstream parts(rel);
  std::string part;
  int count = 0;
  while (std::getline(parts, part, '/')) {
    ++count;
    if (part.empty() || part[0] == '.') return false;
    for (char c : part) {
      const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                      (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.';
      if (!ok) return false;
    }
  }
  if (count == 0 || rel.back() == '/') return false;
  *relative = rel;
  return true;
}

// "localhost", an IPv4 address in 127.0.0.0/8, or ::1.
bool IsLoopbackHost(const std::string& host) {
  if (host == "localhost") return true;
  in_addr v4;
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6;
  return inet_pton(AF_INET6, host.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

// The host name of a Host header ("h:80" -> "h", "[::1]:80" -> "::1").
std::string HostHeaderName(const std::string& header) {
  if (!header.empty() && header[0] == '[') {
    const size_t close = header.find(']');
    return close == std::string::npos ? header : header.substr(1, close - 1);
  }
  return header.substr(0, header.find(':'));
}

// `text` with every %XX escape decoded ('+' stays '+', as in a URL path).
std::string PercentDecoded(const std::string& text) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '%' && i + 2 < text.size() &&
        std::isxdigit(static_cast<unsigned char>(text[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(text[i + 2]))) {
      out.push_back(static_cast<char>(std::stoi(text.substr(i + 1, 2), nullptr, 16)));
      i += 2;
    } else {
      out.push_back(text[i]);
    }
  }
  return out;
}

// Splits the raw target of /api/motions/NAME[/WHAT][?query] into the decoded
// NAME and WHAT ("" for the motion itself). NAME is decoded only after the
// split, so a name holding '/' (sent as %2F) stays one name. False when the
// target has no NAME.
bool SplitMotionTarget(const std::string& target, std::string* name, std::string* what) {
  static const std::string kPrefix = "/api/motions/";
  const std::string path = target.substr(0, target.find('?'));
  if (path.compare(0, kPrefix.size(), kPrefix) != 0) return false;
  const size_t slash = path.find('/', kPrefix.size());
  *name = PercentDecoded(path.substr(kPrefix.size(), slash - kPrefix.size()));
  *what = slash == std::string::npos ? "" : PercentDecoded(path.substr(slash + 1));
  return !name->empty();
}

const char* ContentType(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".png") return "image/png";
  if (ext == ".json") return "application/json";
  if (ext == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

}  // namespace

bool ParseHttpAddress(const std::string& text, std::string* host, int* port) {
  std::string host_part = "127.0.0.1";
  std::string port_part = text;
  const size_t colon = text.rfind(':');
  if (colon != std::string::npos) {
    host_part = text.substr(0, colon);
    port_part = text.substr(colon + 1);
    if (host_part.size() >= 2 && host_part.front() == '[' && host_part.back() == ']') {
      host_part = host_part.substr(1, host_part.size() - 2);
    }
    if (host_part.empty()) return false;
  }
  if (port_part.empty() || port_part.size() > 5 ||
      port_part.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  *port = std::atoi(port_part.c_str());
  *host = host_part;
  return *port <= 65535;
}

namespace {

grpc::ChannelArguments UnlimitedMessages() {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  args.SetMaxSendMessageSize(-1);
  return args;
}

}  // namespace

HttpGateway::HttpGateway(grpc::Server* grpc_server, MotionStore* store, HttpOptions options)
    : HttpGateway(grpc_server->InProcessChannel(UnlimitedMessages()), store,
                  std::move(options)) {}

HttpGateway::HttpGateway(std::shared_ptr<grpc::Channel> channel, MotionStore* store,
                         HttpOptions options)
    : stub_(v1::MotionDb::NewStub(std::move(channel))),
      store_(store),
      options_(std::move(options)),
      http_(std::make_unique<httplib::Server>()) {
  Route();
}

HttpGateway::~HttpGateway() { Stop(); }

void HttpGateway::Route() {
  http_->set_payload_max_length(static_cast<size_t>(options_.max_body_bytes));
  // httplib's default adds SO_REUSEPORT, which would let a second server
  // silently share a port already serving; a busy port must be an error.
  http_->set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  // Statuses httplib sets itself (413 oversize body, 404 no route, 400
  // malformed request) get the API's JSON error body too.
  http_->set_error_handler(httplib::Server::HandlerWithResponse(
      [](const httplib::Request&, httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    grpc::StatusCode code = grpc::StatusCode::INVALID_ARGUMENT;
    std::string message = "bad request";
    if (res.status == 413) {
      code = grpc::StatusCode::RESOURCE_EXHAUSTED;
      message = "request body exceeds the upload limit";
    } else if (res.status == 404) {
      code = grpc::StatusCode::NOT_FOUND;
      message = "no such path";
    } else if (res.status >= 500) {
      code = grpc::StatusCode::INTERNAL;
      message = "internal error";
    }
    res.set_content(ErrorJson(grpc::Status(code, message)), "application/json");
    return httplib::Server::HandlerResponse::Handled;
  }));
  http_->set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
        SendError(res, grpc::Status(grpc::StatusCode::INTERNAL, "internal error"));
      });
  // On a loopback address only loopback names are answered: a web page
  // whose name was rebound to 127.0.0.1 (DNS rebinding) must not read the API.
  http_->set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    if (!loopback_ || IsLoopbackHost(HostHeaderName(req.get_header_value("Host")))) {
      return httplib::Server::HandlerResponse::Unhandled;
    }
    res.status = 403;
    res.set_content(ErrorJson(grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                                           "Host must be a loopback name on a loopback listener")),
                    "application/json");
    return httplib::Server::HandlerResponse::Handled;
  });
  using Req = const httplib::Request&;
  using Res = httplib::Response&;
  http_->Get("/api/motions", [this](Req req, Res res) { HandleList(req, res); });
  // The routes below /api/motions/NAME are told apart on the raw target
  // (SplitMotionTarget): the path httplib matches is decoded, and a stored
  // name may hold '/' (ingest --names path).
  http_->Get("/api/motions/.+", [this](Req req, Res res) { HandleMotion(req, res); });
  http_->Post("/api/query", [this](Req req, Res res) { HandleQuery(req, res); });
  http_->Get("/.*", [this](Req req, Res res) { HandleStatic(req, res); });
}

Status HttpGateway::Start(const std::string& host, int port, int* bound_port) {
  const int bound = port == 0 ? http_->bind_to_any_port(host)
                              : (http_->bind_to_port(host, port) ? port : -1);
  if (bound <= 0) {
    return Status::IOError("cannot listen on " + host + ":" + std::to_string(port));
  }
  *bound_port = bound;
  loopback_ = IsLoopbackHost(host);
  thread_ = std::thread([this] {
    http_->listen_after_bind();
    listen_returned_ = true;
  });
  // stop() only acts on a running server: a Stop() right after Start()
  // must not leave the thread blocked in accept().
  while (!http_->is_running() && !listen_returned_) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return Status::OK();
}

void HttpGateway::Stop() {
  http_->stop();
  std::lock_guard<std::mutex> lock(stop_mu_);
  if (thread_.joinable()) thread_.join();
}

void HttpGateway::HandleMotion(const httplib::Request& req, httplib::Response& res) {
  std::string motion, what;
  if (!SplitMotionTarget(req.target, &motion, &what)) {
    return SendError(res, grpc::Status(grpc::StatusCode::NOT_FOUND, "no such path"));
  }
  if (what.empty()) return HandleGet(req, res, motion);
  if (what == "frames") return HandleFrames(req, res, motion);
  if (what == "recording") return HandleRecording(req, res, motion);
  if (what == "extend") return HandleExtend(req, res, motion);
  if (what == "generate") return HandleGenerate(req, res, motion);
  SendError(res, grpc::Status(grpc::StatusCode::NOT_FOUND, "no such path"));
}

void HttpGateway::HandleList(const httplib::Request& req, httplib::Response& res) {
  grpc::ClientContext ctx;
  grpc::Status st = PrepareContext(req, &ctx);
  v1::ListMotionsRequest request;
  request.set_label_filter(req.get_param_value("label"));
  request.set_page_token(req.get_param_value("page_token"));
  if (st.ok() && req.has_param("page_size")) {
    int page_size = 0;
    st = IntParam(req, "page_size", &page_size);
    request.set_page_size(page_size);
  }
  v1::ListMotionsReply reply;
  if (st.ok()) st = stub_->ListMotions(&ctx, request, &reply);
  if (!st.ok()) return SendError(res, st);
  SendJson(res, ListReplyToJson(reply));
}

void HttpGateway::HandleGet(const httplib::Request& req, httplib::Response& res,
                            const std::string& motion) {
  grpc::ClientContext ctx;
  grpc::Status st = PrepareContext(req, &ctx);
  v1::GetMotionRequest request;
  request.set_motion(motion);
  v1::MotionInfo info;
  if (st.ok()) st = stub_->GetMotion(&ctx, request, &info);
  if (!st.ok()) return SendError(res, st);
  SendJson(res, MotionInfoToJson(info));
}

void HttpGateway::HandleFrames(const httplib::Request& req, httplib::Response& res,
                               const std::string& motion) {
  grpc::ClientContext ctx;
  grpc::Status st = PrepareContext(req, &ctx);
  v1::ReconstructRequest request;
  request.set_motion(motion);
  if (st.ok() && req.has_param("segment")) {
    int segment = 0;
    st = IntParam(req, "segment", &segment);
    request.set_segment(segment);
    request.set_has_segment(true);
  }
  if (!st.ok()) return SendError(res, st);
  SendFramesStream(stub_->Reconstruct(&ctx, request), res);
}

void HttpGateway::HandleExtend(const httplib::Request& req, httplib::Response& res,
                               const std::string& motion) {
  grpc::ClientContext ctx;
  grpc::Status st = PrepareContext(req, &ctx);
  v1::ExtendRequest request;
  request.set_motion(motion);
  double seconds = 0.0;
  if (st.ok()) st = DoubleParam(req, "seconds", &seconds);
  request.set_seconds(seconds);
  if (st.ok() && req.has_param("from_frame")) {
    int from_frame = 0;
    st = IntParam(req, "from_frame", &from_frame);
    request.set_from_frame(from_frame);
  }
  if (!st.ok()) return SendError(res, st);
  SendFramesStream(stub_->Extend(&ctx, request), res);
}

void HttpGateway::HandleGenerate(const httplib::Request& req, httplib::Response& res,
                                 const std::string& motion) {
  grpc::ClientContext ctx;
  grpc::Status st = PrepareContext(req, &ctx);
  v1::GenerateRequest request;
  AddGeneratePart(motion, &request);
  if (st.ok() && req.has_param("segment")) {
    int segment = 0;
    st = IntParam(req, "segment", &segment);
    request.mutable_parts(0)->set_segment(segment);
    request.mutable_parts(0)->set_has_segment(true);
  }
  // Unset parameters stay unset, so the service's defaults apply.
  auto optional_number = [&](const char* name, void (v1::GenerateRequest::*set)(double)) {
    double value = 0.0;
    if (!st.ok() || !req.has_param(name)) return;
    st = DoubleParam(req, name, &value);
    (request.*set)(value);
  };
  optional_number("tempo", &v1::GenerateRequest::set_tempo);
  optional_number("seconds", &v1::GenerateRequest::set_seconds);
  optional_number("transition", &v1::GenerateRequest::set_transition_s);
  // then=B,C:1 continues with B, then segment 1 of C.
  std::stringstream then(req.get_param_value("then"));
  for (std::string item; std::getline(then, item, ',');) {
    if (!item.empty()) AddGeneratePart(item, &request);
  }
  if (!st.ok()) return SendError(res, st);
  SendFramesStream(stub_->Generate(&ctx, request), res,
                   [](const v1::ReconstructChunk& head, json* out) {
                     json parts = json::array();
                     for (const v1::GeneratedPart& p : head.generated()) {
                       parts.push_back({{"motion", p.motion()}, {"segment", p.segment()},
                                        {"frequencies_hz", p.frequencies_hz()},
                                        {"stored_frequencies_hz", p.stored_frequencies_hz()},
                                        {"first_frame", p.first_frame()},
                                        {"end_frame", p.end_frame()},
                                        {"switch_start", p.switch_start()},
                                        {"switch_end", p.switch_end()}});
                     }
                     (*out)["generated"] = std::move(parts);
                   });
}

void HttpGateway::HandleRecording(const httplib::Request& req, httplib::Response& res,
                                  const std::string& motion) {
  // The GetMotion call decides auth and existence, exactly as for gRPC;
  // only then is the recording read.
  grpc::ClientContext ctx;
  grpc::Status st = PrepareContext(req, &ctx);
  v1::GetMotionRequest request;
  request.set_motion(motion);
  v1::MotionInfo info;
  if (st.ok()) st = stub_->GetMotion(&ctx, request, &info);
  if (!st.ok()) return SendError(res, st);
  StoredMotion stored;
  Motion kept;
  const Status read = store_->GetRecording(info.name(), &stored, &kept);
  if (!read.ok()) {
    return SendError(res, ToGrpcStatus(read));
  }
  const Eigen::MatrixXd& recording = kept.positions;
  const std::vector<std::string> names(info.point_names().begin(), info.point_names().end());
  if (recording.cols() != static_cast<Eigen::Index>(names.size() * 3)) {
    return SendError(res, grpc::Status(grpc::StatusCode::INTERNAL,
                                       "recording does not match the motion's points"));
  }
  // Row-major frames, as Reconstruct sends them.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows =
      recording;
  SendJson(res, FramesToJson(names, info.fps(), 0, static_cast<int>(rows.rows()), rows.data()));
}

void HttpGateway::HandleQuery(const httplib::Request& req, httplib::Response& res) {
  grpc::ClientContext ctx;
  grpc::Status st = PrepareContext(req, &ctx);
  v1::QueryRequest request;
  v1::QueryReply reply;
  grpc::Status parsed = st.ok() ? QueryRequestFromJson(req.body, &request) : st;
  if (st.ok() && !parsed.ok()) {
    // The token comes before the body, as in gRPC: the service checks it
    // first, so an empty query tells whether this caller sees body errors.
    grpc::ClientContext probe;
    PrepareContext(req, &probe);
    const grpc::Status auth = stub_->Query(&probe, v1::QueryRequest(), &reply);
    st = auth.error_code() == grpc::StatusCode::UNAUTHENTICATED ? auth : parsed;
  }
  if (st.ok()) st = stub_->Query(&ctx, request, &reply);
  if (!st.ok()) return SendError(res, st);
  SendJson(res, QueryReplyToJson(reply));
}

void HttpGateway::HandleStatic(const httplib::Request& req, httplib::Response& res) {
  std::string relative;
  const grpc::Status not_found(grpc::StatusCode::NOT_FOUND, "no such file");
  if (req.path.rfind("/api/", 0) == 0 || !SafeRelativePath(req.path, &relative)) {
    return SendError(res, not_found);
  }
  const std::filesystem::path file = std::filesystem::path(options_.static_dir) / relative;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) return SendError(res, not_found);
  std::ifstream in(file, std::ios::binary);
  std::ostringstream data;
  data << in.rdbuf();
  if (!in) return SendError(res, not_found);
  res.status = 200;
  res.set_content(data.str(), ContentType(relative));
}

}  // namespace motiondb
