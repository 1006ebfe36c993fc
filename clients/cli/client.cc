#include "clients/cli/client.h"

#include <chrono>
#include <cstdlib>
#include <iostream>

#include "clients/cli/command_util.h"
#include "core/io/motion_io.h"

namespace motiondb {
namespace cli {

void AddClientFlags(CLI::App* app, ClientFlags* flags) {
  flags->server_option =
      app->add_option("--server", flags->server,
                      std::string("server address (default $MOTIONDB_SERVER "
                                  "or ") +
                          kDefaultServer + ")")
          ->type_name("HOST:PORT");
  flags->token_option =
      app->add_option("--token", flags->token,
                      "send 'authorization: Bearer TOKEN' (default "
                      "$MOTIONDB_TOKEN)")
          ->type_name("TOKEN");
  flags->tls_ca_option =
      app->add_option("--tls-ca", flags->tls_ca,
                      "use TLS, trusting the PEM root certificates in FILE")
          ->type_name("FILE");
  app->add_option("--timeout", flags->timeout_s,
                  "deadline per request (default: none)")
      ->type_name("SECONDS")
      ->transform(NumberRange(0.001, 86400.0));
}

int ReportRpcError(const grpc::Status& status) {
  std::cerr << "motiondb: " << GrpcCodeName(status.error_code()) << ": "
            << status.error_message() << "\n";
  return status.error_code() == grpc::StatusCode::INVALID_ARGUMENT ? kExitUsage
                                                                   : kExitRuntime;
}

std::unique_ptr<Client> Client::FromFlags(const ClientFlags& flags,
                                          std::string* error) {
  std::unique_ptr<Client> client(new Client());
  const char* env_server = std::getenv("MOTIONDB_SERVER");
  const char* env_token = std::getenv("MOTIONDB_TOKEN");
  if (flags.server_option->count() > 0) {
    client->target_ = flags.server;
  } else {
    client->target_ = env_server != nullptr && env_server[0] != '\0'
                          ? env_server
                          : kDefaultServer;
  }
  if (client->target_.empty()) {
    *error = "--server: an address HOST:PORT is required";
    return nullptr;
  }
  if (flags.token_option->count() > 0) {
    client->token_ = flags.token;
  } else {
    client->token_ = env_token != nullptr ? env_token : "";
  }
  client->timeout_s_ = flags.timeout_s;
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (flags.tls_ca_option->count() > 0) {
    grpc::SslCredentialsOptions ssl;
    Status st = ReadFileBytes(flags.tls_ca, &ssl.pem_root_certs);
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

std::unique_ptr<Client> Connect(const std::string& command,
                                const ClientFlags& flags, int* rc) {
  std::string error;
  std::unique_ptr<Client> client = Client::FromFlags(flags, &error);
  if (client == nullptr) *rc = UsageError(command, error);
  return client;
}

grpc::Status Client::ListAllMotions(const std::string& label,
                                    std::vector<v1::MotionInfo>* out) const {
  out->clear();
  v1::ListMotionsRequest req;
  req.set_label_filter(label);
  do {
    grpc::ClientContext ctx;
    Prepare(&ctx);
    v1::ListMotionsReply reply;
    grpc::Status st = stub_->ListMotions(&ctx, req, &reply);
    if (!st.ok()) return st;
    for (v1::MotionInfo& m : *reply.mutable_motions()) out->push_back(std::move(m));
    req.set_page_token(reply.next_page_token());
  } while (!req.page_token().empty());
  return grpc::Status::OK;
}

}  // namespace cli
}  // namespace motiondb
