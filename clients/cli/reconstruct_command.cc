// motiondb reconstruct: a stored motion's network evaluated at its original
// frames, written as positions (mm) of every stored joint/marker.
#include <algorithm>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "clients/cli/client.h"
#include "clients/cli/command_util.h"
#include "clients/cli/commands.h"
#include "clients/cli/position_output.h"

namespace motiondb {
namespace cli {

namespace {

struct ReconstructFlags {
  std::string motion;
  int segment = 0;
  std::string out;
  int frames_per_chunk = 0;
  ClientFlags client;
  CLI::Option* motion_option = nullptr;
  CLI::Option* segment_option = nullptr;
  CLI::Option* out_option = nullptr;
  CLI::Option* chunk_option = nullptr;
};

void AddReconstructFlags(CLI::App* app, ReconstructFlags* f) {
  SetUpCommand(
      app, "reconstruct",
      "reconstruct --motion NAME [--segment I] --out FILE.csv|FILE.trc|FILE.c3d\n"
      "           [--server HOST:PORT] [--token TOKEN]",
      "Evaluates a stored motion's network at its original frames and "
      "writes the\npositions (mm) of every stored joint/marker.");
  f->motion_option = app->add_option("--motion", f->motion, "stored motion")
                         ->type_name("NAME");
  f->segment_option =
      app->add_option("--segment", f->segment,
                      "only segment I (default: whole motion)")
          ->type_name("I")
          ->transform(IntRange(0, 1000000000));
  f->out_option =
      app->add_option("--out", f->out, "output file (.csv, .trc or .c3d)")
          ->type_name("FILE");
  f->chunk_option = app->add_option("--frames-per-chunk", f->frames_per_chunk,
                                    "frames per streamed message")
                        ->type_name("N")
                        ->transform(IntRange(1, 4096));
  AddClientFlags(app, &f->client);
}

// The streamed reconstruction, assembled.
struct Reconstruction {
  std::vector<std::string> names;
  double fps = 0.0;
  int total = -1;  // frames announced by the first chunk
  int received = 0;
  Eigen::MatrixXd positions;
};

// Copies one chunk into *rec; returns a protocol error, or "" when fine.
std::string AddChunk(const v1::ReconstructChunk& chunk, int* base,
                     Reconstruction* rec) {
  if (rec->total < 0) {
    rec->names.assign(chunk.point_names().begin(), chunk.point_names().end());
    rec->fps = chunk.fps();
    rec->total = chunk.total_frames();
    *base = chunk.first_frame();
    if (rec->total < 0 || rec->names.empty()) {
      return "first chunk lacks point names or frame count";
    }
    rec->positions.setConstant(rec->total, 3 * static_cast<int>(rec->names.size()),
                               std::numeric_limits<double>::quiet_NaN());
  }
  const int cols = 3 * static_cast<int>(rec->names.size());
  if (chunk.positions_size() % cols != 0) {
    return "chunk of " + std::to_string(chunk.positions_size()) +
           " values is not a whole number of frames";
  }
  const int rows = chunk.positions_size() / cols;
  const int row0 = chunk.first_frame() - *base;
  if (row0 < 0 || row0 + rows > rec->total) {
    return "chunk frames [" + std::to_string(chunk.first_frame()) + ", " +
           std::to_string(chunk.first_frame() + rows) +
           ") outside the announced range";
  }
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      rec->positions(row0 + r, c) = chunk.positions(r * cols + c);
    }
  }
  rec->received += rows;
  return "";
}

// Streams the reconstruction; returns -1 when every frame arrived, else the
// exit code after reporting the error.
int ReadReconstruction(const Client& client, const v1::ReconstructRequest& req,
                       Reconstruction* rec) {
  grpc::ClientContext ctx;
  client.Prepare(&ctx);
  std::unique_ptr<grpc::ClientReader<v1::ReconstructChunk>> reader(
      client.stub()->Reconstruct(&ctx, req));
  v1::ReconstructChunk chunk;
  int base = 0;
  std::string protocol_error;
  while (protocol_error.empty() && reader->Read(&chunk)) {
    protocol_error = AddChunk(chunk, &base, rec);
  }
  if (!protocol_error.empty()) {
    ctx.TryCancel();
    reader->Finish();
    std::cerr << "motiondb reconstruct: bad reply from server: "
              << protocol_error << "\n";
    return kExitRuntime;
  }
  grpc::Status status = reader->Finish();
  if (!status.ok()) return ReportRpcError(status);
  if (rec->total < 0 || rec->received != rec->total) {
    std::cerr << "motiondb reconstruct: server sent " << rec->received
              << " of " << std::max(rec->total, 0) << " frames\n";
    return kExitRuntime;
  }
  return -1;
}

// The stored fit error, so the reconstruction can be judged.
void PrintFitError(const Client& client, const v1::ReconstructRequest& req) {
  grpc::ClientContext info_ctx;
  client.Prepare(&info_ctx);
  v1::GetMotionRequest info_req;
  info_req.set_motion(req.motion());
  v1::MotionInfo info;
  grpc::Status status = client.stub()->GetMotion(&info_ctx, info_req, &info);
  if (!status.ok()) return;
  if (req.has_segment() && req.segment() < info.segments_size()) {
    const v1::SegmentInfo& s = info.segments(req.segment());
    std::cout << "fit error (segment " << req.segment() << "): mpjpe "
              << Fixed(s.mpjpe_mm(), 2) << " mm, rmse "
              << Fixed(s.rmse_mm(), 2) << " mm, relative_error "
              << Fixed(s.relative_error(), 5) << "\n";
  } else {
    std::cout << "fit error: mpjpe " << Fixed(info.mpjpe_mm(), 2)
              << " mm, relative_error " << Fixed(info.relative_error(), 5)
              << "\n";
  }
}

}  // namespace

int RunReconstruct(const Args& args) {
  CLI::App app;
  ReconstructFlags flags;
  AddReconstructFlags(&app, &flags);
  int rc = ParseCommand(&app, args);
  if (rc >= 0) return rc;
  if (flags.motion_option->count() == 0) {
    return UsageError("reconstruct", "--motion NAME is required");
  }
  if (flags.out_option->count() == 0) {
    return UsageError("reconstruct", "--out FILE is required");
  }
  Status st = CheckPositionsPath("--out", flags.out);
  if (!st.ok()) return ReportStatus("reconstruct", st);
  v1::ReconstructRequest req;
  req.set_motion(flags.motion);
  if (flags.segment_option->count() > 0) {
    req.set_segment(flags.segment);
    req.set_has_segment(true);
  }
  if (flags.chunk_option->count() > 0) {
    req.set_frames_per_chunk(flags.frames_per_chunk);
  }
  std::unique_ptr<Client> client = Connect("reconstruct", flags.client, &rc);
  if (client == nullptr) return rc;
  Reconstruction rec;
  rc = ReadReconstruction(*client, req, &rec);
  if (rc >= 0) return rc;
  st = WritePositionsFile(flags.out, rec.names, rec.fps, rec.positions);
  if (!st.ok()) {
    std::cerr << "motiondb reconstruct: " << st.message() << "\n";
    return kExitRuntime;
  }
  std::cout << "wrote " << flags.out << ": " << rec.total << " frames, "
            << rec.names.size() << " points at " << Fixed(rec.fps, 3)
            << " fps\n";
  PrintFitError(*client, req);
  return kExitOk;
}

}  // namespace cli
}  // namespace motiondb
