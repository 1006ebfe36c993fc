// motiondb delete: removes a stored motion and its segments.
#include <iostream>
#include <string>

#include "clients/cli/client.h"
#include "clients/cli/commands.h"

namespace motiondb {
namespace cli {

namespace {

struct DeleteFlags {
  std::string motion;
  ClientFlags client;
  CLI::Option* motion_option = nullptr;
};

void AddDeleteFlags(CLI::App* app, DeleteFlags* f) {
  SetUpCommand(app, "delete",
               "delete --motion NAME [--server HOST:PORT] [--token TOKEN]",
               "Deletes a stored motion and its segments.");
  f->motion_option = app->add_option("--motion", f->motion, "stored motion")
                         ->type_name("NAME");
  AddClientFlags(app, &f->client);
}

}  // namespace

int RunDelete(const Args& args) {
  CLI::App app;
  DeleteFlags flags;
  AddDeleteFlags(&app, &flags);
  int rc = ParseCommand(&app, args);
  if (rc >= 0) return rc;
  if (flags.motion_option->count() == 0) {
    return UsageError("delete", "--motion NAME is required");
  }
  std::unique_ptr<Client> client = Connect("delete", flags.client, &rc);
  if (client == nullptr) return rc;
  grpc::ClientContext ctx;
  client->Prepare(&ctx);
  v1::DeleteMotionRequest req;
  req.set_motion(flags.motion);
  v1::DeleteMotionReply reply;
  grpc::Status status = client->stub()->DeleteMotion(&ctx, req, &reply);
  if (!status.ok()) return ReportRpcError(status);
  if (!reply.deleted()) {
    return ReportRpcError(grpc::Status(grpc::StatusCode::NOT_FOUND,
                                       "no motion named '" + req.motion() +
                                           "'"));
  }
  std::cout << "deleted " << req.motion() << "\n";
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
