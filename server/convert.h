// Conversions between the proto API and the store's structs, with the
// request checks that belong to the API (ranges, names) rather than the store.
#ifndef MOTIONDB_SERVER_CONVERT_H_
#define MOTIONDB_SERVER_CONVERT_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/base/text.h"
#include "core/model/fit.h"
#include "core/base/motion.h"
#include "core/base/status.h"
#include "index/catalog.h"
#include "index/motion_store.h"
#include "motiondb.pb.h"

namespace motiondb {

// FitSettings -> FitOptions (zero/empty fields keep FitOptions' defaults;
// segments "" = auto: automatic segmentation, and AICc sizes when neither
// oscillators nor satellites is set). InvalidArgument names the field:
// fit.oscillators (1..4), fit.satellites (1..1024), fit.basis (a known
// basis), fit.cuts (strictly increasing, > 0), fit.segments (auto, none,
// cuts; cuts only with fit.cuts), fit.centers (harmonic, nonlinear).
// Cuts against the motion's length are checked by CheckCutsInRange.
Status FitOptionsFromProto(const v1::FitSettings& settings, FitOptions* out);
// InvalidArgument when a cut is not inside (0, frames).
Status CheckCutsInRange(const FitOptions& options, const Motion& motion);

// k, offset, weights and label filter of a query. Unset k means 10;
// InvalidArgument for k outside 1..max_k, negative offset, an unknown body
// part (named) or a negative / non-finite weight.
Status QueryOptionsFromProto(const v1::QueryRequest& request, int max_k,
                             QueryOptions* out);

// Everything stored about a motion: points, body parts, segments with
// their frequencies, errors and features.
void StoredMotionToProto(const StoredMotion& motion, v1::MotionInfo* out);
// A ListMotions row: what StoredMotionToProto sets for the same motion,
// except the segment and point lists (their counts are set).
void SummaryToProto(const MotionSummary& summary, v1::MotionInfo* out);
void HitToProto(const QueryHit& hit, v1::QueryHit* out);

// ListMotions page tokens: opaque to clients, they carry the last name of a
// page. Decode accepts "" (the first page) and whatever Encode made.
std::string EncodePageToken(const std::string& last_name);
bool DecodePageToken(const std::string& token, std::string* last_name);

// What identifies an upload's content (core/io/content_hash.h): its SHA-256
// and the legacy FNV-1a 64 hash catalogs before schema version 5 stored.
struct UploadHashes {
  std::string content;
  std::string legacy;
};

// A position upload (IngestHeader.frames then FrameChunk messages) being
// assembled into a Motion. Every error is InvalidArgument naming the field
// and, for values, the chunk, frame and point; ResourceExhausted when the
// declared size is over the limits.
class FramesUpload {
 public:
  // Checks the header: point names (non-empty, unique), fps (finite, > 0),
  // frames (> 0, <= max_frames; frames x points x 3 x 4 bytes <= max_bytes).
  Status Start(const v1::FramesHeader& header, int64_t max_frames,
               int64_t max_bytes);
  // Adds chunk number `chunk_index` (1 = first after the header): whole
  // frames only, no more than declared, Inf never, NaN only in all of x, y, z.
  Status Add(const v1::FrameChunk& chunk, int chunk_index);
  // The motion (named `name`, source_format "frames", body parts guessed),
  // and its content hashes (see FindContentRequest in the proto). Fails unless
  // exactly the declared number of frames arrived.
  Status Finish(const std::string& name, Motion* motion, UploadHashes* hashes);

 private:
  std::vector<std::string> names_;
  double fps_ = 0.0;
  int64_t frames_ = 0;
  int64_t received_ = 0;
  std::vector<float> values_;
};


}  // namespace motiondb

#endif  // MOTIONDB_SERVER_CONVERT_H_
