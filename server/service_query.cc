// MotionDbService::Query: by stored motion, by feature vector or by an
// uploaded clip.
#include <exception>
#include <functional>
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
  FinishQueryCall(ctx, reactor, request->target_case() == v1::QueryRequest::kClip,
                  [this, ctx, request, reply] { return QueryImpl(ctx, request, reply); });
  return reactor;
}

grpc::ServerUnaryReactor* MotionDbService::QueryBatch(grpc::CallbackServerContext* ctx,
                                                      const v1::QueryBatchRequest* request,
                                                      v1::QueryBatchReply* reply) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  bool has_clip = false;
  for (const v1::QueryRequest& q : request->queries()) {
    has_clip = has_clip || q.target_case() == v1::QueryRequest::kClip;
  }
  FinishQueryCall(ctx, reactor, has_clip, [this, ctx, request, reply] {
    return QueryBatchImpl(ctx, request, reply);
  });
  return reactor;
}

void MotionDbService::FinishQueryCall(grpc::CallbackServerContext* ctx,
                                      grpc::ServerUnaryReactor* reactor, bool fits,
                                      std::function<grpc::Status()> run) {
  if (fits) {
    {
      std::lock_guard<std::mutex> lock(clip_mu_);
      ++clip_threads_;
    }
    try {
      std::thread([this, reactor, run] {
        reactor->Finish(Guarded(run));
        EndClipThread();  // last: the service may be destroyed after it
      }).detach();
    } catch (const std::exception&) {
      EndClipThread();
      reactor->Finish(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                                   "cannot start a thread for the clip fit"));
    }
    return;
  }
  reactor->Finish(Guarded([&] {
    // A query that waited past its deadline is not worth answering.
    if (CallEnded(ctx)) return EndedStatus(ctx);
    return run();
  }));
}

void MotionDbService::EndClipThread() {
  std::lock_guard<std::mutex> lock(clip_mu_);
  if (--clip_threads_ == 0) clip_done_.notify_all();
}

grpc::Status MotionDbService::QueryImpl(grpc::ServerContextBase* ctx,
                                        const v1::QueryRequest* request,
                                        v1::QueryReply* reply) {
  grpc::Status checked = CheckCall(ctx);
  if (!checked.ok()) return checked;
  return RunQuery(ctx, *request, reply);
}

grpc::Status MotionDbService::QueryBatchImpl(grpc::ServerContextBase* ctx,
                                             const v1::QueryBatchRequest* request,
                                             v1::QueryBatchReply* reply) {
  grpc::Status checked = CheckCall(ctx);
  if (!checked.ok()) return checked;
  const int count = request->queries_size();
  if (count > kMaxBatchQueries) {
    return Invalid("queries: at most " + std::to_string(kMaxBatchQueries) +
                   " per batch (got " + std::to_string(count) + ")");
  }
  for (int i = 0; i < count; ++i) {
    if (CallEnded(ctx)) return EndedStatus(ctx);
    v1::QueryReply one;
    const grpc::Status st = Guarded([&] { return RunQuery(ctx, request->queries(i), &one); });
    v1::QueryBatchResult* result = reply->add_results();
    result->set_code(static_cast<int>(st.error_code()));
    if (st.ok()) {
      result->mutable_hits()->Swap(one.mutable_hits());
    } else {
      result->set_message("queries[" + std::to_string(i) + "]: " + st.error_message());
    }
  }
  return grpc::Status::OK;
}

grpc::Status MotionDbService::RunQuery(grpc::ServerContextBase* ctx,
                                       const v1::QueryRequest& query,
                                       v1::QueryReply* reply) {
  const v1::QueryRequest* request = &query;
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
