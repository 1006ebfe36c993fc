// MotionDbService::Query: by stored motion, by feature vector or by an
// uploaded clip.
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/base/text.h"
#include "core/features/features.h"
#include "core/io/motion_io.h"
#include "server/convert.h"
#include "server/service.h"
#include "server/service_internal.h"

namespace motiondb {

// Query is a callback-API method: index and memory lookups are cheap next to
// a hand-off to a worker thread, so they run on the gRPC thread that read
// the request. A clip query fits first (CPU-heavy), so it runs on a thread
// of its own.
grpc::ServerUnaryReactor* MotionDbService::Query(grpc::CallbackServerContext* ctx,
                                                 const v1::QueryRequest* request,
                                                 v1::QueryReply* reply) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  if (request->target_case() == v1::QueryRequest::kClip) {
    {
      std::lock_guard<std::mutex> lock(clip_mu_);
      ++clip_threads_;
    }
    try {
      std::thread([this, ctx, request, reply, reactor] {
        reactor->Finish(Guarded([&] { return QueryImpl(ctx, request, reply); }));
        EndClipThread();  // last: the service may be destroyed after it
      }).detach();
    } catch (const std::exception&) {
      EndClipThread();
      reactor->Finish(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                                   "cannot start a thread for the clip fit"));
    }
    return reactor;
  }
  reactor->Finish(Guarded([&] {
    // A query that waited past its deadline is not worth answering.
    if (CallEnded(ctx)) return EndedStatus(ctx);
    return QueryImpl(ctx, request, reply);
  }));
  return reactor;
}

void MotionDbService::EndClipThread() {
  std::lock_guard<std::mutex> lock(clip_mu_);
  if (--clip_threads_ == 0) clip_done_.notify_all();
}

grpc::Status MotionDbService::QueryImpl(grpc::ServerContextBase* ctx,
                                        const v1::QueryRequest* request,
                                        v1::QueryReply* reply) {
  grpc::Status auth = CheckAuth(ctx);
  if (!auth.ok()) return auth;
  QueryOptions options;
  Status st = QueryOptionsFromProto(*request, kMaxK, &options);
  if (!st.ok()) return ToGrpcStatus(st);

  std::vector<QueryHit> hits;
  switch (request->target_case()) {
    case v1::QueryRequest::kMotion: {
      if (request->motion().empty()) return Invalid("motion: a name is required");
      const int segment = request->has_segment() ? request->segment() : -1;
      st = store_->QueryByMotion(request->motion(), segment < 0 ? -1 : segment,
                                 options, &hits);
      break;
    }
    case v1::QueryRequest::kFeatures: {
      const auto& values = request->features().values();
      if (values.size() != kFeatureDims) {
        return Invalid("features: expected " + std::to_string(kFeatureDims) +
                       " values (got " + std::to_string(values.size()) + ")");
      }
      std::vector<float> features(values.begin(), values.end());
      st = store_->QueryByFeatures(features, options, &hits);
      break;
    }
    case v1::QueryRequest::kClip: {
      const v1::ClipUpload& clip = request->clip();
      const std::string file_name = BaseName(clip.file_name());
      if (file_name.empty()) return Invalid("clip.file_name is required");
      const int64_t clip_bytes =
          static_cast<int64_t>(clip.data().size() + clip.asf().size());
      if (clip_bytes > options_.max_upload_bytes) {
        return UploadTooLarge(clip_bytes, options_.max_upload_bytes, true);
      }
      if (clip.data().empty()) return Invalid(file_name + ": no clip data");
      ReadOptions read_options;
      read_options.format = FormatOrAuto(clip.format());
      read_options.asf_text = clip.asf();
      Motion motion;
      st = ParseMotion(clip.data(), file_name, read_options, &motion);
      if (!st.ok()) return ToGrpcStatus(st);
      if (motion.frames() > options_.max_frames) {
        return TooManyFrames(file_name, motion.frames(), options_.max_frames);
      }
      {
        grpc::Status permit = AcquireFitPermit(ctx);
        if (!permit.ok()) return permit;
        SemaphorePermit hold(&fit_permits_);
        st = store_->QueryByClip(motion, options, &hits);
      }
      if (st.ok() && CallEnded(ctx)) return EndedStatus(ctx);
      break;
    }
    case v1::QueryRequest::TARGET_NOT_SET:
      return Invalid("query needs a target: motion, features or clip");
  }
  if (!st.ok()) return ToGrpcStatus(st);
  for (const QueryHit& hit : hits) HitToProto(hit, reply->add_hits());
  return grpc::Status::OK;
}

}  // namespace motiondb
