// MotionDbService: status mapping, authentication, fit permits and the
// catalog RPCs. Ingest, Query, Reconstruct and Resegment are in
// service_ingest.cc, service_query.cc and service_reconstruct.cc.
#include "server/service.h"

#include <cctype>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "server/convert.h"
#include "server/fit_pool.h"
#include "server/service_internal.h"

namespace motiondb {

namespace {

// Constant-time comparison, so the token cannot be guessed byte by byte.
bool SecureEquals(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  }
  return diff == 0;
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

MotionDbService::MotionDbService(MotionStore* store, ServiceOptions options)
    : MotionDbService(std::move(options)) {
  SetStore(store);
}

MotionDbService::MotionDbService(ServiceOptions options)
    : options_(std::move(options)),
      fit_workers_(options_.fit_workers > 0 ? options_.fit_workers : DefaultFitWorkers()),
      fit_permits_(fit_workers_),
      fit_pool_(std::make_unique<FitPool>(fit_workers_, options_.fit_priority)) {}

void MotionDbService::SetOpening(const std::string& message) {
  std::lock_guard<std::mutex> lock(opening_mu_);
  opening_ = message;
}

void MotionDbService::SetStore(MotionStore* store) {
  store_ = store;
  ready_.store(true, std::memory_order_release);
}

MotionDbService::~MotionDbService() {
  std::unique_lock<std::mutex> lock(clip_mu_);
  clip_done_.wait(lock, [&] { return clip_threads_ == 0; });
}

grpc::Status MotionDbService::CheckCall(grpc::ServerContextBase* ctx) const {
  grpc::Status auth = CheckToken(ctx);
  if (!auth.ok() || ready_.load(std::memory_order_acquire)) return auth;
  std::lock_guard<std::mutex> lock(opening_mu_);
  return grpc::Status(grpc::StatusCode::UNAVAILABLE, opening_);
}

grpc::Status MotionDbService::CheckToken(grpc::ServerContextBase* ctx) const {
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

// --- Catalog RPCs -----------------------------------------------------------

grpc::Status MotionDbService::GetMotion(grpc::ServerContext* ctx,
                                        const v1::GetMotionRequest* request,
                                        v1::MotionInfo* reply) {
  return Guarded([&] {
    grpc::Status checked = CheckCall(ctx);
    if (!checked.ok()) return checked;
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
    grpc::Status checked = CheckCall(ctx);
    if (!checked.ok()) return checked;
    const int page_size = request->page_size();
    if (page_size < 0 || page_size > kMaxListPageSize) {
      return Invalid("page_size: must be in 0.." + std::to_string(kMaxListPageSize) +
                     " (got " + std::to_string(page_size) + ")");
    }
    MotionListPage page;
    if (!DecodePageToken(request->page_token(), &page.after_name)) {
      return Invalid("page_token: not a token ListMotions returned");
    }
    page.label = request->label_filter();
    // One more than the page holds tells whether another page follows.
    const int size = page_size == 0 ? kMaxListPageSize : page_size;
    page.limit = size + 1;
    std::vector<MotionSummary> summaries;
    Status st = store_->ListMotions(page, &summaries);
    if (!st.ok()) return ToGrpcStatus(st);
    const bool more = static_cast<int>(summaries.size()) > size;
    if (more) summaries.resize(size);
    for (const MotionSummary& summary : summaries) {
      SummaryToProto(summary, reply->add_motions());
    }
    if (more) reply->set_next_page_token(EncodePageToken(summaries.back().name));
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::DeleteMotion(grpc::ServerContext* ctx,
                                           const v1::DeleteMotionRequest* request,
                                           v1::DeleteMotionReply* reply) {
  return Guarded([&] {
    grpc::Status checked = CheckCall(ctx);
    if (!checked.ok()) return checked;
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
    grpc::Status checked = CheckCall(ctx);
    if (!checked.ok()) return checked;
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
    grpc::Status checked = CheckCall(ctx);
    if (!checked.ok()) return checked;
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
