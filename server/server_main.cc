// motiondb-server: serves a MotionDB database over gRPC (CONTRACT.md).
// Exit codes: 0 clean shutdown, 1 runtime error, 2 usage error.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <grpc/support/log.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <absl/synchronization/mutex.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>

#include "core/io/motion_io.h"
#include "index/motion_store.h"
#include "server/http_gateway.h"
#include "server/open_progress.h"
#include "server/service.h"

namespace {

// See GRPC_ARG_MAX_CONCURRENT_STREAMS below; enough for `ingest --jobs 64`.
constexpr int kMaxCallsPerConnection = 100;

struct Flags {
  std::string db = "./motiondb.sqlite";
  std::string listen = "127.0.0.1:50051";
  std::string token;
  std::string tls_cert;
  std::string tls_key;
  int threads = 0;
  int max_upload_mb = 256;
  int max_streams = 64;
  int max_frames = 2000000;
  std::string index = "kdtree";
  std::string fit_priority = "idle";
  std::string http;       // "" = no HTTP endpoint
  std::string http_root;  // "" = viewer/ beside the executable
  std::string test_hold_open;  // tests: the open waits until this file exists
};

[[noreturn]] void UsageError(const std::string& message) {
  std::cerr << "motiondb-server: " << message << " (see --help)" << std::endl;
  std::exit(2);
}

// Rejects an empty value with `what` (CLI11 prefixes the flag name).
CLI::Validator NonEmpty(const std::string& what) {
  return CLI::Validator(
      [what](std::string& value) { return value.empty() ? what : std::string(); },
      "", "NonEmpty");
}

// Parses argv; prints --help and exits 0, or prints a usage error and
// exits 2.
Flags ParseFlags(int argc, char** argv) {
  Flags flags;
  CLI::App app("Serves the MotionDB gRPC API (proto/motiondb.proto) over the database "
               "PATH.\nListens at once, answering health checks NOT_SERVING and RPCs "
               "UNAVAILABLE while the database opens (with 'opening: ...' progress "
               "lines), then prints 'listening on HOST:PORT' when ready; SIGTERM/SIGINT "
               "shut down cleanly.",
               "motiondb-server");
  app.add_option("--db", flags.db, "SQLite database, created if missing")
      ->type_name("PATH")->capture_default_str()->check(NonEmpty("needs a path"));
  app.add_option("--listen", flags.listen, "address to bind (port 0 picks one)")
      ->type_name("HOST:PORT")->capture_default_str();
  app.add_option("--token", flags.token,
                 "require metadata 'authorization: Bearer TOKEN' on every MotionDb "
                 "RPC (health checks stay open)")
      ->type_name("TOKEN")->check(NonEmpty("must not be empty"));
  CLI::Option* cert = app.add_option("--tls-cert", flags.tls_cert,
                                     "PEM certificate chain; serve TLS")->type_name("FILE");
  CLI::Option* key = app.add_option("--tls-key", flags.tls_key, "PEM private key")
                         ->type_name("FILE");
  cert->needs(key);
  key->needs(cert);
  app.add_option("--threads", flags.threads,
                 "fits (ingest, query by clip) run at once (default: CPUs - 1, at "
                 "least 1: a core stays free for queries)")
      ->check(CLI::Range(1, 4096));
  app.add_option("--fit-priority", flags.fit_priority,
                 "CPU priority of the ingest fit threads: idle (SCHED_IDLE: queries "
                 "always go first), low (nice 19) or normal")
      ->capture_default_str()->check(CLI::IsMember({"idle", "low", "normal"}));
  app.add_option("--max-upload-mb", flags.max_upload_mb, "largest accepted upload in MiB")
      ->capture_default_str()->check(CLI::Range(1, 16384));
  app.add_option("--max-streams", flags.max_streams, "Ingest/Reconstruct streams at once")
      ->capture_default_str()->check(CLI::Range(1, 100000));
  app.add_option("--max-frames", flags.max_frames, "most frames per uploaded motion")
      ->capture_default_str()->check(CLI::Range(1, 1000000000));
  app.add_option("--index", flags.index,
                 "k-NN index: kdtree (own tree) or flann (FLANN KDTreeSingleIndex "
                 "trees: same exact results)")
      ->type_name("KIND")->capture_default_str()->check(CLI::IsMember({"kdtree", "flann"}));
  app.add_option("--http", flags.http,
                 "also serve the browser viewer and its JSON API here (PORT alone "
                 "binds 127.0.0.1; same --token, as an 'Authorization: Bearer' "
                 "header); prints 'http on HOST:PORT' when ready")
      ->type_name("HOST:PORT");
  app.add_option("--http-root", flags.http_root,
                 "the viewer's files (default: viewer/ beside this executable)")
      ->type_name("DIR")->check(CLI::ExistingDirectory);
  // Hidden (no group): lets a test see the server while its store opens.
  app.add_option("--test-hold-open", flags.test_hold_open,
                 "tests: hold the store's open at its first progress report until "
                 "FILE exists")
      ->type_name("FILE")->group("");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    std::exit(0);
  } catch (const CLI::ParseError& e) {
    UsageError(e.what());
  }
  return flags;
}

// Splits "HOST:PORT" (HOST may be "[v6]"); false when malformed.
bool SplitHostPort(const std::string& address, std::string* host, int* port) {
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= address.size()) return false;
  const std::string port_text = address.substr(colon + 1);
  if (port_text.find_first_not_of("0123456789") != std::string::npos ||
      port_text.size() > 5) {
    return false;
  }
  *port = std::atoi(port_text.c_str());
  *host = address.substr(0, colon);
  return *port <= 65535;
}

// Self-pipe: the signal handler only writes a byte; a thread does the work.
int g_signal_pipe[2] = {-1, -1};

void OnSignal(int /*signo*/) {
  const char byte = 1;
  const int saved = errno;
  // Nothing to do on failure: the pipe is full, so a shutdown is pending.
  ssize_t ignored = write(g_signal_pipe[1], &byte, 1);
  (void)ignored;
  errno = saved;
}

void InstallSignalHandlers() {
  if (pipe(g_signal_pipe) != 0) {
    std::cerr << "motiondb-server: pipe: " << std::strerror(errno) << std::endl;
    std::exit(1);
  }
  fcntl(g_signal_pipe[1], F_SETFL, O_NONBLOCK);
  struct sigaction sa;
  std::memset(&sa, 0, sizeof(sa));
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

// Makes WaitForSignal return as a signal would.
void RequestShutdown() { OnSignal(0); }

// Blocks until a signal arrives (or the pipe is closed).
void WaitForSignal() {
  char byte;
  while (true) {
    const ssize_t n = read(g_signal_pipe[0], &byte, 1);
    if (n < 0 && errno == EINTR) continue;
    return;
  }
}

// gRPC's own log: held back while the server starts (a bind failure is
// reported by us in one line, with the OS reason taken from it), printed
// one line per message afterwards.
std::mutex g_log_mu;
bool g_log_held = true;
std::string g_held_log;

void GrpcLog(gpr_log_func_args* args) {
  std::lock_guard<std::mutex> lock(g_log_mu);
  if (g_log_held) {
    g_held_log += args->message;
    g_held_log += '\n';
    return;
  }
  std::fprintf(stderr, "grpc %s %s:%d] %s\n", gpr_log_severity_string(args->severity),
               args->file, args->line, args->message);
}

// The OS error gRPC reported while the log was held ("Address already in
// use"), or "".
std::string HeldOsError() {
  std::lock_guard<std::mutex> lock(g_log_mu);
  const std::string key = "os_error:\"";
  const size_t at = g_held_log.find(key);
  if (at == std::string::npos) return "";
  const size_t end = g_held_log.find('"', at + key.size());
  if (end == std::string::npos) return "";
  return g_held_log.substr(at + key.size(), end - at - key.size());
}

void ReleaseGrpcLog() {
  std::lock_guard<std::mutex> lock(g_log_mu);
  g_log_held = false;
  g_held_log.clear();
}

// The server's credentials: TLS from the PEM files when given; exits 2
// when one cannot be read.
std::shared_ptr<grpc::ServerCredentials> MakeCredentials(const Flags& flags) {
  if (flags.tls_cert.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
  motiondb::Status st = motiondb::ReadFileBytes(flags.tls_cert, &pair.cert_chain);
  if (st.ok()) st = motiondb::ReadFileBytes(flags.tls_key, &pair.private_key);
  if (!st.ok()) {
    std::cerr << "motiondb-server: " << st.message() << std::endl;
    std::exit(2);
  }
  grpc::SslServerCredentialsOptions ssl;
  ssl.pem_key_cert_pairs.push_back(std::move(pair));
  return grpc::SslServerCredentials(ssl);
}

motiondb::ServiceOptions ServiceOptionsFrom(const Flags& flags) {
  motiondb::ServiceOptions options;
  options.max_upload_bytes = int64_t{flags.max_upload_mb} << 20;
  options.fit_workers = flags.threads;
  // Already checked to be one of the names ParseFitPriority knows.
  motiondb::ParseFitPriority(flags.fit_priority, &options.fit_priority);
  options.max_concurrent_streams = flags.max_streams;
  options.max_frames = flags.max_frames;
  options.token = flags.token;
  return options;
}

// Builds and starts the server on flags.listen; sets *port to the bound
// port. Null (and a message on stderr) when it cannot listen.
std::unique_ptr<grpc::Server> StartServer(
    const Flags& flags, const std::shared_ptr<grpc::ServerCredentials>& credentials,
    int64_t max_upload_bytes, motiondb::MotionDbService* service, int* port) {
  gpr_set_log_function(GrpcLog);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  *port = 0;
  // gRPC defaults to SO_REUSEPORT, which would let a second server silently
  // share a port that is already serving; a busy port must be an error.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  // Calls in flight per client connection. Beyond it HTTP/2 makes the client
  // queue its calls, so an overloaded server's memory stays flat instead of
  // holding every waiting call.
  builder.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS, kMaxCallsPerConnection);
  builder.AddListeningPort(flags.listen, credentials, port);
  builder.RegisterService(service);
  // A clip query carries its whole file in one message; ingest chunks are
  // smaller. Leave 1 MiB for the rest of the message.
  const int64_t max_message = max_upload_bytes + (int64_t{1} << 20);
  builder.SetMaxReceiveMessageSize(static_cast<int>(std::min<int64_t>(max_message, INT_MAX)));
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || *port == 0) {
    const std::string reason = HeldOsError();
    std::cerr << "motiondb-server: cannot listen on " << flags.listen
              << (reason.empty() ? "" : ": " + reason) << std::endl;
    return nullptr;
  }
  ReleaseGrpcLog();
  // NOT_SERVING, for the server ("") and the service by name, until the
  // store is open.
  if (auto* health = server->GetHealthCheckService()) {
    health->SetServingStatus("motiondb.v1.MotionDb", false);
    health->SetServingStatus(false);
  }
  return server;
}

// viewer/ in the folder of this executable (where the build puts it).
std::string DefaultHttpRoot() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "viewer";
  return (exe.parent_path() / "viewer").string();
}

// Starts the HTTP endpoint of --http and prints its line; null (and a
// message on stderr) when it cannot listen.
std::unique_ptr<motiondb::HttpGateway> StartHttp(const Flags& flags, grpc::Server* server,
                                                 motiondb::MotionStore* store,
                                                 int64_t max_upload_bytes) {
  std::string host;
  int port = 0;
  motiondb::ParseHttpAddress(flags.http, &host, &port);  // checked in main
  motiondb::HttpOptions options;
  options.static_dir = flags.http_root.empty() ? DefaultHttpRoot() : flags.http_root;
  // As gRPC's receive limit (StartServer): the upload plus 1 MiB.
  options.max_body_bytes = max_upload_bytes + (int64_t{1} << 20);
  auto gateway = std::make_unique<motiondb::HttpGateway>(server, store, options);
  int bound = 0;
  const motiondb::Status st = gateway->Start(host, port, &bound);
  if (!st.ok()) {
    std::cerr << "motiondb-server: --http: " << st.message() << std::endl;
    return nullptr;
  }
  const bool v6 = host.find(':') != std::string::npos;
  std::cout << "http on " << (v6 ? "[" + host + "]" : host) << ":" << bound << std::endl;
  return gateway;
}

// What the shutdown thread stops: the gRPC server, and the HTTP endpoint
// once the store is open.
struct Running {
  grpc::Server* server = nullptr;
  std::atomic<bool> stopping{false};
  std::mutex mu;
  motiondb::HttpGateway* http = nullptr;  // guarded by mu
};

// Waits for SIGTERM/SIGINT (or RequestShutdown), then stops `running`.
void StopOnSignal(Running* running) {
  WaitForSignal();
  running->stopping = true;
  {
    std::lock_guard<std::mutex> lock(running->mu);
    if (running->http != nullptr) running->http->Stop();
  }
  if (auto* health = running->server->GetHealthCheckService()) {
    health->SetServingStatus(false);
  }
  // In-flight calls get a moment to finish, then are cancelled.
  running->server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(3));
}

// Opens the store for `service`, printing its progress; a non-OK status
// when it fails or the server is stopping (running.stopping).
motiondb::Status OpenStore(const Flags& flags, motiondb::MotionDbService* service,
                           const Running& running,
                           std::unique_ptr<motiondb::MotionStore>* store) {
  motiondb::OpenReporter reporter(service, &std::cout, std::chrono::seconds(5));
  motiondb::StoreOptions options;
  options.index = flags.index;
  options.progress = [&](const motiondb::OpenProgress& p) {
    reporter.Report(p);
    std::error_code ec;
    while (!flags.test_hold_open.empty() && !running.stopping &&
           !std::filesystem::exists(flags.test_hold_open, ec)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return running.stopping ? motiondb::Status::FailedPrecondition("shutting down")
                            : motiondb::Status::OK();
  };
  return motiondb::MotionStore::Open(flags.db, options, store);
}

}  // namespace

int main(int argc, char** argv) {
  // Debian builds abseil with mutex deadlock detection on, which records a
  // lock graph on every absl::Mutex acquisition inside gRPC; the server
  // does not need it and it costs CPU under query load.
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  const Flags flags = ParseFlags(argc, argv);
  std::string host;
  int port = 0;
  if (!SplitHostPort(flags.listen, &host, &port)) {
    UsageError("--listen must be HOST:PORT (got '" + flags.listen + "')");
  }
  std::string http_host;
  int http_port = 0;
  if (!flags.http.empty() && !motiondb::ParseHttpAddress(flags.http, &http_host, &http_port)) {
    UsageError("--http must be HOST:PORT or PORT (got '" + flags.http + "')");
  }
  const std::shared_ptr<grpc::ServerCredentials> credentials = MakeCredentials(flags);
  InstallSignalHandlers();

  // The listener starts first, so that health checks see the open.
  const motiondb::ServiceOptions options = ServiceOptionsFrom(flags);
  auto service = std::make_unique<motiondb::MotionDbService>(options);
  int selected_port = 0;
  std::unique_ptr<grpc::Server> server =
      StartServer(flags, credentials, options.max_upload_bytes, service.get(), &selected_port);
  if (server == nullptr) return 1;
  const std::string address = host + ":" + std::to_string(selected_port);
  std::cout << "opening " << flags.db << "; health checks on " << address
            << " answer NOT_SERVING until it is open" << std::endl;
  Running running;
  running.server = server.get();
  std::thread shutdown_thread(StopOnSignal, &running);

  std::unique_ptr<motiondb::MotionStore> store;
  const motiondb::Status st = OpenStore(flags, service.get(), running, &store);
  std::unique_ptr<motiondb::HttpGateway> http;
  int code = 0;
  if (!st.ok() && !running.stopping) {
    std::cerr << "motiondb-server: " << st.message() << std::endl;
    code = 1;
  } else if (st.ok()) {
    service->SetStore(store.get());
    std::lock_guard<std::mutex> lock(running.mu);
    if (!running.stopping) {
      if (auto* health = server->GetHealthCheckService()) health->SetServingStatus(true);
      std::cout << "listening on " << address << std::endl;
      if (!flags.http.empty()) {
        http = StartHttp(flags, server.get(), store.get(), options.max_upload_bytes);
        running.http = http.get();
        if (http == nullptr) code = 1;
      }
    }
  }
  std::cout.flush();
  if (code != 0) RequestShutdown();

  server->Wait();
  shutdown_thread.join();
  http.reset();  // its handlers call through the server
  server.reset();
  service.reset();
  store.reset();  // closes the catalog (WAL checkpoint) after the last call
  return code;
}
