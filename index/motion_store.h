// MotionStore: the database as the server sees it. Ingest fits a motion,
// stores it in the Catalog and adds its segments to the FeatureIndex;
// queries search the index under per-call weights. Thread-safe: queries run
// concurrently, writers are serialised and exclude readers only briefly.
#ifndef MOTIONDB_INDEX_MOTION_STORE_H_
#define MOTIONDB_INDEX_MOTION_STORE_H_

#include <array>
#include <functional>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/fit.h"
#include "core/motion.h"
#include "core/status.h"
#include "index/catalog.h"
#include "index/feature_index.h"

namespace motiondb {

struct IngestOptions {
  FitOptions fit;
  std::string label;  // overrides motion.label when not empty
  // Runs `fit` (the CPU-heavy FitMotion + features, no lock held) once and
  // returns its Status after it finished, or returns an error without
  // running it; lets a server fit on threads of its own. Empty: `fit` runs
  // on the calling thread.
  std::function<Status(const std::function<Status()>& fit)> fit_runner;
};

struct IngestResult {
  bool skipped = false;  // same content already stored (under stored_name)
  std::string stored_name;
  MotionSummary summary;
  MotionModel model;
};

struct QueryOptions {
  int k = 10;
  std::array<double, kNumBodyParts> part_weights{{1, 1, 1, 1, 1, 1}};
  std::string label_filter;  // only motions with exactly this label
  int offset = 0;            // pagination: skip this many hits
};

struct QueryHit {
  std::string motion;
  int segment = 0;
  double distance = 0.0;
  std::string label;
  std::array<double, kNumBodyParts> part_distances{};
};

struct StoreStats {
  CatalogStats catalog;
  int64_t indexed_segments = 0;
};

struct StoreOptions {
  // The k-NN index: "kdtree" (our own tree with byte-coded leaves, the
  // default) or "flann" (FLANN KDTreeSingleIndex trees). Same exact
  // results; at 1M segments the own tree answers in about half the time
  // (bench/README index_bench).
  std::string index = "kdtree";
};

class MotionStore {
 public:
  // Opens the catalog at `db_path` and rebuilds the index from it. Features
  // stored with an older layout (core/features.h kFeaturesVersion) are first
  // recomputed from each motion's stored networks and written back.
  static Status Open(const std::string& db_path,
                     std::unique_ptr<MotionStore>* out);
  // As above with `options`; InvalidArgument for an unknown index name.
  static Status Open(const std::string& db_path, const StoreOptions& options,
                     std::unique_ptr<MotionStore>* out);
  MotionStore(const MotionStore&) = delete;
  MotionStore& operator=(const MotionStore&) = delete;

  // Fits and stores `motion` (positions in mm). `content_hash` identifies
  // the uploaded bytes; an identical hash is a skip, not a duplicate.
  // AlreadyExists when another motion holds the name.
  Status Ingest(const Motion& motion, const std::string& content_hash,
                const IngestOptions& options, IngestResult* result);

  // Hits for every segment of a stored motion (segment < 0) or one segment;
  // the motion itself is excluded; best hit per (motion, segment) kept.
  // Reads only memory (never the catalog), so it does not wait on SQLite.
  Status QueryByMotion(const std::string& name, int segment,
                       const QueryOptions& options,
                       std::vector<QueryHit>* hits);
  Status QueryByFeatures(const std::vector<float>& features,
                         const QueryOptions& options,
                         std::vector<QueryHit>* hits);
  // Fits `clip` on the fly (default fit options) and queries with it.
  Status QueryByClip(const Motion& clip, const QueryOptions& options,
                     std::vector<QueryHit>* hits);

  Status GetMotion(const std::string& name, StoredMotion* motion);
  Status ListMotions(std::vector<MotionSummary>* out);
  Status DeleteMotion(const std::string& name);
  Status Stats(StoreStats* stats);
  // Sets *name to the motion holding `content_hash`, or NotFound (a client's
  // resume check before uploading).
  Status FindByHash(const std::string& content_hash, std::string* name) {
    return catalog_->FindByHash(content_hash, name);
  }

 private:
  MotionStore() = default;
  Status RecomputeStaleFeatures();
  // Runs due index maintenance (FeatureIndex::PlanMaintenance); the caller
  // holds write_mu_ and not index_mu_.
  void MaintainIndex();
  Status SearchIndex(const std::vector<std::vector<float>>& queries,
                      int64_t exclude_id, const QueryOptions& options,
                      std::vector<QueryHit>* hits);

  // What a hit needs to be reported, and what a query by this motion
  // searches with, by motion id.
  struct IndexedMotion {
    std::string name;
    std::string label;
    // The segments' feature vectors in segment order, kFeatureDims floats
    // each (a copy of the catalog's, so queries never read SQLite).
    std::vector<float> features;
  };

  std::unique_ptr<Catalog> catalog_;  // internally serialised (SQLite)
  std::unique_ptr<FeatureIndex> index_;
  std::unordered_map<int64_t, IndexedMotion> motions_;
  std::unordered_map<std::string, int64_t> ids_by_name_;  // of motions_
  std::mutex write_mu_;                 // one writer at a time
  // Guards index_, motions_ and ids_by_name_.
  mutable std::shared_mutex index_mu_;
};

}  // namespace motiondb

#endif  // MOTIONDB_INDEX_MOTION_STORE_H_
