// Connection to a motiondb-server shared by the client commands: the
// --server/--token/--tls-ca/--timeout flags, per-call metadata, and the
// CONTRACT error line "motiondb: <CODE>: <message>".
#ifndef MOTIONDB_CLIENTS_CLI_CLIENT_H_
#define MOTIONDB_CLIENTS_CLI_CLIENT_H_

#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "clients/cli/command_line.h"
#include "motiondb.grpc.pb.h"
#include "proto/grpc_code_name.h"

namespace motiondb {
namespace cli {

constexpr char kDefaultServer[] = "127.0.0.1:50051";

// Values of --server, --token, --tls-ca and --timeout.
struct ClientFlags {
  std::string server;
  std::string token;
  std::string tls_ca;
  double timeout_s = 0.0;
  CLI::Option* server_option = nullptr;
  CLI::Option* token_option = nullptr;
  CLI::Option* tls_ca_option = nullptr;
};

// Adds --server, --token, --tls-ca and --timeout to `app`.
void AddClientFlags(CLI::App* app, ClientFlags* flags);

// Prints "motiondb: <CODE>: <message>" on stderr; returns kExitUsage for
// INVALID_ARGUMENT (bad input), else kExitRuntime.
int ReportRpcError(const grpc::Status& status);

class Client {
 public:
  // Reads the client flags (falling back to $MOTIONDB_SERVER and
  // $MOTIONDB_TOKEN). Returns nullptr and stores a usage message in *error
  // when a flag value is bad.
  static std::unique_ptr<Client> FromFlags(const ClientFlags& flags,
                                           std::string* error);
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // Adds "authorization: Bearer <token>" (when a token was given) and the
  // --timeout deadline to a fresh context. Call once per RPC.
  void Prepare(grpc::ClientContext* context) const;
  // Like Prepare, without a deadline (for long streams such as ingest).
  void PrepareNoDeadline(grpc::ClientContext* context) const;

  // Every stored motion with `label` ("" = any), following ListMotions'
  // pages (one RPC, with its own deadline, per page).
  grpc::Status ListAllMotions(const std::string& label,
                              std::vector<v1::MotionInfo>* out) const;

  v1::MotionDb::Stub* stub() const { return stub_.get(); }
  const std::string& target() const { return target_; }

 private:
  Client() = default;
  std::string target_;
  std::string token_;
  double timeout_s_ = 0.0;  // <= 0: no deadline
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::MotionDb::Stub> stub_;
};

// Connects per the client flags; returns nullptr after reporting a usage
// error for `command` (then *rc holds the exit code).
std::unique_ptr<Client> Connect(const std::string& command,
                                const ClientFlags& flags, int* rc);

}  // namespace cli
}  // namespace motiondb

#endif  // MOTIONDB_CLIENTS_CLI_CLIENT_H_
