// MotionDbService::Ingest: reading an upload (file bytes or positions),
// checking it and handing it to the store.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <functional>
#include <string>

#include "core/base/text.h"
#include "core/io/body_part_map.h"
#include "core/io/content_hash.h"
#include "core/io/motion_io.h"
#include "core/model/fit.h"
#include "server/convert.h"
#include "server/service.h"
#include "server/service_internal.h"

namespace motiondb {
namespace {

// The motion name of a position upload: header.name, else the file name
// without its extension.
grpc::Status FramesUploadName(const v1::IngestHeader& header, const std::string& file_name,
                              std::string* name) {
  *name = header.name();
  if (name->empty() && !file_name.empty()) {
    const size_t dot = file_name.find_last_of('.');
    *name = dot == std::string::npos || dot == 0 ? file_name : file_name.substr(0, dot);
  }
  if (name->empty()) {
    return Invalid("a position upload needs header.name (or header.file_name)");
  }
  return grpc::Status::OK;
}

// How a file upload is parsed: its format, and the skeleton sent with an AMC.
grpc::Status FileReadOptions(const v1::IngestHeader& header, const std::string& file_name,
                             ReadOptions* read_options) {
  read_options->format = FormatOrAuto(header.format());
  if (header.asf().empty()) return grpc::Status::OK;
  std::string format = read_options->format;
  if (format == "auto") {
    const size_t dot = file_name.find_last_of('.');
    format = dot == std::string::npos ? "" : file_name.substr(dot + 1);
    std::transform(format.begin(), format.end(), format.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  }
  if (format != "amc") {
    return Invalid("header.asf is only for AMC uploads (" + file_name + " is read as '" +
                   (format.empty() ? "unknown" : format) + "')");
  }
  read_options->asf_text = header.asf();
  read_options->asf_path = header.asf_file_name().empty()
                               ? std::string("skeleton.asf")
                               : BaseName(header.asf_file_name());
  return grpc::Status::OK;
}

// Appends the stream's `chunk` messages to *bytes, keeping bytes plus
// `asf_bytes` within `limit`.
grpc::Status ReadFileChunks(IngestReader* reader, int64_t asf_bytes,
                            int64_t limit, std::string* bytes) {
  v1::IngestRequest message;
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
    const int64_t total = static_cast<int64_t>(bytes->size() + chunk.size()) + asf_bytes;
    if (total > limit) return UploadTooLarge(total, limit, false);
    bytes->append(chunk);
  }
  return grpc::Status::OK;
}

grpc::Status ReceiveFramesUpload(grpc::ServerContext* ctx,
                                 IngestReader* reader,
                                 const v1::IngestHeader& header, int64_t max_frames,
                                 int64_t limit, Motion* motion, UploadHashes* hashes) {
  if (header.total_bytes() != 0 || !header.asf().empty()) {
    return Invalid(std::string("header.") +
                   (header.total_bytes() != 0 ? "total_bytes" : "asf") +
                   " is for file uploads; a position upload (header.frames) "
                   "carries neither");
  }
  FramesUpload upload;
  Status st = upload.Start(header.frames(), max_frames, limit);
  if (!st.ok()) return ToGrpcStatus(st);
  v1::IngestRequest message;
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
  const std::string file_name = BaseName(header.file_name());
  std::string name;
  grpc::Status named = FramesUploadName(header, file_name, &name);
  if (!named.ok()) return named;
  st = upload.Finish(name, motion, hashes);
  if (!st.ok()) return ToGrpcStatus(st);
  motion->source_file = file_name;
  return grpc::Status::OK;
}

grpc::Status ReceiveFileUpload(grpc::ServerContext* ctx,
                               IngestReader* reader,
                               const v1::IngestHeader& header, int64_t limit, Motion* motion,
                               UploadHashes* hashes) {
  const std::string file_name = BaseName(header.file_name());
  if (file_name.empty()) {
    return Invalid("header.file_name is required (e.g. \"131_01.bvh\")");
  }
  if (header.total_bytes() < 0) {
    return Invalid("header.total_bytes must be >= 0 (got " +
                   std::to_string(header.total_bytes()) + ")");
  }
  const int64_t asf_bytes = static_cast<int64_t>(header.asf().size());
  if (header.total_bytes() + asf_bytes > limit) {
    return UploadTooLarge(header.total_bytes() + asf_bytes, limit, true);
  }
  ReadOptions read_options;
  grpc::Status ok = FileReadOptions(header, file_name, &read_options);
  if (!ok.ok()) return ok;

  std::string bytes;
  if (header.total_bytes() > 0) bytes.reserve(static_cast<size_t>(header.total_bytes()));
  ok = ReadFileChunks(reader, asf_bytes, limit, &bytes);
  if (!ok.ok()) return ok;
  if (CallEnded(ctx)) return EndedStatus(ctx);
  if (header.total_bytes() > 0 && static_cast<int64_t>(bytes.size()) != header.total_bytes()) {
    return Invalid(file_name + ": received " + std::to_string(bytes.size()) +
                   " bytes but header.total_bytes is " + std::to_string(header.total_bytes()));
  }
  if (bytes.empty()) return Invalid(file_name + ": no file data received");

  Status st = ParseMotion(bytes, file_name, read_options, motion);
  if (!st.ok()) return ToGrpcStatus(st);
  if (motion->source_file.empty()) motion->source_file = file_name;
  hashes->content = UploadContentHash(bytes, header.asf());
  hashes->legacy = LegacyUploadContentHash(bytes, header.asf());
  return grpc::Status::OK;
}

// Fit options, label and body-part map of an upload, checked before the
// upload is read so that a bad header fails fast.
grpc::Status OptionsFromHeader(const v1::IngestHeader& header, IngestOptions* options,
                               BodyPartMap* body_part_map) {
  Status st = FitOptionsFromProto(header.fit(), &options->fit);
  if (!st.ok()) return ToGrpcStatus(st);
  options->label = header.label();
  st = ParseBodyPartMap(header.body_part_map(), "header.body_part_map", body_part_map);
  return ToGrpcStatus(st);
}

}  // namespace

grpc::Status ReadIngestHeader(grpc::ServerContext* ctx,
                              IngestReader* reader,
                              v1::IngestHeader* header) {
  v1::IngestRequest message;
  if (!reader->Read(&message)) {
    if (CallEnded(ctx)) return EndedStatus(ctx);
    return Invalid("first message must be a header (the stream was empty)");
  }
  if (message.payload_case() != v1::IngestRequest::kHeader) {
    return Invalid("first message must be a header");
  }
  *header = message.header();
  return grpc::Status::OK;
}

grpc::Status MotionDbService::Ingest(grpc::ServerContext* ctx,
                                     grpc::ServerReader<v1::IngestRequest>* reader,
                                     v1::IngestReply* reply) {
  return Guarded([&] { return IngestImpl(ctx, reader, reply); });
}

grpc::Status MotionDbService::ReceiveUpload(grpc::ServerContext* ctx,
                                            IngestReader* reader,
                                            const v1::IngestHeader& header, Motion* motion,
                                            UploadHashes* hashes) {
  if (header.has_frames()) {
    return ReceiveFramesUpload(ctx, reader, header, options_.max_frames,
                               options_.max_upload_bytes, motion, hashes);
  }
  return ReceiveFileUpload(ctx, reader, header, options_.max_upload_bytes, motion, hashes);
}

grpc::Status MotionDbService::CheckUploadedMotion(const Motion& motion,
                                                  const FitOptions& fit) const {
  const std::string what =
      motion.source_file.empty() ? std::string("upload") : motion.source_file;
  if (motion.name.empty()) {
    return Invalid(what + ": the motion name is empty; set header.name");
  }
  if (motion.frames() > options_.max_frames) {
    return TooManyFrames(what, motion.frames(), options_.max_frames);
  }
  Status st = CheckCutsInRange(fit, motion);
  if (st.ok()) st = ValidateFitOptions(fit, motion);
  return ToGrpcStatus(st);
}

void MotionDbService::IngestReplyFor(const IngestResult& result, const std::string& name,
                                     double wall_s, v1::IngestReply* reply) {
  const std::string stored_name = result.stored_name.empty() ? name : result.stored_name;
  StoredMotion stored;
  if (store_->GetMotion(stored_name, &stored).ok()) {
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
}

grpc::Status MotionDbService::IngestImpl(grpc::ServerContext* ctx,
                                         grpc::ServerReader<v1::IngestRequest>* reader,
                                         v1::IngestReply* reply) {
  grpc::Status ok = CheckCall(ctx);
  if (!ok.ok()) return ok;
  StreamSlot slot(&active_streams_, options_.max_concurrent_streams);
  if (!slot.status().ok()) return slot.status();
  v1::IngestHeader header;
  ok = ReadIngestHeader(ctx, reader, &header);
  if (!ok.ok()) return ok;
  IngestOptions ingest_options;
  BodyPartMap body_part_map;
  ok = OptionsFromHeader(header, &ingest_options, &body_part_map);
  if (!ok.ok()) return ok;

  Motion motion;
  UploadHashes hashes;
  ok = ReceiveUpload(ctx, reader, header, &motion, &hashes);
  if (!ok.ok()) return ok;
  ApplyBodyPartMap(body_part_map, &motion);
  if (!header.name().empty()) motion.name = header.name();
  ok = CheckUploadedMotion(motion, ingest_options.fit);
  if (!ok.ok()) return ok;

  // The fit itself runs on the pool at fit_priority; checks and storing
  // stay on this thread, so no lock is held at a low priority.
  ingest_options.fit_runner = [this](const std::function<Status()>& fit) {
    return fit_pool_->Run(fit);
  };
  ingest_options.legacy_content_hash = hashes.legacy;
  IngestResult result;
  Status st;
  const auto fit_start = std::chrono::steady_clock::now();
  {
    grpc::Status permit = AcquireFitPermit(ctx);
    if (!permit.ok()) return permit;
    SemaphorePermit hold(&fit_permits_);
    st = store_->Ingest(motion, hashes.content, ingest_options, &result);
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - fit_start).count();
  if (!st.ok()) return ToGrpcStatus(st);
  // Stored (or found) either way; the caller just cannot hear about it.
  if (CallEnded(ctx)) return EndedStatus(ctx);
  IngestReplyFor(result, motion.name, wall_s, reply);
  return grpc::Status::OK;
}

}  // namespace motiondb
