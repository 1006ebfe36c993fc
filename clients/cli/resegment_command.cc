// motiondb resegment: refit stored motions from their kept recordings.
#include <chrono>
#include <iostream>
#include <string>
#include <vector>

#include "clients/cli/client.h"
#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/fit_flags.h"
#include "clients/cli/json_output.h"

namespace motiondb {
namespace cli {

namespace {

struct Outcome {
  std::string name;
  std::string result;  // "resegmented", "unchanged" or "failed"
  int segments_before = 0, segments_after = 0;
  std::string error;
};

// Every stored motion's name and segment count, by name.
grpc::Status ListAll(const Client& client, std::vector<Outcome>* out) {
  std::vector<v1::MotionInfo> motions;
  grpc::Status st = client.ListAllMotions("", &motions);
  if (!st.ok()) return st;
  for (const v1::MotionInfo& m : motions) {
    Outcome o;
    o.name = m.name();
    o.segments_before = m.segment_count();
    out->push_back(o);
  }
  return grpc::Status::OK;
}

void ResegmentOne(const Client& client, const v1::FitSettings& fit, Outcome* o) {
  grpc::ClientContext ctx;
  client.PrepareNoDeadline(&ctx);
  v1::ResegmentRequest req;
  req.set_motion(o->name);
  *req.mutable_fit() = fit;
  v1::ResegmentReply reply;
  grpc::Status st = client.stub()->Resegment(&ctx, req, &reply);
  if (!st.ok()) {
    o->result = "failed";
    o->error = std::string(GrpcCodeName(st.error_code())) + ": " + st.error_message();
    return;
  }
  o->result = reply.unchanged() ? "unchanged" : "resegmented";
  o->segments_after = reply.motion().segment_count();
}

void PrintResegmentJson(const std::vector<Outcome>& outcomes,
                        double seconds) {
  int counts[3] = {0, 0, 0};
  Json motions = Json::array();
  for (const Outcome& o : outcomes) {
    counts[o.result == "resegmented" ? 0 : o.result == "unchanged" ? 1 : 2]++;
    Json m;
    m["motion"] = o.name;
    m["result"] = o.result;
    m["segments_before"] = o.segments_before;
    if (o.result != "failed") m["segments"] = o.segments_after;
    if (!o.error.empty()) m["error"] = o.error;
    motions.push_back(std::move(m));
  }
  Json out;
  out["motions"] = std::move(motions);
  out["resegmented"] = counts[0];
  out["unchanged"] = counts[1];
  out["failed"] = counts[2];
  out["seconds"] = seconds;
  PrintJson(out);
}

struct ResegmentFlags {
  std::string motion;
  bool all = false;
  FitFlags fit;
  bool json = false;
  ClientFlags client;
  CLI::Option* motion_option = nullptr;
};

void AddResegmentFlags(CLI::App* app, ResegmentFlags* f) {
  SetUpCommand(
      app, "resegment",
      "resegment (--motion NAME | --all) [--oscillators N] [--satellites M]\n"
      "           [--basis KIND] [--centers KIND] [--segments none|auto|F1,...] "
      "[--json]\n"
      "           [--server HOST:PORT] [--token TOKEN]",
      "Refits stored motions from their kept recordings (by default cut where "
      "the\nmotion changes, each segment at the size AICc picks) and replaces "
      "their models\nand windows. A motion already segmented with the same "
      "settings is left\nunchanged, so an interrupted --all can simply be run "
      "again. Motions stored\nwithout a recording (before schema version 4) "
      "fail with FAILED_PRECONDITION;\nthe others continue; exit 1 if any "
      "failed.");
  f->motion_option =
      app->add_option("--motion", f->motion, "the stored motion to re-segment")
          ->type_name("NAME");
  app->add_flag("--all", f->all, "every stored motion, by name")
      ->disable_flag_override();
  AddFitFlags(app, &f->fit);
  app->add_flag("--json", f->json, "print one JSON object")
      ->disable_flag_override();
  AddClientFlags(app, &f->client);
}

}  // namespace

int RunResegment(const Args& args) {
  CLI::App app;
  ResegmentFlags flags;
  AddResegmentFlags(&app, &flags);
  int rc = ParseCommand(&app, args);
  if (rc >= 0) return rc;
  const bool by_motion = flags.motion_option->count() > 0;
  if (by_motion == flags.all) {
    return UsageError("resegment",
                      flags.all ? "--motion and --all are exclusive"
                                : "one of --motion NAME or --all is required");
  }
  v1::FitSettings fit;
  std::string error;
  if (!FitSettingsFromFlags(flags.fit, &fit, &error)) {
    return UsageError("resegment", error);
  }
  std::unique_ptr<Client> client = Connect("resegment", flags.client, &rc);
  if (client == nullptr) return rc;

  std::vector<Outcome> outcomes;
  if (flags.all) {
    grpc::Status st = ListAll(*client, &outcomes);
    if (!st.ok()) return ReportRpcError(st);
  } else {
    outcomes.push_back(Outcome{flags.motion, "", 0, 0, ""});
  }
  const auto start = std::chrono::steady_clock::now();
  int failed = 0;
  for (Outcome& o : outcomes) {
    ResegmentOne(*client, fit, &o);
    if (o.result == "failed") ++failed;
    if (flags.json) continue;
    if (o.result == "failed") {
      std::cerr << "motiondb resegment: " << o.name << ": " << o.error << "\n";
    } else {
      std::cout << o.result << " " << o.name << ": " << o.segments_after
                << (o.segments_after == 1 ? " segment\n" : " segments\n");
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (flags.json) PrintResegmentJson(outcomes, seconds);
  // A single motion's failure is that motion's exit code (2 for bad input).
  if (!flags.all && failed > 0 &&
      outcomes[0].error.rfind("INVALID_ARGUMENT", 0) == 0) {
    return kExitUsage;
  }
  return failed > 0 ? kExitRuntime : kExitOk;
}

}  // namespace cli
}  // namespace motiondb
