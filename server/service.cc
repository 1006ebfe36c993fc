#include "server/service.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <exception>
#include <functional>
#include <mutex>
#include <new>
#include <thread>
#include <utility>
#include <vector>

#include "core/io/body_part_map.h"
#include "core/features/features.h"
#include "core/model/fit.h"
#include "core/io/motion_io.h"
#include "server/convert.h"
#include "server/fit_pool.h"

namespace motiondb {

namespace {

using std::chrono::system_clock;

// The end of a call: DEADLINE_EXCEEDED when its deadline has passed,
// CANCELLED otherwise (client went away / server shutting down).
grpc::Status EndedStatus(grpc::ServerContextBase* ctx) {
  if (ctx->deadline() <= system_clock::now()) {
    return grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "deadline exceeded");
  }
  return grpc::Status(grpc::StatusCode::CANCELLED, "call cancelled");
}

bool CallEnded(grpc::ServerContextBase* ctx) {
  return ctx->IsCancelled() || ctx->deadline() <= system_clock::now();
}

grpc::Status Invalid(const std::string& message) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message);
}

// Runs a handler body, turning an escaping exception (allocation failure
// on a huge upload, a bug) into a status instead of taking the server down.
template <typename Fn>
grpc::Status Guarded(Fn&& fn) {
  try {
    return fn();
  } catch (const std::bad_alloc&) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        "out of memory while handling the request");
  } catch (const std::exception& e) {
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        std::string("internal error: ") + e.what());
  } catch (...) {
    return grpc::Status(grpc::StatusCode::INTERNAL, "internal error");
  }
}

// Constant-time comparison, so the token cannot be guessed byte by byte.
bool SecureEquals(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  }
  return diff == 0;
}

std::string UploadLimitMessage(int64_t bytes, int64_t limit, bool declared) {
  return std::string("upload of ") + (declared ? "" : "at least ") +
         std::to_string(bytes) + " bytes exceeds the limit of " +
         std::to_string(limit) + " bytes (max_upload_bytes)";
}

std::string FormatOrAuto(const std::string& format) {
  return format.empty() ? "auto" : format;
}

}  // namespace

grpc::Status ToGrpcStatus(const Status& status) {
  using grpc::StatusCode;
  StatusCode code = StatusCode::UNKNOWN;
  switch (status.code()) {
    case Status::Code::kOk: return grpc::Status::OK;
    case Status::Code::kInvalidArgument: code = StatusCode::INVALID_ARGUMENT; break;
    case Status::Code::kNotFound: code = StatusCode::NOT_FOUND; break;
    case Status::Code::kAlreadyExists: code = StatusCode::ALREADY_EXISTS; break;
    case Status::Code::kCorruption: code = StatusCode::DATA_LOSS; break;
    case Status::Code::kIOError: code = StatusCode::UNAVAILABLE; break;
    case Status::Code::kResourceExhausted: code = StatusCode::RESOURCE_EXHAUSTED; break;
    case Status::Code::kUnimplemented: code = StatusCode::UNIMPLEMENTED; break;
    case Status::Code::kInternal: code = StatusCode::INTERNAL; break;
    case Status::Code::kFailedPrecondition: code = StatusCode::FAILED_PRECONDITION; break;
  }
  return grpc::Status(code, status.message());
}

// Counts a streaming RPC for as long as it runs; ok() is false (and nothing
// is counted) when max_concurrent_streams streams are already running.
class MotionDbService::StreamSlot {
 public:
  StreamSlot(std::atomic<int>* active, int limit) : active_(active) {
    const int now = active_->fetch_add(1) + 1;
    if (limit > 0 && now > limit) {
      active_->fetch_sub(1);
      active_ = nullptr;
      status_ = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                             "too many concurrent streams (limit " +
                                 std::to_string(limit) + "); retry later");
    }
  }
  ~StreamSlot() {
    if (active_ != nullptr) active_->fetch_sub(1);
  }
  StreamSlot(const StreamSlot&) = delete;
  StreamSlot& operator=(const StreamSlot&) = delete;
  const grpc::Status& status() const { return status_; }

 private:
  std::atomic<int>* active_;
  grpc::Status status_;
};


MotionDbService::MotionDbService(MotionStore* store, ServiceOptions options)
    : store_(store),
      options_(std::move(options)),
      fit_workers_(options_.fit_workers > 0 ? options_.fit_workers : DefaultFitWorkers()),
      fit_permits_(fit_workers_),
      fit_pool_(std::make_unique<FitPool>(fit_workers_, options_.fit_priority)) {}

MotionDbService::~MotionDbService() {
  std::unique_lock<std::mutex> lock(clip_mu_);
  clip_done_.wait(lock, [&] { return clip_threads_ == 0; });
}

grpc::Status MotionDbService::CheckAuth(grpc::ServerContextBase* ctx) const {
  if (options_.token.empty()) return grpc::Status::OK;
  const std::string expected = "Bearer " + options_.token;
  const auto& metadata = ctx->client_metadata();
  auto range = metadata.equal_range("authorization");
  for (auto it = range.first; it != range.second; ++it) {
    std::string value(it->second.data(), it->second.size());
    // The scheme is case-insensitive (RFC 7235); the token is not.
    if (value.size() >= 7) {
      for (size_t i = 0; i < 6; ++i) {
        value[i] = static_cast<char>(std::tolower(static_cast<unsigned char>(value[i])));
      }
      if (value.compare(0, 7, "bearer ") == 0) value[0] = 'B';
    }
    if (SecureEquals(value, expected)) return grpc::Status::OK;
  }
  return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                      "missing or wrong bearer token");
}

grpc::Status MotionDbService::AcquireFitPermit(grpc::ServerContextBase* ctx) {
  if (CallEnded(ctx)) return EndedStatus(ctx);
  if (!fit_permits_.Acquire([ctx] { return CallEnded(ctx); })) {
    return EndedStatus(ctx);
  }
  return grpc::Status::OK;
}

// --- Ingest -----------------------------------------------------------------

grpc::Status MotionDbService::Ingest(grpc::ServerContext* ctx,
                                     grpc::ServerReader<v1::IngestRequest>* reader,
                                     v1::IngestReply* reply) {
  return Guarded([&] { return IngestImpl(ctx, reader, reply); });
}

grpc::Status MotionDbService::IngestImpl(grpc::ServerContext* ctx,
                                         grpc::ServerReader<v1::IngestRequest>* reader,
                                         v1::IngestReply* reply) {
  grpc::Status auth = CheckAuth(ctx);
  if (!auth.ok()) return auth;
  StreamSlot slot(&active_streams_, options_.max_concurrent_streams);
  if (!slot.status().ok()) return slot.status();

  v1::IngestRequest message;
  if (!reader->Read(&message)) {
    if (CallEnded(ctx)) return EndedStatus(ctx);
    return Invalid("first message must be a header (the stream was empty)");
  }
  if (message.payload_case() != v1::IngestRequest::kHeader) {
    return Invalid("first message must be a header");
  }
  const v1::IngestHeader header = message.header();
  IngestOptions ingest_options;
  Status st = FitOptionsFromProto(header.fit(), &ingest_options.fit);
  if (!st.ok()) return ToGrpcStatus(st);
  ingest_options.label = header.label();
  // Checked before the upload is read: a bad map fails fast.
  BodyPartMap body_part_map;
  st = ParseBodyPartMap(header.body_part_map(), "header.body_part_map",
                        &body_part_map);
  if (!st.ok()) return ToGrpcStatus(st);

  Motion motion;
  std::string content_hash;
  grpc::Status received = ReceiveUpload(ctx, reader, header, &motion, &content_hash);
  if (!received.ok()) return received;
  ApplyBodyPartMap(body_part_map, &motion);
  if (!header.name().empty()) motion.name = header.name();
  const std::string what =
      motion.source_file.empty() ? std::string("upload") : motion.source_file;
  if (motion.name.empty()) {
    return Invalid(what + ": the motion name is empty; set header.name");
  }
  if (motion.frames() > options_.max_frames) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        what + ": " + std::to_string(motion.frames()) +
                            " frames exceed the limit of " +
                            std::to_string(options_.max_frames) +
                            " frames per motion (max_frames)");
  }
  st = CheckCutsInRange(ingest_options.fit, motion);
  if (!st.ok()) return ToGrpcStatus(st);
  st = ValidateFitOptions(ingest_options.fit, motion);
  if (!st.ok()) return ToGrpcStatus(st);

  // The fit itself runs on the pool at fit_priority; checks and storing
  // stay on this thread, so no lock is held at a low priority.
  ingest_options.fit_runner = [this](const std::function<Status()>& fit) {
    return fit_pool_->Run(fit);
  };
  IngestResult result;
  const auto fit_start = std::chrono::steady_clock::now();
  {
    grpc::Status permit = AcquireFitPermit(ctx);
    if (!permit.ok()) return permit;
    SemaphorePermit hold(&fit_permits_);
    st = store_->Ingest(motion, content_hash, ingest_options, &result);
  }
  const double wall_s = std::chrono::duration<double>(
                            std::chrono::steady_clock::now() - fit_start).count();
  if (!st.ok()) return ToGrpcStatus(st);
  // Stored (or found) either way; the caller just cannot hear about it.
  if (CallEnded(ctx)) return EndedStatus(ctx);

  const std::string stored_name =
      result.stored_name.empty() ? motion.name : result.stored_name;
  StoredMotion stored;
  st = store_->GetMotion(stored_name, &stored);
  if (st.ok()) {
    StoredMotionToProto(stored, reply->mutable_motion());
  } else {
    // Deleted meanwhile: report what Ingest itself returned.
    SummaryToProto(result.summary, reply->mutable_motion());
  }
  reply->set_skipped(result.skipped);
  double fit_seconds = 0.0;
  if (!result.skipped) {
    fit_seconds = result.model.fit_seconds > 0 ? result.model.fit_seconds : wall_s;
  }
  reply->set_fit_seconds(fit_seconds);
  return grpc::Status::OK;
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
  grpc::Status auth = CheckAuth(ctx);
  if (!auth.ok()) return auth;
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

grpc::Status MotionDbService::ReceiveUpload(
    grpc::ServerContext* ctx, grpc::ServerReader<v1::IngestRequest>* reader,
    const v1::IngestHeader& header, Motion* motion, std::string* content_hash) {
  const int64_t limit = options_.max_upload_bytes;
  const std::string file_name = BaseName(header.file_name());
  v1::IngestRequest message;

  if (header.has_frames()) {
    if (header.total_bytes() != 0 || !header.asf().empty()) {
      return Invalid(std::string("header.") +
                     (header.total_bytes() != 0 ? "total_bytes" : "asf") +
                     " is for file uploads; a position upload (header.frames) "
                     "carries neither");
    }
    FramesUpload upload;
    Status st = upload.Start(header.frames(), options_.max_frames, limit);
    if (!st.ok()) return ToGrpcStatus(st);
    int index = 0;
    while (reader->Read(&message)) {
      ++index;
      if (message.payload_case() != v1::IngestRequest::kFrames) {
        return Invalid("message " + std::to_string(index) +
                       " after the header: a position upload (header.frames) "
                       "takes only `frames` chunks");
      }
      st = upload.Add(message.frames(), index);
      if (!st.ok()) return ToGrpcStatus(st);
    }
    if (CallEnded(ctx)) return EndedStatus(ctx);
    std::string name = header.name();
    if (name.empty() && !file_name.empty()) {
      const size_t dot = file_name.find_last_of('.');
      name = dot == std::string::npos || dot == 0 ? file_name
                                                  : file_name.substr(0, dot);
    }
    if (name.empty()) {
      return Invalid("a position upload needs header.name (or header.file_name)");
    }
    st = upload.Finish(name, motion, content_hash);
    if (!st.ok()) return ToGrpcStatus(st);
    motion->source_file = file_name;
    return grpc::Status::OK;
  }

  if (file_name.empty()) {
    return Invalid("header.file_name is required (e.g. \"131_01.bvh\")");
  }
  if (header.total_bytes() < 0) {
    return Invalid("header.total_bytes must be >= 0 (got " +
                   std::to_string(header.total_bytes()) + ")");
  }
  const int64_t asf_bytes = static_cast<int64_t>(header.asf().size());
  if (header.total_bytes() + asf_bytes > limit) {
    return grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        UploadLimitMessage(header.total_bytes() + asf_bytes, limit, true));
  }
  ReadOptions read_options;
  read_options.format = FormatOrAuto(header.format());
  if (!header.asf().empty()) {
    std::string format = read_options.format;
    if (format == "auto") {
      const size_t dot = file_name.find_last_of('.');
      format = dot == std::string::npos ? "" : file_name.substr(dot + 1);
      std::transform(format.begin(), format.end(), format.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    }
    if (format != "amc") {
      return Invalid("header.asf is only for AMC uploads (" + file_name +
                     " is read as '" + (format.empty() ? "unknown" : format) +
                     "')");
    }
    read_options.asf_text = header.asf();
    read_options.asf_path = header.asf_file_name().empty()
                                ? std::string("skeleton.asf")
                                : BaseName(header.asf_file_name());
  }

  std::string bytes;
  if (header.total_bytes() > 0) bytes.reserve(static_cast<size_t>(header.total_bytes()));
  int index = 0;
  while (reader->Read(&message)) {
    ++index;
    if (message.payload_case() == v1::IngestRequest::kHeader) {
      return Invalid("only the first message may be a header");
    }
    if (message.payload_case() != v1::IngestRequest::kChunk) {
      return Invalid("message " + std::to_string(index) +
                     " after the header: a file upload takes only `chunk` "
                     "bytes (set header.frames to send positions)");
    }
    const std::string& chunk = message.chunk();
    if (static_cast<int64_t>(bytes.size() + chunk.size()) + asf_bytes > limit) {
      return grpc::Status(
          grpc::StatusCode::RESOURCE_EXHAUSTED,
          UploadLimitMessage(
              static_cast<int64_t>(bytes.size() + chunk.size()) + asf_bytes,
              limit, false));
    }
    bytes.append(chunk);
  }
  if (CallEnded(ctx)) return EndedStatus(ctx);
  if (header.total_bytes() > 0 &&
      static_cast<int64_t>(bytes.size()) != header.total_bytes()) {
    return Invalid(file_name + ": received " + std::to_string(bytes.size()) +
                   " bytes but header.total_bytes is " +
                   std::to_string(header.total_bytes()));
  }
  if (bytes.empty()) return Invalid(file_name + ": no file data received");

  Status st = ParseMotion(bytes, file_name, read_options, motion);
  if (!st.ok()) return ToGrpcStatus(st);
  if (motion->source_file.empty()) motion->source_file = file_name;
  *content_hash = UploadContentHash(bytes, header.asf());
  return grpc::Status::OK;
}

// --- Query ------------------------------------------------------------------

// Query is a callback-API method: index and memory lookups (tens of
// microseconds) run on the gRPC thread that read the request, with no
// hand-off to a worker thread, which on this 2-core host measured as most
// of a sync query's cost (futex wake-ups and context switches). A clip query
// fits for ~100 ms, so it runs on a thread of its own.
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
        return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                            UploadLimitMessage(clip_bytes,
                                               options_.max_upload_bytes, true));
      }
      if (clip.data().empty()) return Invalid(file_name + ": no clip data");
      ReadOptions read_options;
      read_options.format = FormatOrAuto(clip.format());
      read_options.asf_text = clip.asf();
      Motion motion;
      st = ParseMotion(clip.data(), file_name, read_options, &motion);
      if (!st.ok()) return ToGrpcStatus(st);
      if (motion.frames() > options_.max_frames) {
        return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                            file_name + ": " + std::to_string(motion.frames()) +
                                " frames exceed the limit of " +
                                std::to_string(options_.max_frames) +
                                " frames per motion (max_frames)");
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

// --- Reconstruct ------------------------------------------------------------

grpc::Status MotionDbService::Reconstruct(
    grpc::ServerContext* ctx, const v1::ReconstructRequest* request,
    grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  return Guarded([&] { return ReconstructImpl(ctx, request, writer); });
}

grpc::Status MotionDbService::ReconstructImpl(
    grpc::ServerContext* ctx, const v1::ReconstructRequest* request,
    grpc::ServerWriter<v1::ReconstructChunk>* writer) {
  grpc::Status auth = CheckAuth(ctx);
  if (!auth.ok()) return auth;
  StreamSlot slot(&active_streams_, options_.max_concurrent_streams);
  if (!slot.status().ok()) return slot.status();

  if (request->motion().empty()) return Invalid("motion: a name is required");
  int frames_per_chunk = request->frames_per_chunk();
  if (frames_per_chunk == 0) frames_per_chunk = kDefaultFramesPerChunk;
  if (frames_per_chunk < 1 || frames_per_chunk > kMaxFramesPerChunk) {
    return Invalid("frames_per_chunk must be in 1.." +
                   std::to_string(kMaxFramesPerChunk) + " (got " +
                   std::to_string(request->frames_per_chunk()) + ")");
  }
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

  const int total = static_cast<int>(positions.rows());
  const int cols = static_cast<int>(positions.cols());
  if (cols > 0) {
    const int64_t bytes_per_frame = int64_t{8} * cols;
    const int64_t fit = std::max<int64_t>(1, kMaxChunkPayloadBytes / bytes_per_frame);
    frames_per_chunk = static_cast<int>(std::min<int64_t>(frames_per_chunk, fit));
  }
  // Row-major copy so each chunk is one contiguous run.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = positions;

  int sent = 0;
  bool first = true;
  do {
    if (CallEnded(ctx)) return EndedStatus(ctx);
    const int n = std::min(frames_per_chunk, total - sent);
    v1::ReconstructChunk chunk;
    if (first) {
      for (const std::string& name : stored.point_names) chunk.add_point_names(name);
      chunk.set_fps(model.fps > 0 ? model.fps : stored.fps);
      chunk.set_total_frames(total);
      first = false;
    }
    chunk.set_first_frame(first_frame + sent);
    const double* begin = rows.data() + static_cast<int64_t>(sent) * cols;
    chunk.mutable_positions()->Add(begin, begin + static_cast<int64_t>(n) * cols);
    if (!writer->Write(chunk)) return EndedStatus(ctx);
    sent += n;
  } while (sent < total);
  return grpc::Status::OK;
}

// --- Catalog RPCs -----------------------------------------------------------

grpc::Status MotionDbService::GetMotion(grpc::ServerContext* ctx,
                                        const v1::GetMotionRequest* request,
                                        v1::MotionInfo* reply) {
  return Guarded([&] {
    grpc::Status auth = CheckAuth(ctx);
    if (!auth.ok()) return auth;
    if (request->motion().empty()) return Invalid("motion: a name is required");
    StoredMotion stored;
    Status st = store_->GetMotion(request->motion(), &stored);
    if (!st.ok()) return ToGrpcStatus(st);
    StoredMotionToProto(stored, reply);
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::ListMotions(grpc::ServerContext* ctx,
                                          const v1::ListMotionsRequest* request,
                                          v1::ListMotionsReply* reply) {
  return Guarded([&] {
    grpc::Status auth = CheckAuth(ctx);
    if (!auth.ok()) return auth;
    std::vector<MotionSummary> summaries;
    Status st = store_->ListMotions(&summaries);
    if (!st.ok()) return ToGrpcStatus(st);
    for (const MotionSummary& summary : summaries) {
      if (!request->label_filter().empty() && summary.label != request->label_filter()) {
        continue;
      }
      SummaryToProto(summary, reply->add_motions());
    }
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::DeleteMotion(grpc::ServerContext* ctx,
                                           const v1::DeleteMotionRequest* request,
                                           v1::DeleteMotionReply* reply) {
  return Guarded([&] {
    grpc::Status auth = CheckAuth(ctx);
    if (!auth.ok()) return auth;
    if (request->motion().empty()) return Invalid("motion: a name is required");
    Status st = store_->DeleteMotion(request->motion());
    if (!st.ok()) return ToGrpcStatus(st);
    reply->set_deleted(true);
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::Stats(grpc::ServerContext* ctx,
                                    const v1::StatsRequest* /*request*/,
                                    v1::StatsReply* reply) {
  return Guarded([&] {
    grpc::Status auth = CheckAuth(ctx);
    if (!auth.ok()) return auth;
    StoreStats stats;
    Status st = store_->Stats(&stats);
    if (!st.ok()) return ToGrpcStatus(st);
    reply->set_motions(stats.catalog.motions);
    reply->set_segments(stats.catalog.segments);
    reply->set_indexed_segments(stats.indexed_segments);
    reply->set_db_bytes(stats.catalog.db_bytes);
    reply->set_integrity(stats.catalog.integrity);
    reply->set_schema_version(stats.catalog.schema_version);
    reply->set_indexed_windows(stats.indexed_windows);
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::FindContent(grpc::ServerContext* ctx,
                                          const v1::FindContentRequest* request,
                                          v1::FindContentReply* reply) {
  return Guarded([&] {
    grpc::Status auth = CheckAuth(ctx);
    if (!auth.ok()) return auth;
    if (request->content_hashes_size() > kMaxFindContentHashes) {
      return Invalid("content_hashes: at most " +
                     std::to_string(kMaxFindContentHashes) + " per call (got " +
                     std::to_string(request->content_hashes_size()) + ")");
    }
    for (const std::string& hash : request->content_hashes()) {
      std::string name;
      if (!hash.empty()) {
        Status st = store_->FindByHash(hash, &name);
        if (st.code() == Status::Code::kNotFound) {
          name.clear();
        } else if (!st.ok()) {
          return ToGrpcStatus(st);
        }
      }
      reply->add_motions(name);
    }
    return grpc::Status::OK;
  });
}

}  // namespace motiondb
