// MotionDbService: the gRPC API (proto/motiondb.proto) over a MotionStore.
// Glue only: requests are validated here, then handed to the store; every
// store Status reaches the client with its message unchanged.
#ifndef MOTIONDB_SERVER_SERVICE_H_
#define MOTIONDB_SERVER_SERVICE_H_

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "core/base/motion.h"
#include "core/base/status.h"
#include "index/motion_store.h"
#include "motiondb.grpc.pb.h"
#include "server/fit_pool.h"
#include "server/semaphore.h"

namespace motiondb {

struct UploadHashes;  // server/convert.h
// What Ingest and Fill read an upload from (their streams' common base).
using IngestReader = grpc::internal::ReaderInterface<v1::IngestRequest>;
struct GeneratorModel;  // core/model/generator.h

struct ServiceOptions {
  // Largest accepted upload (Ingest file or Query clip), in bytes.
  int64_t max_upload_bytes = int64_t{256} << 20;
  // Most frames one motion may have (Ingest, Query by clip); beyond it the
  // request fails with RESOURCE_EXHAUSTED.
  int64_t max_frames = 2'000'000;
  // Fits (Ingest, Query by clip) running at once; <= 0 = one less than the
  // hardware threads (at least 1). Ingest fits run on this many dedicated
  // threads at fit_priority, so that queries preempt them; a clip query
  // fits on its own (gRPC) thread. One core is left free because fits on
  // every core delay queries even at idle priority (docs/server.md).
  int fit_workers = 0;
  FitPriority fit_priority = FitPriority::kIdle;
  // Streaming RPCs (Ingest, Reconstruct, Generate) in flight at once; beyond it a new
  // stream fails with RESOURCE_EXHAUSTED. <= 0 = unlimited.
  int max_concurrent_streams = 64;
  // Non-empty: every RPC of this service needs metadata
  // "authorization: Bearer <token>" (health checks are a separate service).
  std::string token;
};

// Limits of the API, checked before anything reaches the store.
constexpr int kDefaultK = 10;
constexpr int kMaxK = 10000;
constexpr int kMaxFindContentHashes = 10000;
constexpr int kMaxBatchQueries = 1024;
constexpr int kMaxListPageSize = 1000;  // also ListMotions' default
constexpr int kDefaultFramesPerChunk = 256;
constexpr int kMaxFramesPerChunk = 4096;
// Reconstruct chunks are also kept under this many bytes of positions so a
// client with gRPC's default 4 MiB receive limit can read them.
constexpr int64_t kMaxChunkPayloadBytes = int64_t{3} << 20;

// Maps a MotionDB Status onto a gRPC status; the message is unchanged.
grpc::Status ToGrpcStatus(const Status& status);

class MotionDbService final
    : public v1::MotionDb::WithCallbackMethod_QueryBatch<
          v1::MotionDb::WithCallbackMethod_Query<v1::MotionDb::Service>> {
 public:
  // `store` must outlive the service.
  MotionDbService(MotionStore* store, ServiceOptions options);
  // A service whose store is still opening: every RPC fails UNAVAILABLE
  // (after the token check) with the last SetOpening message, "opening the
  // store" before the first, until SetStore.
  explicit MotionDbService(ServiceOptions options);
  ~MotionDbService() override;
  MotionDbService(const MotionDbService&) = delete;
  MotionDbService& operator=(const MotionDbService&) = delete;

  grpc::Status Ingest(grpc::ServerContext* ctx,
                      grpc::ServerReader<v1::IngestRequest>* reader,
                      v1::IngestReply* reply) override;
  grpc::ServerUnaryReactor* Query(grpc::CallbackServerContext* ctx,
                                  const v1::QueryRequest* request,
                                  v1::QueryReply* reply) override;
  grpc::ServerUnaryReactor* QueryBatch(grpc::CallbackServerContext* ctx,
                                       const v1::QueryBatchRequest* request,
                                       v1::QueryBatchReply* reply) override;
  grpc::Status Reconstruct(grpc::ServerContext* ctx,
                           const v1::ReconstructRequest* request,
                           grpc::ServerWriter<v1::ReconstructChunk>* writer) override;
  grpc::Status GetMotion(grpc::ServerContext* ctx,
                         const v1::GetMotionRequest* request,
                         v1::MotionInfo* reply) override;
  grpc::Status ListMotions(grpc::ServerContext* ctx,
                           const v1::ListMotionsRequest* request,
                           v1::ListMotionsReply* reply) override;
  grpc::Status DeleteMotion(grpc::ServerContext* ctx,
                            const v1::DeleteMotionRequest* request,
                            v1::DeleteMotionReply* reply) override;
  grpc::Status Stats(grpc::ServerContext* ctx, const v1::StatsRequest* request,
                     v1::StatsReply* reply) override;
  grpc::Status FindContent(grpc::ServerContext* ctx,
                           const v1::FindContentRequest* request,
                           v1::FindContentReply* reply) override;
  grpc::Status Resegment(grpc::ServerContext* ctx,
                         const v1::ResegmentRequest* request,
                         v1::ResegmentReply* reply) override;
  grpc::Status Fill(grpc::ServerContext* ctx,
                    grpc::ServerReaderWriter<v1::FillChunk, v1::IngestRequest>* stream) override;
  grpc::Status Generate(grpc::ServerContext* ctx, const v1::GenerateRequest* request,
                        grpc::ServerWriter<v1::ReconstructChunk>* writer) override;
  grpc::Status Extend(grpc::ServerContext* ctx, const v1::ExtendRequest* request,
                      grpc::ServerWriter<v1::ReconstructChunk>* writer) override;

  // The message RPCs fail with while the store opens.
  void SetOpening(const std::string& message);
  // Serves `store` (which must outlive the service) from now on; at most
  // once, and only on a service made without a store.
  void SetStore(MotionStore* store);

  const ServiceOptions& options() const { return options_; }
  // Fits allowed at once (ServiceOptions.fit_workers resolved).
  int fit_workers() const { return fit_workers_; }
  // Streaming RPCs running right now.
  int active_streams() const { return active_streams_.load(); }

 private:
  class StreamSlot;

  // UNAUTHENTICATED without the token, then UNAVAILABLE until the store
  // is open; every RPC starts with it.
  grpc::Status CheckCall(grpc::ServerContextBase* ctx) const;
  grpc::Status CheckToken(grpc::ServerContextBase* ctx) const;
  grpc::Status IngestImpl(grpc::ServerContext* ctx,
                          grpc::ServerReader<v1::IngestRequest>* reader,
                          v1::IngestReply* reply);
  grpc::Status QueryImpl(grpc::ServerContextBase* ctx,
                         const v1::QueryRequest* request, v1::QueryReply* reply);
  grpc::Status QueryBatchImpl(grpc::ServerContextBase* ctx,
                              const v1::QueryBatchRequest* request,
                              v1::QueryBatchReply* reply);
  // One query, auth already checked (Query and every QueryBatch entry).
  grpc::Status RunQuery(grpc::ServerContextBase* ctx, const v1::QueryRequest& query,
                        v1::QueryReply* reply);
  // Finishes a Query/QueryBatch call with run(): on the gRPC thread, or on a
  // thread of its own when it `fits` a clip (CPU-heavy).
  void FinishQueryCall(grpc::CallbackServerContext* ctx,
                       grpc::ServerUnaryReactor* reactor, bool fits,
                       std::function<grpc::Status()> run);
  grpc::Status ResegmentImpl(grpc::ServerContext* ctx,
                             const v1::ResegmentRequest* request,
                             v1::ResegmentReply* reply);
  grpc::Status ReconstructImpl(grpc::ServerContext* ctx,
                               const v1::ReconstructRequest* request,
                               grpc::ServerWriter<v1::ReconstructChunk>* writer);
  grpc::Status FillImpl(grpc::ServerContext* ctx,
                        grpc::ServerReaderWriter<v1::FillChunk, v1::IngestRequest>* stream);
  grpc::Status GenerateImpl(grpc::ServerContext* ctx, const v1::GenerateRequest* request,
                            grpc::ServerWriter<v1::ReconstructChunk>* writer);
  // Fits one generator per source (with that source's stored centers) on
  // the fit pool, holding a fit permit.
  grpc::Status FitGenerators(grpc::ServerContext* ctx, const std::vector<Motion>& sources,
                             const std::vector<CenterKind>& centers,
                             std::vector<GeneratorModel>* models);
  grpc::Status ExtendImpl(grpc::ServerContext* ctx, const v1::ExtendRequest* request,
                          grpc::ServerWriter<v1::ReconstructChunk>* writer);
  // Reads the rest of an Ingest stream (after the header) into *motion and
  // *hashes: file chunks parsed by ParseMotion, or frame chunks.
  grpc::Status ReceiveUpload(grpc::ServerContext* ctx, IngestReader* reader,
                             const v1::IngestHeader& header, Motion* motion,
                             UploadHashes* hashes);
  // INVALID_ARGUMENT / RESOURCE_EXHAUSTED unless an uploaded motion has a
  // name, at most max_frames frames and cuts and fit options that fit it.
  grpc::Status CheckUploadedMotion(const Motion& motion, const FitOptions& fit) const;
  // Fills the reply of an Ingest that stored (or skipped) `name`.
  void IngestReplyFor(const IngestResult& result, const std::string& name,
                      double wall_s, v1::IngestReply* reply);
  // Counts a clip-query thread out (or one that could not start).
  void EndClipThread();
  // Waits for a fit permit; a non-OK status when the call ended meanwhile.
  grpc::Status AcquireFitPermit(grpc::ServerContextBase* ctx);

  // Written once before ready_ turns true, read only after CheckCall saw
  // ready_ (its release/acquire order makes that safe).
  MotionStore* store_ = nullptr;
  std::atomic<bool> ready_{false};
  mutable std::mutex opening_mu_;
  std::string opening_ = "opening the store";  // guarded by opening_mu_
  ServiceOptions options_;
  int fit_workers_;
  CountingSemaphore fit_permits_;
  std::unique_ptr<FitPool> fit_pool_;  // fit_workers_ threads
  std::atomic<int> active_streams_{0};
  // Clip queries running on threads of their own; the destructor waits for
  // them to end, so none outlives the service.
  std::mutex clip_mu_;
  std::condition_variable clip_done_;
  int clip_threads_ = 0;  // guarded by clip_mu_
};

}  // namespace motiondb

#endif  // MOTIONDB_SERVER_SERVICE_H_
