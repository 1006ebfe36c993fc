// motiondb stats: catalog counts, database size and integrity.
#include <iostream>
#include <string>

#include "clients/cli/client.h"
#include "clients/cli/commands.h"
#include "clients/cli/json_output.h"

namespace motiondb {
namespace cli {

namespace {

struct StatsFlags {
  bool json = false;
  ClientFlags client;
};

void AddStatsFlags(CLI::App* app, StatsFlags* f) {
  SetUpCommand(app, "stats",
               "stats [--json] [--server HOST:PORT] [--token TOKEN]",
               "Prints catalog counts, database size and integrity.");
  app->add_flag("--json", f->json, "print one JSON object")
      ->disable_flag_override();
  AddClientFlags(app, &f->client);
}

void PrintStatsJson(const v1::StatsReply& reply) {
  Json out;
  out["motions"] = reply.motions();
  out["segments"] = reply.segments();
  out["indexed_segments"] = reply.indexed_segments();
  out["indexed_windows"] = reply.indexed_windows();
  out["db_bytes"] = reply.db_bytes();
  out["integrity"] = reply.integrity();
  out["schema_version"] = reply.schema_version();
  PrintJson(out);
}

void PrintStatsText(const v1::StatsReply& reply) {
  std::cout << "motions:          " << reply.motions() << "\n"
            << "segments:         " << reply.segments() << "\n"
            << "indexed segments: " << reply.indexed_segments() << "\n"
            << "indexed windows:  " << reply.indexed_windows() << "\n"
            << "database bytes:   " << reply.db_bytes() << "\n"
            << "integrity:        " << reply.integrity() << "\n"
            << "schema version:   " << reply.schema_version() << "\n";
}

}  // namespace

int RunStats(const Args& args) {
  CLI::App app;
  StatsFlags flags;
  AddStatsFlags(&app, &flags);
  int rc = ParseCommand(&app, args);
  if (rc >= 0) return rc;
  std::unique_ptr<Client> client = Connect("stats", flags.client, &rc);
  if (client == nullptr) return rc;
  grpc::ClientContext ctx;
  client->Prepare(&ctx);
  v1::StatsRequest req;
  v1::StatsReply reply;
  grpc::Status status = client->stub()->Stats(&ctx, req, &reply);
  if (!status.ok()) return ReportRpcError(status);
  if (flags.json) {
    PrintStatsJson(reply);
  } else {
    PrintStatsText(reply);
  }
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
