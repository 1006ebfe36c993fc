// Helpers shared by the files implementing MotionDbService (internal to
// server/).
#ifndef MOTIONDB_SERVER_SERVICE_INTERNAL_H_
#define MOTIONDB_SERVER_SERVICE_INTERNAL_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <grpcpp/grpcpp.h>

#include "server/service.h"

namespace motiondb {

// The end of a call: DEADLINE_EXCEEDED when its deadline has passed,
// CANCELLED otherwise (client went away / server shutting down).
inline grpc::Status EndedStatus(grpc::ServerContextBase* ctx) {
  if (ctx->deadline() <= std::chrono::system_clock::now()) {
    return grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "deadline exceeded");
  }
  return grpc::Status(grpc::StatusCode::CANCELLED, "call cancelled");
}

inline bool CallEnded(grpc::ServerContextBase* ctx) {
  return ctx->IsCancelled() || ctx->deadline() <= std::chrono::system_clock::now();
}

inline grpc::Status Invalid(const std::string& message) {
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

inline grpc::Status UploadTooLarge(int64_t bytes, int64_t limit, bool declared) {
  return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                      std::string("upload of ") + (declared ? "" : "at least ") +
                          std::to_string(bytes) + " bytes exceeds the limit of " +
                          std::to_string(limit) + " bytes (max_upload_bytes)");
}

inline grpc::Status TooManyFrames(const std::string& what, int64_t frames, int64_t limit) {
  return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                      what + ": " + std::to_string(frames) + " frames exceed the limit of " +
                          std::to_string(limit) + " frames per motion (max_frames)");
}

inline std::string FormatOrAuto(const std::string& format) {
  return format.empty() ? "auto" : format;
}

// Counts a streaming RPC for as long as it runs; status() is not OK (and
// nothing is counted) when max_concurrent_streams streams are already running.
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

// Reads the first message of an Ingest or Fill stream, which must be the
// header.
grpc::Status ReadIngestHeader(grpc::ServerContext* ctx, IngestReader* reader,
                              v1::IngestHeader* header);
// Streams `positions` (frames x 3 * points) as ReconstructChunks of at most
// frames_per_chunk frames (fewer to stay under kMaxChunkPayloadBytes).
// `first` holds what only the first chunk carries (point names, fps,
// Generate's parts); total_frames is set here, and first_frame numbers the
// first row.
grpc::Status StreamPositionChunks(grpc::ServerContextBase* ctx, v1::ReconstructChunk first,
                                  const Eigen::MatrixXd& positions, int first_frame,
                                  int frames_per_chunk,
                                  grpc::ServerWriter<v1::ReconstructChunk>* writer);

// A request's frames_per_chunk (0 = kDefaultFramesPerChunk) in *resolved;
// INVALID_ARGUMENT outside 1..kMaxFramesPerChunk.
grpc::Status ResolveFramesPerChunk(int requested, int* resolved);

}  // namespace motiondb

#endif  // MOTIONDB_SERVER_SERVICE_INTERNAL_H_
