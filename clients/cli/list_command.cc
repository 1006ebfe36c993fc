// motiondb list: the stored motions, as a table or one JSON object.
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "clients/cli/client.h"
#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/json_output.h"
#include "clients/cli/motion_summary.h"

namespace motiondb {
namespace cli {

namespace {

struct ListFlags {
  std::string label;
  bool json = false;
  ClientFlags client;
};

void AddListFlags(CLI::App* app, ListFlags* f) {
  SetUpCommand(app, "list",
               "list [--label L] [--json] [--server HOST:PORT] "
               "[--token TOKEN]",
               "Lists the stored motions.");
  app->add_option("--label", f->label, "only motions whose label is L")
      ->type_name("L");
  app->add_flag("--json", f->json, "print one JSON object")
      ->disable_flag_override();
  AddClientFlags(app, &f->client);
}

void PrintListJson(const std::vector<v1::MotionInfo>& motions) {
  Json list = Json::array();
  for (const v1::MotionInfo& m : motions) {
    list.push_back(MotionSummaryJson(m, /*detail=*/false));
  }
  Json out;
  out["motions"] = std::move(list);
  PrintJson(out);
}

void PrintListTable(const std::vector<v1::MotionInfo>& motions) {
  size_t name_w = 5, label_w = 5;
  for (const v1::MotionInfo& m : motions) {
    name_w = std::max(name_w, m.name().size());
    label_w = std::max(label_w, m.label().size());
  }
  name_w += 1;
  label_w += 1;
  std::cout << Pad("name", name_w) << Pad("label", label_w) << Pad("frames", 8)
            << Pad("fps", 9) << Pad("points", 7) << Pad("segs", 5)
            << Pad("mpjpe_mm", 10) << "source\n";
  for (const v1::MotionInfo& m : motions) {
    std::cout << Pad(m.name(), name_w)
              << Pad(m.label().empty() ? "-" : m.label(), label_w)
              << Pad(std::to_string(m.frames()), 8) << Pad(Fixed(m.fps(), 2), 9)
              << Pad(std::to_string(PointCount(m)), 7)
              << Pad(std::to_string(SegmentCount(m)), 5)
              << Pad(Fixed(m.mpjpe_mm(), 2), 10) << m.source_file() << "\n";
  }
  std::cout << motions.size() << (motions.size() == 1 ? " motion\n" : " motions\n");
}

}  // namespace

int RunList(const Args& args) {
  CLI::App app;
  ListFlags flags;
  AddListFlags(&app, &flags);
  int rc = ParseCommand(&app, args);
  if (rc >= 0) return rc;
  std::unique_ptr<Client> client = Connect("list", flags.client, &rc);
  if (client == nullptr) return rc;
  std::vector<v1::MotionInfo> motions;
  grpc::Status status = client->ListAllMotions(flags.label, &motions);
  if (!status.ok()) return ReportRpcError(status);
  if (flags.json) {
    PrintListJson(motions);
  } else {
    PrintListTable(motions);
  }
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
