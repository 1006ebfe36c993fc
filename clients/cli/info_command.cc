// motiondb info: one stored motion with its points, body parts, segments
// and fit errors.
#include <iostream>
#include <string>

#include "clients/cli/client.h"
#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/json_output.h"
#include "clients/cli/motion_summary.h"

namespace motiondb {
namespace cli {

namespace {

struct InfoFlags {
  std::string motion;
  bool json = false;
  ClientFlags client;
  CLI::Option* motion_option = nullptr;
};

void AddInfoFlags(CLI::App* app, InfoFlags* f) {
  SetUpCommand(app, "info",
               "info --motion NAME [--json] [--server HOST:PORT] "
               "[--token TOKEN]",
               "Shows one stored motion: points, body parts, segments and "
               "fit errors.");
  f->motion_option = app->add_option("--motion", f->motion, "stored motion")
                         ->type_name("NAME");
  app->add_flag("--json", f->json, "print one JSON object")
      ->disable_flag_override();
  AddClientFlags(app, &f->client);
}

void PrintInfoText(const v1::MotionInfo& m) {
  std::cout << m.name() << " (" << (m.label().empty() ? "no label" : m.label())
            << "): " << m.source_file() << " [" << m.source_format() << "], "
            << m.frames() << " frames at " << Fixed(m.fps(), 3) << " fps, "
            << PointCount(m) << " points, hash " << m.content_hash()
            << "\n";
  std::cout << "fit: " << m.basis() << " basis, "
            << (m.centers() == "nonlinear" ? "nonlinear centers, " : "")
            << (m.segmentation().empty() ? "stored before segmentation modes"
                                         : "segments " + m.segmentation())
            << (m.has_source() ? ", recording kept" : ", no recording kept")
            << "; mpjpe " << Fixed(m.mpjpe_mm(), 2) << " mm, relative_error "
            << Fixed(m.relative_error(), 5) << "\n";
  for (const v1::SegmentInfo& s : m.segments()) {
    std::cout << "  segment " << s.index() << " [" << s.start() << ", "
              << s.end() << ") " << Fixed(s.start_s(), 2) << "-"
              << Fixed(s.end_s(), 2) << " s, " << s.oscillators() << " x "
              << s.satellites() << ": frequencies";
    for (double f : s.frequencies_hz()) std::cout << " " << Fixed(f, 4);
    std::cout << " Hz, mpjpe " << Fixed(s.mpjpe_mm(), 2) << " mm\n";
  }
}

}  // namespace

int RunInfo(const Args& args) {
  CLI::App app;
  InfoFlags flags;
  AddInfoFlags(&app, &flags);
  int rc = ParseCommand(&app, args);
  if (rc >= 0) return rc;
  if (flags.motion_option->count() == 0) {
    return UsageError("info", "--motion NAME is required");
  }
  std::unique_ptr<Client> client = Connect("info", flags.client, &rc);
  if (client == nullptr) return rc;
  grpc::ClientContext ctx;
  client->Prepare(&ctx);
  v1::GetMotionRequest req;
  req.set_motion(flags.motion);
  v1::MotionInfo m;
  grpc::Status status = client->stub()->GetMotion(&ctx, req, &m);
  if (!status.ok()) return ReportRpcError(status);
  if (flags.json) {
    PrintJson(MotionSummaryJson(m, /*detail=*/true));
  } else {
    PrintInfoText(m);
  }
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
