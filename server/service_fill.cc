// MotionDbService::Fill: an upload read as for Ingest, its gaps filled
// (core/model/gap_fill.h) and streamed back; nothing is stored.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "core/model/gap_fill.h"
#include "server/convert.h"
#include "server/service.h"
#include "server/service_internal.h"

namespace motiondb {
namespace {

bool HasSample(const Eigen::MatrixXd& positions, int frame, int point) {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(positions(frame, 3 * point + a))) return false;
  }
  return true;
}

// The first chunk's summary of what FillGaps did.
void SetFillSummary(const Motion& motion, const GapFillReport& report, v1::FillChunk* chunk) {
  for (const std::string& name : motion.point_names) chunk->add_point_names(name);
  chunk->set_fps(motion.fps);
  chunk->set_total_frames(motion.frames());
  chunk->set_filled_samples(report.filled_samples);
  chunk->set_gaps(report.gaps);
  chunk->set_longest_gap_s(motion.fps > 0 ? report.longest_gap_frames / motion.fps : 0.0);
  for (const std::string& name : report.points_without_data) {
    chunk->add_points_without_data(name);
  }
}

// Streams `motion` (filled) in chunks under kMaxChunkPayloadBytes, marking
// the samples `recorded` lacked and `motion` now has.
grpc::Status StreamFilled(grpc::ServerContext* ctx, const Motion& motion,
                          const Eigen::MatrixXd& recorded, const GapFillReport& report,
                          grpc::ServerReaderWriter<v1::FillChunk, v1::IngestRequest>* stream) {
  const int points = static_cast<int>(motion.point_names.size());
  const int total = motion.frames();
  const int64_t frame_bytes = std::max<int64_t>(1, int64_t{25} * points);  // 3 doubles + a bool
  const int per_chunk = static_cast<int>(std::max<int64_t>(
      1, std::min<int64_t>(kDefaultFramesPerChunk, kMaxChunkPayloadBytes / frame_bytes)));
  int sent = 0;
  do {
    if (CallEnded(ctx)) return EndedStatus(ctx);
    const int n = std::min(per_chunk, total - sent);
    v1::FillChunk chunk;
    if (sent == 0) SetFillSummary(motion, report, &chunk);
    chunk.set_first_frame(sent);
    for (int f = sent; f < sent + n; ++f) {
      for (int c = 0; c < 3 * points; ++c) chunk.add_positions(motion.positions(f, c));
      for (int p = 0; p < points; ++p) {
        chunk.add_filled(!HasSample(recorded, f, p) && HasSample(motion.positions, f, p));
      }
    }
    if (!stream->Write(chunk)) return EndedStatus(ctx);
    sent += n;
  } while (sent < total);
  return grpc::Status::OK;
}

}  // namespace

grpc::Status MotionDbService::Fill(
    grpc::ServerContext* ctx, grpc::ServerReaderWriter<v1::FillChunk, v1::IngestRequest>* stream) {
  return Guarded([&] { return FillImpl(ctx, stream); });
}

grpc::Status MotionDbService::FillImpl(
    grpc::ServerContext* ctx, grpc::ServerReaderWriter<v1::FillChunk, v1::IngestRequest>* stream) {
  grpc::Status ok = CheckCall(ctx);
  if (!ok.ok()) return ok;
  StreamSlot slot(&active_streams_, options_.max_concurrent_streams);
  if (!slot.status().ok()) return slot.status();
  v1::IngestHeader header;
  ok = ReadIngestHeader(ctx, stream, &header);
  if (!ok.ok()) return ok;
  Motion motion;
  UploadHashes hashes;
  ok = ReceiveUpload(ctx, stream, header, &motion, &hashes);
  if (!ok.ok()) return ok;
  const std::string what = motion.source_file.empty() ? std::string("upload") : motion.source_file;
  if (motion.frames() > options_.max_frames) {
    return TooManyFrames(what, motion.frames(), options_.max_frames);
  }
  const Eigen::MatrixXd recorded = motion.positions;
  GapFillReport report;
  Status st;
  {
    grpc::Status permit = AcquireFitPermit(ctx);
    if (!permit.ok()) return permit;
    SemaphorePermit hold(&fit_permits_);
    st = FillGaps(GapFillOptions(), &motion, &report);
  }
  if (!st.ok()) return ToGrpcStatus(st);
  return StreamFilled(ctx, motion, recorded, report, stream);
}

}  // namespace motiondb
