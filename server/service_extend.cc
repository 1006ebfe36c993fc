// MotionDbService::Extend: a stored motion's kept recording continued past
// its last frame by its generator (core/model/generator.h).
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/model/generator.h"
#include "server/service.h"
#include "server/service_internal.h"

namespace motiondb {

grpc::Status StreamPositionChunks(grpc::ServerContextBase* ctx,
                                  const std::vector<std::string>& point_names, double fps,
                                  const Eigen::MatrixXd& positions, int first_frame,
                                  int frames_per_chunk,
                                  grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  const int total = static_cast<int>(positions.rows());
  const int cols = static_cast<int>(positions.cols());
  if (cols > 0) {
    const int64_t fit = std::max<int64_t>(1, kMaxChunkPayloadBytes / (int64_t{8} * cols));
    frames_per_chunk = static_cast<int>(std::min<int64_t>(frames_per_chunk, fit));
  }
  // Row-major copy so each chunk is one contiguous run.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = positions;
  int sent = 0;
  do {
    if (CallEnded(ctx)) return EndedStatus(ctx);
    const int n = std::min(frames_per_chunk, total - sent);
    v1::ReconstructChunk chunk;
    if (sent == 0) {
      for (const std::string& name : point_names) chunk.add_point_names(name);
      chunk.set_fps(fps);
      chunk.set_total_frames(total);
    }
    chunk.set_first_frame(first_frame + sent);
    const double* begin = rows.data() + static_cast<int64_t>(sent) * cols;
    chunk.mutable_positions()->Add(begin, begin + static_cast<int64_t>(n) * cols);
    if (!writer->Write(chunk)) return EndedStatus(ctx);
    sent += n;
  } while (sent < total);
  return grpc::Status::OK;
}

grpc::Status MotionDbService::Extend(grpc::ServerContext* ctx,
                                     const v1::ExtendRequest* request,
                                     grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  return Guarded([&] { return ExtendImpl(ctx, request, writer); });
}

grpc::Status MotionDbService::ExtendImpl(grpc::ServerContext* ctx,
                                         const v1::ExtendRequest* request,
                                         grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  grpc::Status auth = CheckAuth(ctx);
  if (!auth.ok()) return auth;
  StreamSlot slot(&active_streams_, options_.max_concurrent_streams);
  if (!slot.status().ok()) return slot.status();
  if (request->motion().empty()) return Invalid("motion: a name is required");
  int frames_per_chunk = request->frames_per_chunk();
  if (frames_per_chunk == 0) frames_per_chunk = kDefaultFramesPerChunk;
  if (frames_per_chunk < 1 || frames_per_chunk > kMaxFramesPerChunk) {
    return Invalid("frames_per_chunk must be in 1.." + std::to_string(kMaxFramesPerChunk) +
                   " (got " + std::to_string(request->frames_per_chunk()) + ")");
  }
  // Seconds first (no rate needed), then the frame limit at the motion's rate.
  Status st = CheckGenerateSeconds("seconds", request->seconds(), 1.0);
  if (!st.ok()) return ToGrpcStatus(st);
  Motion recording;
  st = store_->GetRecording(request->motion(), &recording);
  if (st.ok()) st = CheckGenerateSeconds("seconds", request->seconds(), recording.fps);
  if (!st.ok()) return ToGrpcStatus(st);
  Motion extended;
  {
    grpc::Status permit = AcquireFitPermit(ctx);
    if (!permit.ok()) return permit;
    SemaphorePermit hold(&fit_permits_);
    st = ExtendMotion(recording, FitOptions(), request->seconds(), &extended);
  }
  if (!st.ok()) return ToGrpcStatus(st);
  return StreamPositionChunks(ctx, extended.point_names, extended.fps, extended.positions, 0,
                              frames_per_chunk, writer);
}

}  // namespace motiondb
