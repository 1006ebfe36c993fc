// MotionStore: the database as the server sees it. Ingest fits a motion
// (segmented by content unless told otherwise), stores it in the Catalog
// with its recording, and adds windows of several lengths over it to one
// FeatureIndex per length; queries search the windows whose length is
// nearest the query's under per-call weights and report where in each
// stored motion the match lies. Thread-safe: queries run concurrently,
// writers are serialised and exclude readers only briefly.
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

#include "core/model/fit.h"
#include "core/base/motion.h"
#include "core/base/status.h"
#include "core/features/window_features.h"
#include "index/catalog.h"
#include "index/feature_index.h"

namespace motiondb {

// Queries shorter than this (clips, stored segments or motions) are
// refused: the shortest windows are 1 s (core/features/window_features.h).
constexpr double kMinQuerySeconds = 1.0;

struct IngestOptions {
  FitOptions fit;
  std::string label;  // overrides motion.label when not empty
  // Runs `fit` (the CPU-heavy FitMotion + features, no lock held) once and
  // returns its Status after it finished, or returns an error without
  // running it; lets a server fit on threads of its own. Empty: `fit` runs
  // on the calling thread.
  std::function<Status(const std::function<Status()>& fit)> fit_runner;
  // Keep the recording (to 0.01 mm) so that Resegment can refit it.
  bool keep_source = true;
  // The upload's legacy hash (core/io/content_hash.h LegacyUploadContentHash):
  // a motion stored under it before schema version 5 holds this content, so
  // the upload is a skip and that motion takes Ingest's content_hash.
  std::string legacy_content_hash;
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
  // Also match the query's mirror image (core/features MirrorFeatures):
  // each window scores the smaller of the plain and the mirrored distance
  // (the plain one on a tie). Weights apply to the parts as stored.
  bool mirror = false;
  // Compare tempo-free vectors (core/features TempoFreeFeatures): the
  // part-weighted distance between the query's and each window's vector
  // with their rhythms centred on the mean over their present parts.
  bool tempo_invariant = false;
};

struct QueryHit {
  std::string motion;
  int segment = 0;  // the stored segment covering most of the span
  double distance = 0.0;
  std::string label;
  std::array<double, kNumBodyParts> part_distances{};
  // The matched span of the stored motion: frames [start, end), seconds.
  int start = 0;
  int end = 0;
  double start_s = 0.0;
  double end_s = 0.0;
  bool mirrored = false;  // matched the query's mirror image
};

struct StoreStats {
  CatalogStats catalog;
  int64_t indexed_segments = 0;  // segments of the motions queries reach
  int64_t indexed_windows = 0;   // index entries over every window length
};

// How far MotionStore::Open has come (StoreOptions::progress).
struct OpenProgress {
  enum class Stage {
    kRecomputing,  // motions whose features are of an older layout get new ones
    kIndexing,     // every motion's windows go into the in-memory index
  };
  Stage stage = Stage::kIndexing;
  int64_t done = 0;   // motions of this stage finished
  int64_t total = 0;  // motions this stage works through
};

struct StoreOptions {
  // The k-NN index: "kdtree" (our own tree with byte-coded leaves, the
  // default) or "flann" (FLANN KDTreeSingleIndex trees). Same exact
  // results; at 1M segments the own tree answers in about half the time
  // (bench/README index_bench).
  std::string index = "kdtree";
  // Called by Open on its own thread: when a stage starts (done = 0;
  // kRecomputing only when some motion is stale), then after each motion,
  // so the last call of a stage has done == total. A non-OK return stops
  // Open, which returns that Status; what was recomputed so far stays
  // stored (one transaction per motion). Empty: no reports.
  std::function<Status(const OpenProgress&)> progress;
};

struct ResegmentResult {
  bool unchanged = false;  // already segmented with these settings
  MotionSummary summary;
  MotionModel model;
};

class MotionStore {
 public:
  // Opens the catalog at `db_path` and rebuilds the index from it. Motions
  // whose features are of an older layout (core/features/features.h,
  // core/features/window_features.h) first get them recomputed from the kept
  // recording, else from the stored networks, and written back.
  static Status Open(const std::string& db_path,
                     std::unique_ptr<MotionStore>* out);
  // As above with `options`; InvalidArgument for an unknown index name.
  static Status Open(const std::string& db_path, const StoreOptions& options,
                     std::unique_ptr<MotionStore>* out);
  MotionStore(const MotionStore&) = delete;
  MotionStore& operator=(const MotionStore&) = delete;

  // Fits and stores `motion` (positions in mm). `content_hash` identifies
  // the uploaded bytes; an identical hash (or options.legacy_content_hash)
  // is a skip, not a duplicate.
  // AlreadyExists when another motion holds the name. Nothing is stored
  // when it fails.
  Status Ingest(const Motion& motion, const std::string& content_hash,
                const IngestOptions& options, IngestResult* result);
  // Refits a stored motion from its kept recording with `options.fit` and
  // replaces its model and windows atomically; unchanged (nothing written)
  // when it was segmented automatically with the same settings already.
  // NotFound for an unknown name; FailedPrecondition when no recording was
  // kept (stored before schema version 4, or keep_source off).
  Status Resegment(const std::string& name, const IngestOptions& options,
                   ResegmentResult* result);

  // Hits for a stored motion: the whole motion (segment < 0) or one segment
  // as the query; the motion itself is excluded. Reads only memory (never
  // the catalog), so it does not wait on SQLite.
  Status QueryByMotion(const std::string& name, int segment,
                       const QueryOptions& options,
                       std::vector<QueryHit>* hits);
  // A raw feature vector of unknown duration: every window length.
  Status QueryByFeatures(const std::vector<float>& features,
                         const QueryOptions& options,
                         std::vector<QueryHit>* hits);
  // The features of `clip` as a whole (part searches over all its frames).
  Status QueryByClip(const Motion& clip, const QueryOptions& options,
                     std::vector<QueryHit>* hits);

  Status GetMotion(const std::string& name, StoredMotion* motion);
  // The stored motion and its kept recording as a Motion (positions in mm,
  // to 0.01 mm). NotFound for an unknown name; FailedPrecondition when no
  // recording was kept.
  Status GetRecording(const std::string& name, StoredMotion* stored, Motion* recording);
  Status ListMotions(std::vector<MotionSummary>* out);
  Status ListMotions(const MotionListPage& page, std::vector<MotionSummary>* out) {
    return catalog_->ListMotions(page, out);
  }
  Status DeleteMotion(const std::string& name);
  Status Stats(StoreStats* stats);
  // Sets *name to the motion holding `hash` (SHA-256 or legacy), or
  // NotFound (a client's resume check before uploading).
  Status FindByHash(const std::string& hash, std::string* name) {
    return catalog_->FindByHash(hash, name);
  }

  // Internal to motion_store_query.cc (opaque elsewhere): one window hit
  // before merging, and how far the fetched lists reach.
  struct Candidate;
  struct ListBound;

 private:
  // What a hit needs to be reported, and what a query by this motion
  // searches with, by motion id (copies of the catalog's, so queries never
  // read SQLite).
  struct IndexedMotion {
    std::string name;
    std::string label;
    double fps = 0.0;
    int frames = 0;
    std::vector<int> segment_starts;
    std::vector<float> segment_features;  // kFeatureDims per segment
    std::vector<float> whole_features;
  };

  MotionStore() = default;
  // Recomputes the features of motion `id` and stores them.
  Status RecomputeFeatures(int64_t id);
  // Both report to `progress` (may be empty) as StoreOptions says; the
  // first recomputes stale motions on hardware_concurrency threads.
  Status RecomputeStaleFeatures(const std::function<Status(const OpenProgress&)>& progress);
  Status BuildIndex(const std::string& db_path,
                    const std::function<Status(const OpenProgress&)>& progress);
  // Builds the trees of every index's write buffer (Open only: nothing else
  // may use the indexes meanwhile).
  void BuildTrees();
  // Adds a motion's windows to the indexes and its entry to motions_; on
  // failure removes whatever it added. The caller holds index_mu_.
  Status AddToIndex(const MotionIndexEntry& entry);
  void RemoveFromIndex(int64_t id);
  // Runs due index maintenance (FeatureIndex::PlanMaintenance); the caller
  // holds write_mu_ and not index_mu_.
  void MaintainIndex();
  // The k + offset best windows over `scales` after merging overlapping
  // windows of one motion into the nearest of them; exact (see .cc).
  Status SearchWindows(const std::vector<float>& query, const std::vector<int>& scales,
                       int64_t exclude_id, const QueryOptions& options,
                       std::vector<QueryHit>* hits);
  using IndexSet = std::array<std::unique_ptr<FeatureIndex>, kWindowScales>;
  // Appends the `request` nearest windows of `query` in each of `indexes`
  // over `scales` to `found`, tagged `mirrored`, and narrows `bound`.
  // The caller holds index_mu_.
  Status FetchCandidates(const IndexSet& indexes, const std::vector<float>& query,
                         bool mirrored, const std::vector<int>& scales, int64_t request,
                         int64_t exclude_id, const QueryOptions& options,
                         std::vector<Candidate>* found, ListBound* bound) const;
  QueryHit HitFor(const Candidate& c) const;

  std::unique_ptr<Catalog> catalog_;  // internally serialised (SQLite)
  std::string index_kind_;
  IndexSet index_;
  // The same windows as TempoFreeFeatures, for tempo-invariant queries:
  // built with index_ (at Open from the stored features, at ingest), so
  // it doubles the index's memory; see bench/README.md.
  IndexSet tempo_index_;
  std::unordered_map<int64_t, IndexedMotion> motions_;
  std::unordered_map<std::string, int64_t> ids_by_name_;  // of motions_
  std::mutex write_mu_;  // one writer at a time
  // Guards index_, motions_ and ids_by_name_.
  mutable std::shared_mutex index_mu_;
};

}  // namespace motiondb

#endif  // MOTIONDB_INDEX_MOTION_STORE_H_
