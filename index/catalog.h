// Catalog: the durable SQLite store of motions and their fitted segments.
// One transaction per motion: a motion is either fully stored or absent.
#ifndef MOTIONDB_INDEX_CATALOG_H_
#define MOTIONDB_INDEX_CATALOG_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/fit.h"
#include "core/status.h"

struct sqlite3;

namespace motiondb {

// Everything stored about one motion except its per-frame positions.
struct StoredMotion {
  int64_t id = 0;  // assigned by PutMotion
  std::string name;
  std::string label;
  std::string source_file;
  std::string source_format;
  std::string content_hash;  // hex digest of the uploaded bytes
  double fps = 0.0;
  int frames = 0;
  std::vector<std::string> point_names;
  std::vector<int> point_parts;
  std::string fit_settings_json;
  int64_t created_unix = 0;
  MotionModel model;
  // One feature vector (kFeatureDims floats) per model segment.
  std::vector<std::vector<float>> segment_features;
};

// What List returns: no weights, no features.
struct MotionSummary {
  int64_t id = 0;
  std::string name;
  std::string label;
  std::string source_file;
  double fps = 0.0;
  int frames = 0;
  int points = 0;
  int segments = 0;
  double relative_error = 0.0;
  double mpjpe_mm = 0.0;
  int64_t created_unix = 0;
};

struct CatalogStats {
  int64_t motions = 0;
  int64_t segments = 0;
  int64_t db_bytes = 0;
  std::string integrity;  // "ok" or SQLite's integrity_check report
  int schema_version = 0;
};

// Thread-safe: every call but Stats holds an internal mutex (the SQLite
// connection is also opened SQLITE_OPEN_FULLMUTEX), so calls from several
// threads are serialised. Several processes may open the same file (WAL, busy timeout).
class Catalog {
 public:
  // Opens (creating if needed) the database at `path` in WAL mode and
  // migrates its schema forward. ":memory:" is accepted for tests.
  static Status Open(const std::string& path, std::unique_ptr<Catalog>* out);
  ~Catalog();
  Catalog(const Catalog&) = delete;
  Catalog& operator=(const Catalog&) = delete;

  // Stores `motion` atomically and sets motion->id. AlreadyExists when the
  // name is taken or the content hash is already stored (message names it).
  // An empty content_hash means "unknown" and never clashes. fps/frames of
  // the motion and of its model must agree where both are non-zero (the
  // stored value fills in the other). InvalidArgument unless there is one
  // kFeatureDims-float vector per segment and point_parts is empty or has
  // one entry per point name. created_unix == 0 is set to the current time.
  Status PutMotion(StoredMotion* motion);
  // NotFound when no motion has that name. Restores every stored field
  // exactly: blobs (weights, frequencies, features) bit for bit, REAL
  // scalars too except that -0.0 reads back as 0.0 (NaN is kept).
  // Corruption when a stored blob has the wrong size.
  Status GetMotion(const std::string& name, StoredMotion* motion);
  Status GetMotionById(int64_t id, StoredMotion* motion);
  // Sets *name to the motion holding `content_hash`, or NotFound.
  Status FindByHash(const std::string& content_hash, std::string* name);
  Status ListMotions(std::vector<MotionSummary>* out);
  // Deletes the motion and its segments; NotFound if absent. Sets *id.
  Status DeleteMotion(const std::string& name, int64_t* id);
  // Calls fn(motion_id, segment_index, features) for every stored segment,
  // ordered by motion id then segment. fn must not call this Catalog (the
  // internal mutex is held). Corruption stops the walk part way.
  Status ForEachSegmentFeatures(
      const std::function<void(int64_t, int, const std::vector<float>&)>& fn);
  // Ids (ascending) of motions with a segment whose features were computed
  // with another layout than kFeaturesVersion (e.g. rows migrated from
  // schema version 2, which hold layout 1).
  Status ListStaleFeatures(std::vector<int64_t>* motion_ids);
  // Replaces every segment's features of the motion (one vector per
  // segment, in order) and marks them kFeaturesVersion, atomically.
  // NotFound for an unknown id; InvalidArgument for a wrong count or size.
  Status ReplaceSegmentFeatures(int64_t motion_id,
                                const std::vector<std::vector<float>>& features);
  // Counts, size (pages plus WAL), PRAGMA integrity_check and user_version,
  // all from one snapshot. A file database is read on a read-only
  // connection of its own, without the internal mutex, so a long check
  // blocks no other call (WAL readers and writers do not wait on each other).
  Status Stats(CatalogStats* stats);

 private:
  explicit Catalog(sqlite3* db, std::string path);
  std::mutex mu_;  // held by every public call but Stats on a file
  sqlite3* db_;
  std::string path_;
};

}  // namespace motiondb

#endif  // MOTIONDB_INDEX_CATALOG_H_
