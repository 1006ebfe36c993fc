#include "clients/cli/client.h"

#include <chrono>
#include <cstdlib>
#include <iostream>

#include "clients/cli/command_util.h"
#include "core/model/fit.h"
#include "core/io/motion_io.h"

namespace motiondb {
namespace cli {

void AddClientFlags(FlagParser* flags) {
  flags->AddValue("--server", "HOST:PORT",
                  std::string("server address (default $MOTIONDB_SERVER or ") +
                      kDefaultServer + ")");
  flags->AddValue("--token", "TOKEN",
                  "send 'authorization: Bearer TOKEN' (default "
                  "$MOTIONDB_TOKEN)");
  flags->AddValue("--tls-ca", "FILE",
                  "use TLS, trusting the PEM root certificates in FILE");
  flags->AddValue("--timeout", "SECONDS",
                  "deadline per request (default: none)");
}

const char* GrpcCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "OK";
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::UNKNOWN: return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS: return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED: return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED: return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE: return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED: return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS: return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    default: return "UNKNOWN";
  }
}

int ReportRpcError(const grpc::Status& status) {
  std::cerr << "motiondb: " << GrpcCodeName(status.error_code()) << ": "
            << status.error_message() << "\n";
  return status.error_code() == grpc::StatusCode::INVALID_ARGUMENT ? kExitUsage
                                                                   : kExitRuntime;
}

void AddFitFlags(FlagParser* flags) {
  flags->AddValue("--oscillators", "N", "fit: oscillator centers");
  flags->AddValue("--satellites", "M", "fit: satellites per segment");
  flags->AddValue("--basis", "KIND", "fit: paper|torus|harmonic|polynomial");
  flags->AddValue("--segments", "none|auto|F1,...",
                  "fit: one segment, cut where the motion changes (default), "
                  "or interior cut frames");
}

bool FitSettingsFromFlags(const FlagParser& flags, v1::FitSettings* fit,
                          std::string* error) {
  long long n = 0;
  if (flags.Has("--oscillators")) {
    if (!ParseIntFlag("--oscillators", flags.Get("--oscillators"), 1, 16, &n,
                      error)) {
      return false;
    }
    fit->set_oscillators(static_cast<int>(n));
  }
  if (flags.Has("--satellites")) {
    if (!ParseIntFlag("--satellites", flags.Get("--satellites"), 1, 1000000,
                      &n, error)) {
      return false;
    }
    fit->set_satellites(static_cast<int>(n));
  }
  if (flags.Has("--basis")) {
    BasisKind kind;
    if (!ParseBasisKind(flags.Get("--basis"), &kind)) {
      *error = "--basis: unknown basis '" + flags.Get("--basis") +
               "' (expected paper, torus, harmonic or polynomial)";
      return false;
    }
    fit->set_basis(BasisKindName(kind));
  }
  const std::string segments = flags.Get("--segments", "auto");
  if (segments == "auto" || segments == "none") {
    fit->set_segments(segments);
  } else {
    std::vector<int> cuts;
    if (!ParseIntListFlag("--segments", segments, &cuts, error)) return false;
    for (int c : cuts) fit->add_cuts(c);
    fit->set_segments("cuts");
  }
  return true;
}



std::unique_ptr<Client> Client::FromFlags(const FlagParser& flags,
                                          std::string* error) {
  std::unique_ptr<Client> client(new Client());
  const char* env_server = std::getenv("MOTIONDB_SERVER");
  const char* env_token = std::getenv("MOTIONDB_TOKEN");
  client->target_ = flags.Get(
      "--server", env_server != nullptr && env_server[0] != '\0'
                      ? env_server
                      : kDefaultServer);
  if (client->target_.empty()) {
    *error = "--server: an address HOST:PORT is required";
    return nullptr;
  }
  client->token_ =
      flags.Get("--token", env_token != nullptr ? env_token : "");
  if (flags.Has("--timeout") &&
      !ParseDoubleFlag("--timeout", flags.Get("--timeout"), 0.001, 86400.0,
                       &client->timeout_s_, error)) {
    return nullptr;
  }
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (flags.Has("--tls-ca")) {
    grpc::SslCredentialsOptions ssl;
    Status st = ReadFileBytes(flags.Get("--tls-ca"), &ssl.pem_root_certs);
    if (!st.ok()) {
      *error = "--tls-ca: " + st.message();
      return nullptr;
    }
    creds = grpc::SslCredentials(ssl);
  } else {
    creds = grpc::InsecureChannelCredentials();
  }
  grpc::ChannelArguments args;
  // Listings of large catalogs and uploaded clips can exceed gRPC's 4 MiB
  // default; the server bounds what it sends.
  args.SetMaxReceiveMessageSize(512 << 20);
  args.SetMaxSendMessageSize(512 << 20);
  client->channel_ = grpc::CreateCustomChannel(client->target_, creds, args);
  client->stub_ = v1::MotionDb::NewStub(client->channel_);
  return client;
}

void Client::PrepareNoDeadline(grpc::ClientContext* context) const {
  if (!token_.empty()) {
    context->AddMetadata("authorization", "Bearer " + token_);
  }
}

void Client::Prepare(grpc::ClientContext* context) const {
  PrepareNoDeadline(context);
  if (timeout_s_ > 0) {
    context->set_deadline(
        std::chrono::system_clock::now() +
        std::chrono::microseconds(static_cast<int64_t>(timeout_s_ * 1e6)));
  }
}

std::unique_ptr<Client> Connect(const FlagParser& flags, int* rc) {
  std::string error;
  std::unique_ptr<Client> client = Client::FromFlags(flags, &error);
  if (client == nullptr) *rc = UsageError(flags.command(), error);
  return client;
}

}  // namespace cli
}  // namespace motiondb
