// MotionDbService::Extend: a stored motion's kept recording continued past
// its last frame by its generator (core/model/generator.h).
#include <string>

#include "core/base/motion_edit.h"
#include "core/model/generator.h"
#include "server/service.h"
#include "server/service_internal.h"

namespace motiondb {

// FitGenerator's minimum source length.
constexpr int kMinExtendFrames = 16;

grpc::Status MotionDbService::Extend(grpc::ServerContext* ctx,
                                     const v1::ExtendRequest* request,
                                     grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  return Guarded([&] { return ExtendImpl(ctx, request, writer); });
}

grpc::Status MotionDbService::ExtendImpl(grpc::ServerContext* ctx,
                                         const v1::ExtendRequest* request,
                                         grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  grpc::Status checked = CheckCall(ctx);
  if (!checked.ok()) return checked;
  StreamSlot slot(&active_streams_, options_.max_concurrent_streams);
  if (!slot.status().ok()) return slot.status();
  if (request->motion().empty()) return Invalid("motion: a name is required");
  int frames_per_chunk = 0;
  grpc::Status chunking = ResolveFramesPerChunk(request->frames_per_chunk(), &frames_per_chunk);
  if (!chunking.ok()) return chunking;
  // Seconds first (no rate needed), then the frame limit at the motion's rate.
  Status st = CheckGenerateSeconds("seconds", request->seconds(), 1.0);
  if (!st.ok()) return ToGrpcStatus(st);
  StoredMotion stored;
  Motion recording;
  st = store_->GetRecording(request->motion(), &stored, &recording);
  if (st.ok()) st = CheckGenerateSeconds("seconds", request->seconds(), recording.fps);
  if (!st.ok()) return ToGrpcStatus(st);
  if (request->has_from_frame()) {
    const int from = request->from_frame();
    if (from < kMinExtendFrames || from > recording.frames()) {
      return Invalid("from_frame must be in " + std::to_string(kMinExtendFrames) + ".." +
                     std::to_string(recording.frames()) + " (got " + std::to_string(from) + ")");
    }
    Motion head;
    st = SliceMotion(recording, 0, from, &head);
    if (!st.ok()) return ToGrpcStatus(st);
    recording = std::move(head);
  }
  Motion extended;
  {
    grpc::Status permit = AcquireFitPermit(ctx);
    if (!permit.ok()) return permit;
    SemaphorePermit hold(&fit_permits_);
    st = ExtendMotion(recording, FitOptions(), request->seconds(), &extended);
  }
  if (!st.ok()) return ToGrpcStatus(st);
  v1::ReconstructChunk first;
  for (const std::string& name : extended.point_names) first.add_point_names(name);
  first.set_fps(extended.fps);
  return StreamPositionChunks(ctx, std::move(first), extended.positions, 0,
                              frames_per_chunk, writer);
}

}  // namespace motiondb
