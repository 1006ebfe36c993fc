// Catalog: the durable SQLite store of motions and their fitted segments.
// One transaction per motion: a motion is either fully stored or absent.
#ifndef MOTIONDB_INDEX_CATALOG_H_
#define MOTIONDB_INDEX_CATALOG_H_

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/model/fit.h"
#include "core/base/status.h"
#include "core/features/window_features.h"

struct sqlite3;

namespace motiondb {

// Everything stored about one motion.
struct StoredMotion {
  int64_t id = 0;  // assigned by PutMotion
  std::string name;
  std::string label;
  std::string source_file;
  std::string source_format;
  // SHA-256 of the uploaded bytes (core/io/content_hash.h), 64 hex digits;
  // "" when unknown, or for a motion stored before schema version 5 whose
  // content has not been uploaded again since.
  std::string content_hash;
  // The FNV-1a 64 hash (16 hex digits) a motion stored before schema
  // version 5 was stored under; "" for later motions.
  std::string legacy_hash;
  double fps = 0.0;
  int frames = 0;
  std::vector<std::string> point_names;
  std::vector<int> point_parts;
  // Motion::point_parents: empty, or one entry per point, each -1 or
  // another point's index (PutMotion checks). Empty for motions stored
  // before schema version 7.
  std::vector<int> point_parents;
  std::string fit_settings_json;
  int64_t created_unix = 0;
  MotionModel model;
  // How the model was segmented: "auto", "cuts" or "none" ("" when it was
  // stored before schema version 4).
  std::string segmentation;
  // One feature vector (kFeatureDims floats) per model segment; GetMotion
  // sets segment_features_current when all are of the current layout.
  std::vector<std::vector<float>> segment_features;
  bool segment_features_current = true;
  // The whole motion's vector and, per window scale, its windows' vectors
  // concatenated (core/features/window_features.h). GetMotion fills whole_features
  // only; ForEachMotionIndex gives the windows.
  std::vector<float> whole_features;
  std::array<std::vector<float>, kWindowScales> window_features;
  // The recorded positions (frames x 3 * points, mm) kept for re-segmenting:
  // PutMotion stores them when not empty, to 0.01 mm. GetMotion leaves this
  // empty and sets has_source; GetSource reads them.
  Eigen::MatrixXd source;
  bool has_source = false;
};

// What the in-memory index of one motion is built from.
struct MotionIndexEntry {
  int64_t id = 0;
  std::string name;
  std::string label;
  double fps = 0.0;
  int frames = 0;
  std::vector<int> segment_starts;  // ascending; segment i ends at i + 1's start
  std::vector<std::vector<float>> segment_features;
  std::vector<float> whole_features;
  std::array<std::vector<float>, kWindowScales> window_features;
};

// Which part of the catalog Catalog::ListMotions returns.
struct MotionListPage {
  std::string after_name;  // "" = from the first name
  std::string label;       // "" = any label
  int limit = 0;           // 0 = all
};

// What ListMotions returns: no weights, no features. Every field has the
// value the same motion's StoredMotion has.
struct MotionSummary {
  int64_t id = 0;
  std::string name;
  std::string label;
  std::string source_file;
  std::string source_format;
  // content_hash, or legacy_hash when that is all a motion has.
  std::string content_hash;
  // The first segment's network (weights aside); only with segments > 0.
  BasisSpec basis;
  double fps = 0.0;
  int frames = 0;
  int points = 0;
  int segments = 0;
  double relative_error = 0.0;
  double mpjpe_mm = 0.0;
  int64_t created_unix = 0;
  std::string segmentation;  // as StoredMotion
  bool has_source = false;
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
  // name is taken or either hash is already stored as either kind (message
  // names the motion). An empty hash means "unknown" and never clashes. fps/frames of
  // the motion and of its model must agree where both are non-zero (the
  // stored value fills in the other). InvalidArgument unless there is one
  // kFeatureDims-float vector per segment, the whole vector is empty or
  // kFeatureDims floats, each window scale holds whole vectors, a source
  // has frames x 3 * points values and point_parts is empty or has one
  // entry per point name, and point_parents as StoredMotion says.
  // created_unix == 0 is set to the current time.
  Status PutMotion(StoredMotion* motion);
  // NotFound when no motion has that name. Restores every stored field
  // exactly: blobs (weights, frequencies, features) bit for bit, REAL
  // scalars too except that -0.0 reads back as 0.0 (NaN is kept).
  // Corruption when a stored blob has the wrong size.
  Status GetMotion(const std::string& name, StoredMotion* motion);
  Status GetMotionById(int64_t id, StoredMotion* motion);
  // The kept recording of motion `id`; NotFound when none was kept.
  Status GetSource(int64_t id, Eigen::MatrixXd* positions);
  // Sets *name to the motion whose content_hash or legacy_hash is `hash`,
  // or NotFound. The two kinds differ in length, so never match each other.
  Status FindByHash(const std::string& hash, std::string* name);
  // Records `content_hash` as the hash of the motion stored under
  // `legacy_hash` (the same upload, hashed both ways) when it has none yet;
  // OK and unchanged when no such motion lacks one.
  Status AdoptContentHash(const std::string& legacy_hash,
                          const std::string& content_hash);
  // Every motion, in name order.
  Status ListMotions(std::vector<MotionSummary>* out);
  // Motions named after `page.after_name` (byte order), with label
  // `page.label` when it is non-empty, in name order, at most `page.limit`
  // of them (0 = no limit).
  Status ListMotions(const MotionListPage& page, std::vector<MotionSummary>* out);
  // Deletes the motion and everything stored with it; NotFound if absent.
  // Sets *id.
  Status DeleteMotion(const std::string& name, int64_t* id);
  // Replaces the model of motion `motion.id` atomically: segments, blend,
  // errors, fit settings, segmentation and every feature vector (checked as
  // in PutMotion); name, content, source and creation time stay.
  // NotFound for an unknown id.
  Status ReplaceModel(const StoredMotion& motion);
  // Every stored motion's index entry, in id order. Corruption when a
  // stored vector has the wrong size or a row is out of order.
  Status ReadMotionIndex(std::vector<MotionIndexEntry>* entries);
  // Calls fn for every entry ReadMotionIndex gives, in id order.
  Status ForEachMotionIndex(const std::function<void(const MotionIndexEntry&)>& fn);
  // Ids (ascending) of motions whose feature vectors were computed with
  // another layout than the current one (kFeaturesVersion for segments,
  // kWindowFeaturesVersion for the whole motion and its windows), e.g.
  // every motion stored before schema version 4.
  Status ListStaleFeatures(std::vector<int64_t>* motion_ids);
  // Replaces every feature vector of the motion (one per segment, in order;
  // the whole motion's; its windows') and marks them current, atomically.
  // NotFound for an unknown id; InvalidArgument for a wrong count or size.
  Status ReplaceFeatures(int64_t motion_id, const std::vector<std::vector<float>>& segments,
                         const std::vector<float>& whole,
                         const std::array<std::vector<float>, kWindowScales>& windows);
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
