// motiondb-server: serves a MotionDB database over gRPC (CONTRACT.md).
// Exit codes: 0 clean shutdown, 1 runtime error, 2 usage error.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <grpc/support/log.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <absl/synchronization/mutex.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>

#include "core/io/motion_io.h"
#include "index/motion_store.h"
#include "server/service.h"

namespace {

constexpr char kUsage[] =
    "usage: motiondb-server [--db PATH] [--listen HOST:PORT] [--token TOKEN]\n"
    "                       [--tls-cert FILE --tls-key FILE] [--threads N]\n"
    "                       [--max-upload-mb N] [--max-streams N] [--max-frames N]\n"
    "                       [--index kdtree|flann] [--fit-priority idle|low|normal]\n"
    "                       [--help]\n"
    "\n"
    "Serves the MotionDB gRPC API (proto/motiondb.proto) over the database PATH.\n"
    "  --db PATH          SQLite database, created if missing (default ./motiondb.sqlite)\n"
    "  --listen HOST:PORT address to bind (default 127.0.0.1:50051; port 0 picks one)\n"
    "  --token TOKEN      require metadata 'authorization: Bearer TOKEN' on every\n"
    "                     MotionDb RPC (health checks stay open)\n"
    "  --tls-cert FILE    PEM certificate chain; serve TLS (needs --tls-key)\n"
    "  --tls-key FILE     PEM private key (needs --tls-cert)\n"
    "  --threads N        fits (ingest, query by clip) run at once (default: CPUs - 1,\n"
    "                     at least 1: a core stays free for queries)\n"
    "  --fit-priority P   CPU priority of the ingest fit threads: idle (SCHED_IDLE,\n"
    "                     default: queries always go first), low (nice 19) or normal\n"
    "  --max-upload-mb N  largest accepted upload in MiB (default 256)\n"
    "  --max-streams N    Ingest/Reconstruct streams at once (default 64)\n"
    "  --max-frames N     most frames per uploaded motion (default 2000000)\n"
    "  --index KIND       k-NN index: kdtree (own tree, default) or flann\n"
    "                     (FLANN KDTreeSingleIndex trees: same exact results)\n"
    "Prints 'listening on HOST:PORT' when ready; SIGTERM/SIGINT shut down cleanly.\n";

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
  motiondb::FitPriority fit_priority = motiondb::FitPriority::kIdle;
};

[[noreturn]] void UsageError(const std::string& message) {
  std::cerr << "motiondb-server: " << message << " (see --help)" << std::endl;
  std::exit(2);
}

int ParseInt(const std::string& flag, const std::string& value, int lo, int hi) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(value.c_str(), &end, 10);
  if (value.empty() || end == nullptr || *end != '\0' || errno != 0 || v < lo || v > hi) {
    UsageError(flag + " must be an integer in " + std::to_string(lo) + ".." +
               std::to_string(hi) + " (got '" + value + "')");
  }
  return static_cast<int>(v);
}

Flags ParseFlags(int argc, char** argv) {
  Flags flags;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      std::exit(0);
    }
    if (arg.rfind("--", 0) != 0) UsageError("unexpected argument '" + arg + "'");
    std::string value;
    bool has_value = false;
    const size_t eq = arg.find('=');
    if (eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
      has_value = true;
    }
    auto take = [&]() -> std::string {
      if (has_value) return value;
      if (i + 1 >= argc) UsageError(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--db") {
      flags.db = take();
      if (flags.db.empty()) UsageError("--db needs a path");
    } else if (arg == "--listen") {
      flags.listen = take();
    } else if (arg == "--token") {
      flags.token = take();
      if (flags.token.empty()) UsageError("--token must not be empty");
    } else if (arg == "--tls-cert") {
      flags.tls_cert = take();
    } else if (arg == "--tls-key") {
      flags.tls_key = take();
    } else if (arg == "--threads") {
      flags.threads = ParseInt(arg, take(), 1, 4096);
    } else if (arg == "--max-upload-mb") {
      flags.max_upload_mb = ParseInt(arg, take(), 1, 16384);
    } else if (arg == "--max-streams") {
      flags.max_streams = ParseInt(arg, take(), 1, 100000);
    } else if (arg == "--max-frames") {
      flags.max_frames = ParseInt(arg, take(), 1, 1000000000);
    } else if (arg == "--index") {
      flags.index = take();
      if (flags.index != "flann" && flags.index != "kdtree") {
        UsageError("--index must be flann or kdtree (got '" + flags.index + "')");
      }
    } else if (arg == "--fit-priority") {
      const std::string priority = take();
      if (!motiondb::ParseFitPriority(priority, &flags.fit_priority)) {
        UsageError("--fit-priority must be idle, low or normal (got '" + priority + "')");
      }
    } else {
      UsageError("unknown flag " + arg);
    }
  }
  if (flags.tls_cert.empty() != flags.tls_key.empty()) {
    UsageError("--tls-cert and --tls-key must be given together");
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

}  // namespace

int main(int argc, char** argv) {
  // Debian builds abseil with mutex deadlock detection on, which records a
  // lock graph on every absl::Mutex acquisition inside gRPC: 3-5% of the
  // server's CPU under query load (perf, bench/load_bench).
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  const Flags flags = ParseFlags(argc, argv);
  std::string host;
  int port = 0;
  if (!SplitHostPort(flags.listen, &host, &port)) {
    UsageError("--listen must be HOST:PORT (got '" + flags.listen + "')");
  }

  std::shared_ptr<grpc::ServerCredentials> credentials;
  if (!flags.tls_cert.empty()) {
    grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
    motiondb::Status st = motiondb::ReadFileBytes(flags.tls_cert, &pair.cert_chain);
    if (st.ok()) st = motiondb::ReadFileBytes(flags.tls_key, &pair.private_key);
    if (!st.ok()) {
      std::cerr << "motiondb-server: " << st.message() << std::endl;
      return 2;
    }
    grpc::SslServerCredentialsOptions ssl;
    ssl.pem_key_cert_pairs.push_back(std::move(pair));
    credentials = grpc::SslServerCredentials(ssl);
  } else {
    credentials = grpc::InsecureServerCredentials();
  }

  InstallSignalHandlers();

  std::unique_ptr<motiondb::MotionStore> store;
  motiondb::StoreOptions store_options;
  store_options.index = flags.index;
  motiondb::Status st =
      motiondb::MotionStore::Open(flags.db, store_options, &store);
  if (!st.ok()) {
    std::cerr << "motiondb-server: " << st.message() << std::endl;
    return 1;
  }

  motiondb::ServiceOptions options;
  options.max_upload_bytes = int64_t{flags.max_upload_mb} << 20;
  options.fit_workers = flags.threads;
  options.fit_priority = flags.fit_priority;
  options.max_concurrent_streams = flags.max_streams;
  options.max_frames = flags.max_frames;
  options.token = flags.token;
  auto service = std::make_unique<motiondb::MotionDbService>(store.get(), options);

  gpr_set_log_function(GrpcLog);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int selected_port = 0;
  // gRPC defaults to SO_REUSEPORT, which would let a second server silently
  // share a port that is already serving; a busy port must be an error.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  // Calls in flight per client connection. Beyond it HTTP/2 makes the client
  // queue its calls, so an overloaded server's memory stays flat instead of
  // holding every waiting call (load_bench at 2x capacity: +55 MiB/s).
  builder.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS, kMaxCallsPerConnection);
  builder.AddListeningPort(flags.listen, credentials, &selected_port);
  builder.RegisterService(service.get());
  // A clip query carries its whole file in one message; ingest chunks are
  // smaller. Leave 1 MiB for the rest of the message.
  const int64_t max_message = options.max_upload_bytes + (int64_t{1} << 20);
  builder.SetMaxReceiveMessageSize(
      static_cast<int>(std::min<int64_t>(max_message, INT_MAX)));
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || selected_port == 0) {
    const std::string reason = HeldOsError();
    std::cerr << "motiondb-server: cannot listen on " << flags.listen
              << (reason.empty() ? "" : ": " + reason) << std::endl;
    return 1;
  }
  ReleaseGrpcLog();
  if (auto* health = server->GetHealthCheckService()) {
    health->SetServingStatus("motiondb.v1.MotionDb", true);
  }

  std::thread shutdown_thread([&server] {
    WaitForSignal();
    if (auto* health = server->GetHealthCheckService()) {
      health->SetServingStatus(false);
    }
    // In-flight calls get a moment to finish, then are cancelled.
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(3));
  });

  std::cout << "listening on " << host << ":" << selected_port << std::endl;
  std::cout.flush();

  server->Wait();
  shutdown_thread.join();
  server.reset();
  service.reset();
  store.reset();  // closes the catalog (WAL checkpoint) after the last call
  return 0;
}
