// MotionDbService::Reconstruct and Resegment: the stored networks played
// back, and refitted from the kept recording.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>

#include <Eigen/Core>

#include "core/model/fit.h"
#include "server/convert.h"
#include "server/service.h"
#include "server/service_internal.h"

namespace motiondb {

// --- Reconstruct ------------------------------------------------------------

grpc::Status ResolveFramesPerChunk(int requested, int* resolved) {
  *resolved = requested == 0 ? kDefaultFramesPerChunk : requested;
  if (*resolved < 1 || *resolved > kMaxFramesPerChunk) {
    return Invalid("frames_per_chunk must be in 1.." + std::to_string(kMaxFramesPerChunk) +
                   " (got " + std::to_string(requested) + ")");
  }
  return grpc::Status::OK;
}

grpc::Status StreamPositionChunks(grpc::ServerContextBase* ctx, v1::ReconstructChunk first,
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
      chunk = std::move(first);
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

grpc::Status MotionDbService::Reconstruct(
    grpc::ServerContext* ctx, const v1::ReconstructRequest* request,
    grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  return Guarded([&] { return ReconstructImpl(ctx, request, writer); });
}

grpc::Status MotionDbService::ReconstructImpl(
    grpc::ServerContext* ctx, const v1::ReconstructRequest* request,
    grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  grpc::Status checked = CheckCall(ctx);
  if (!checked.ok()) return checked;
  StreamSlot slot(&active_streams_, options_.max_concurrent_streams);
  if (!slot.status().ok()) return slot.status();

  if (request->motion().empty()) return Invalid("motion: a name is required");
  int frames_per_chunk = 0;
  grpc::Status chunking = ResolveFramesPerChunk(request->frames_per_chunk(), &frames_per_chunk);
  if (!chunking.ok()) return chunking;
  StoredMotion stored;
  Status st = store_->GetMotion(request->motion(), &stored);
  if (!st.ok()) return ToGrpcStatus(st);
  const MotionModel& model = stored.model;

  Eigen::MatrixXd positions;
  int first_frame = 0;
  if (request->has_segment()) {
    const int nseg = static_cast<int>(model.segments.size());
    if (request->segment() < 0 || request->segment() >= nseg) {
      return Invalid("segment " + std::to_string(request->segment()) +
                     " is out of range: motion '" + stored.name + "' has " +
                     std::to_string(nseg) + " segment(s)");
    }
    // The segment's frames of the whole reconstruction, blend zones
    // included, so a segment played alone matches the motion.
    const SegmentModel& seg = model.segments[request->segment()];
    Eigen::MatrixXd whole;
    st = ReconstructMotion(model, &whole);
    if (st.ok()) positions = whole.middleRows(seg.start, seg.frames());
    first_frame = seg.start;
  } else {
    st = ReconstructMotion(model, &positions);
  }
  if (!st.ok()) return ToGrpcStatus(st);
  if (CallEnded(ctx)) return EndedStatus(ctx);

  v1::ReconstructChunk first;
  for (const std::string& name : stored.point_names) first.add_point_names(name);
  first.set_fps(model.fps > 0 ? model.fps : stored.fps);
  return StreamPositionChunks(ctx, std::move(first), positions, first_frame, frames_per_chunk,
                              writer);
}

// --- Resegment --------------------------------------------------------------

grpc::Status MotionDbService::Resegment(grpc::ServerContext* ctx,
                                        const v1::ResegmentRequest* request,
                                        v1::ResegmentReply* reply) {
  return Guarded([&] { return ResegmentImpl(ctx, request, reply); });
}

grpc::Status MotionDbService::ResegmentImpl(grpc::ServerContext* ctx,
                                            const v1::ResegmentRequest* request,
                                            v1::ResegmentReply* reply) {
  grpc::Status checked = CheckCall(ctx);
  if (!checked.ok()) return checked;
  if (request->motion().empty()) return Invalid("motion: a name is required");
  IngestOptions options;
  Status st = FitOptionsFromProto(request->fit(), &options.fit);
  if (!st.ok()) return ToGrpcStatus(st);
  if (!options.fit.cuts.empty()) {
    StoredMotion stored;
    st = store_->GetMotion(request->motion(), &stored);
    if (!st.ok()) return ToGrpcStatus(st);
    Motion shape;  // frames only: the cuts are checked against them
    shape.positions.resize(stored.frames, 0);
    st = CheckCutsInRange(options.fit, shape);
    if (!st.ok()) return ToGrpcStatus(st);
  }
  options.fit_runner = [this](const std::function<Status()>& fit) {
    return fit_pool_->Run(fit);
  };
  ResegmentResult result;
  {
    grpc::Status permit = AcquireFitPermit(ctx);
    if (!permit.ok()) return permit;
    SemaphorePermit hold(&fit_permits_);
    st = store_->Resegment(request->motion(), options, &result);
  }
  if (!st.ok()) return ToGrpcStatus(st);
  StoredMotion stored;
  st = store_->GetMotion(request->motion(), &stored);
  if (st.ok()) {
    StoredMotionToProto(stored, reply->mutable_motion());
  } else {
    SummaryToProto(result.summary, reply->mutable_motion());
  }
  reply->set_unchanged(result.unchanged);
  reply->set_fit_seconds(result.unchanged ? 0.0 : result.model.fit_seconds);
  return grpc::Status::OK;
}

}  // namespace motiondb
