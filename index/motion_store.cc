#include "index/motion_store.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <functional>
#include <map>
#include <utility>

#include "core/features.h"

namespace motiondb {

namespace {

std::string FitSettingsJson(const FitOptions& o) {
  std::string s = "{\"oscillators\": " + std::to_string(o.oscillators) +
                  ", \"satellites\": " + std::to_string(o.satellites) +
                  ", \"basis\": \"" + BasisKindName(o.basis) + "\", \"cuts\": [";
  for (size_t i = 0; i < o.cuts.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(o.cuts[i]);
  }
  return s + "]}";
}

MotionSummary Summarize(const StoredMotion& m) {
  MotionSummary s;
  s.id = m.id;
  s.name = m.name;
  s.label = m.label;
  s.source_file = m.source_file;
  s.fps = m.fps;
  s.frames = m.frames;
  s.points = static_cast<int>(m.point_names.size());
  s.segments = static_cast<int>(m.model.segments.size());
  s.relative_error = m.model.relative_error;
  s.mpjpe_mm = m.model.mpjpe_mm;
  s.created_unix = m.created_unix;
  return s;
}

// Rejects values no reader should produce; NaN (missing) is allowed.
Status CheckPositions(const Motion& motion) {
  for (int r = 0; r < motion.positions.rows(); ++r)
    for (int c = 0; c < motion.positions.cols(); ++c)
      if (std::isinf(motion.positions(r, c)))
        return Status::InvalidArgument(
            motion.name + ": frame " + std::to_string(r) + ", point '" +
            motion.point_names[c / 3] + "' has an infinite coordinate");
  return Status::OK();
}

}  // namespace

Status MotionStore::Open(const std::string& db_path,
                         std::unique_ptr<MotionStore>* out) {
  return Open(db_path, StoreOptions(), out);
}

Status MotionStore::Open(const std::string& db_path, const StoreOptions& options,
                         std::unique_ptr<MotionStore>* out) {
  std::unique_ptr<FeatureIndex> index;
  if (options.index == "flann") {
    index = NewFlannIndex();
  } else if (options.index == "kdtree") {
    index = NewKdTreeIndex();
  } else {
    return Status::InvalidArgument("index: unknown index '" + options.index +
                                   "' (expected flann or kdtree)");
  }
  std::unique_ptr<MotionStore> store(new MotionStore());
  MOTIONDB_RETURN_IF_ERROR(Catalog::Open(db_path, &store->catalog_));
  MOTIONDB_RETURN_IF_ERROR(store->RecomputeStaleFeatures());
  store->index_ = std::move(index);
  std::vector<MotionSummary> all;
  MOTIONDB_RETURN_IF_ERROR(store->catalog_->ListMotions(&all));
  for (const MotionSummary& m : all) {
    IndexedMotion& entry = store->motions_[m.id];
    entry.name = m.name;
    entry.label = m.label;
    entry.features.reserve(static_cast<size_t>(m.segments) * kFeatureDims);
    store->ids_by_name_[m.name] = m.id;
  }
  Status add_status;
  MOTIONDB_RETURN_IF_ERROR(store->catalog_->ForEachSegmentFeatures(
      [&](int64_t motion_id, int segment, const std::vector<float>& f) {
        if (!add_status.ok()) return;
        add_status = store->index_->Add(SegmentKey{motion_id, segment}, f);
        // Segments arrive in order, so position i holds segment i.
        auto it = store->motions_.find(motion_id);
        if (it != store->motions_.end())
          it->second.features.insert(it->second.features.end(), f.begin(), f.end());
      }));
  if (!add_status.ok())
    return Status::Corruption("rebuilding the index from " + db_path + ": " +
                              add_status.message());
  // From here on searches run concurrently: trees are built off the lock.
  store->index_->SetDeferredMaintenance(true);
  *out = std::move(store);
  return Status::OK();
}

Status MotionStore::RecomputeStaleFeatures() {
  std::vector<int64_t> stale;
  MOTIONDB_RETURN_IF_ERROR(catalog_->ListStaleFeatures(&stale));
  for (int64_t id : stale) {
    StoredMotion m;
    MOTIONDB_RETURN_IF_ERROR(catalog_->GetMotionById(id, &m));
    // The recording itself is not stored: features come from the network's
    // reconstruction of it.
    Motion motion;
    motion.name = m.name;
    motion.fps = m.fps;
    motion.point_names = m.point_names;
    motion.point_parts = m.point_parts;
    if (motion.point_parts.empty()) motion.point_parts.assign(m.point_names.size(), -1);
    MOTIONDB_RETURN_IF_ERROR(ReconstructMotion(m.model, &motion.positions));
    std::vector<std::vector<float>> features(m.model.segments.size());
    for (size_t i = 0; i < features.size(); ++i)
      MOTIONDB_RETURN_IF_ERROR(
          ComputeSegmentFeatures(motion, m.model.segments[i], &features[i]));
    MOTIONDB_RETURN_IF_ERROR(catalog_->ReplaceSegmentFeatures(id, features));
  }
  return Status::OK();
}

Status MotionStore::Ingest(const Motion& motion, const std::string& content_hash,
                           const IngestOptions& options, IngestResult* result) {
  if (motion.name.empty())
    return Status::InvalidArgument("motion name is empty");
  MOTIONDB_RETURN_IF_ERROR(CheckPositions(motion));
  *result = IngestResult();
  // A re-upload of stored content is a skip, reported as the stored motion.
  auto report_skip = [&](const std::string& stored_name) -> Status {
    StoredMotion stored;
    MOTIONDB_RETURN_IF_ERROR(catalog_->GetMotion(stored_name, &stored));
    result->skipped = true;
    result->stored_name = stored_name;
    result->summary = Summarize(stored);
    result->model = stored.model;
    return Status::OK();
  };
  std::string existing;
  if (!content_hash.empty()) {
    Status st = catalog_->FindByHash(content_hash, &existing);
    if (st.ok()) return report_skip(existing);
    if (st.code() != Status::Code::kNotFound) return st;
  }
  {
    StoredMotion probe;
    Status st = catalog_->GetMotion(motion.name, &probe);
    if (st.ok())
      return Status::AlreadyExists("motion '" + motion.name +
                                   "' already exists with other content");
    if (st.code() != Status::Code::kNotFound) return st;
  }

  // The expensive part runs without any lock held.
  StoredMotion m;
  const std::function<Status()> fit = [&]() -> Status {
    MOTIONDB_RETURN_IF_ERROR(FitMotion(motion, options.fit, &m.model));
    m.segment_features.resize(m.model.segments.size());
    for (size_t i = 0; i < m.model.segments.size(); ++i)
      MOTIONDB_RETURN_IF_ERROR(ComputeSegmentFeatures(
          motion, m.model.segments[i], &m.segment_features[i]));
    return Status::OK();
  };
  MOTIONDB_RETURN_IF_ERROR(options.fit_runner ? options.fit_runner(fit) : fit());
  m.name = motion.name;
  m.label = options.label.empty() ? motion.label : options.label;
  m.source_file = motion.source_file;
  m.source_format = motion.source_format;
  m.content_hash = content_hash;
  m.fps = motion.fps;
  m.frames = motion.frames();
  m.point_names = motion.point_names;
  m.point_parts = motion.point_parts;
  m.fit_settings_json = FitSettingsJson(options.fit);
  m.created_unix = std::chrono::duration_cast<std::chrono::seconds>(
                       std::chrono::system_clock::now().time_since_epoch())
                       .count();

  std::lock_guard<std::mutex> writer(write_mu_);
  Status put = catalog_->PutMotion(&m);
  if (put.code() == Status::Code::kAlreadyExists && !content_hash.empty()) {
    // Lost a race with an identical upload: that one is the stored copy.
    if (catalog_->FindByHash(content_hash, &existing).ok())
      return report_skip(existing);
  }
  MOTIONDB_RETURN_IF_ERROR(put);
  IndexedMotion entry;
  entry.name = m.name;
  entry.label = m.label;
  entry.features.reserve(m.segment_features.size() * kFeatureDims);
  for (const std::vector<float>& f : m.segment_features)
    entry.features.insert(entry.features.end(), f.begin(), f.end());
  {
    std::unique_lock<std::shared_mutex> lock(index_mu_);
    for (size_t i = 0; i < m.segment_features.size(); ++i) {
      Status st = index_->Add(SegmentKey{m.id, static_cast<int>(i)},
                              m.segment_features[i]);
      if (!st.ok()) {
        // Keep catalog and index in step: undo the whole motion.
        index_->RemoveMotion(m.id);
        int64_t ignored = 0;
        catalog_->DeleteMotion(m.name, &ignored);
        return st;
      }
    }
    motions_[m.id] = std::move(entry);
    ids_by_name_[m.name] = m.id;
  }
  MaintainIndex();
  result->stored_name = m.name;
  result->summary = Summarize(m);
  result->model = std::move(m.model);
  return Status::OK();
}

Status MotionStore::SearchIndex(
    const std::vector<std::vector<float>>& queries, int64_t exclude_id,
    const QueryOptions& options, std::vector<QueryHit>* hits) {
  if (options.k < 1) return Status::InvalidArgument("k must be at least 1");
  if (options.offset < 0)
    return Status::InvalidArgument("offset must not be negative");
  for (int p = 0; p < kNumBodyParts; ++p) {
    const double w = options.part_weights[p];
    if (!std::isfinite(w) || w < 0)
      return Status::InvalidArgument(std::string("weight for ") +
                                     BodyPartName(p) +
                                     " must be a finite number >= 0");
  }
  const int64_t wanted = static_cast<int64_t>(options.k) + options.offset;
  std::shared_lock<std::shared_mutex> lock(index_mu_);
  const int64_t total = index_->size();
  // With a label filter, widen the search until it is exact: every query
  // vector's own list holds `wanted` hits that pass the filter (then any
  // passing segment it left out is farther than `wanted` merged hits), or
  // the lists hold everything.
  int64_t request = std::min<int64_t>(std::max<int64_t>(wanted, 1), std::max<int64_t>(total, 1));
  // The stored motion of a hit if it passes the label filter, else null.
  auto passing_motion = [&](int64_t motion_id) -> const IndexedMotion* {
    auto it = motions_.find(motion_id);
    if (it == motions_.end()) return nullptr;
    if (!options.label_filter.empty() && it->second.label != options.label_filter)
      return nullptr;
    return &it->second;
  };
  std::map<std::pair<int64_t, int>, SegmentHit> best;
  while (true) {
    best.clear();
    SearchParams params;
    params.k = static_cast<int>(std::min<int64_t>(request, 1 << 30));
    params.part_weights = options.part_weights;
    params.exclude_motion_id = exclude_id;
    int64_t fewest_passing = request;
    for (const std::vector<float>& q : queries) {
      std::vector<SegmentHit> found;
      MOTIONDB_RETURN_IF_ERROR(index_->Search(q, params, &found));
      if (!options.label_filter.empty()) {
        int64_t passing = 0;
        for (const SegmentHit& h : found)
          passing += passing_motion(h.key.motion_id) != nullptr ? 1 : 0;
        fewest_passing = std::min(fewest_passing, passing);
      }
      for (const SegmentHit& h : found) {
        auto key = std::make_pair(h.key.motion_id, h.key.segment);
        auto it = best.find(key);
        if (it == best.end() || h.distance < it->second.distance)
          best[key] = h;
      }
    }
    if (fewest_passing >= wanted || request >= total) break;
    request = std::min<int64_t>(total, request * 4);
  }
  std::vector<QueryHit> merged;
  for (const auto& [key, h] : best) {
    const IndexedMotion* m = passing_motion(key.first);
    if (m == nullptr) continue;
    QueryHit q;
    q.motion = m->name;
    q.segment = key.second;
    q.distance = h.distance;
    q.label = m->label;
    q.part_distances = h.part_distances;
    merged.push_back(std::move(q));
  }
  std::sort(merged.begin(), merged.end(), [](const QueryHit& a, const QueryHit& b) {
    if (a.distance != b.distance) return a.distance < b.distance;
    if (a.motion != b.motion) return a.motion < b.motion;
    return a.segment < b.segment;
  });
  hits->clear();
  for (int64_t i = options.offset;
       i < static_cast<int64_t>(merged.size()) && i < wanted; ++i)
    hits->push_back(std::move(merged[i]));
  return Status::OK();
}

Status MotionStore::QueryByMotion(const std::string& name, int segment,
                                  const QueryOptions& options,
                                  std::vector<QueryHit>* hits) {
  std::vector<std::vector<float>> queries;
  int64_t id = 0;
  {
    std::shared_lock<std::shared_mutex> lock(index_mu_);
    auto by_name = ids_by_name_.find(name);
    if (by_name == ids_by_name_.end())
      return Status::NotFound("motion '" + name + "' not found");
    id = by_name->second;
    const std::vector<float>& features = motions_.at(id).features;
    const int segments = static_cast<int>(features.size() / kFeatureDims);
    auto copy_segment = [&](int s) {
      queries.emplace_back(features.begin() + static_cast<ptrdiff_t>(s) * kFeatureDims,
                           features.begin() + static_cast<ptrdiff_t>(s + 1) * kFeatureDims);
    };
    if (segment < 0) {
      for (int s = 0; s < segments; ++s) copy_segment(s);
    } else {
      if (segment >= segments)
        return Status::InvalidArgument(
            "segment " + std::to_string(segment) + " out of range: motion '" +
            name + "' has " + std::to_string(segments) + " segments");
      copy_segment(segment);
    }
  }
  return SearchIndex(queries, id, options, hits);
}

Status MotionStore::QueryByFeatures(const std::vector<float>& features,
                                    const QueryOptions& options,
                                    std::vector<QueryHit>* hits) {
  if (static_cast<int>(features.size()) != kFeatureDims)
    return Status::InvalidArgument("feature vector has " +
                                   std::to_string(features.size()) +
                                   " values, expected " +
                                   std::to_string(kFeatureDims));
  return SearchIndex({features}, -1, options, hits);
}

Status MotionStore::QueryByClip(const Motion& clip, const QueryOptions& options,
                                std::vector<QueryHit>* hits) {
  MOTIONDB_RETURN_IF_ERROR(CheckPositions(clip));
  MotionModel model;
  MOTIONDB_RETURN_IF_ERROR(FitMotion(clip, FitOptions(), &model));
  std::vector<std::vector<float>> queries(model.segments.size());
  for (size_t i = 0; i < model.segments.size(); ++i)
    MOTIONDB_RETURN_IF_ERROR(
        ComputeSegmentFeatures(clip, model.segments[i], &queries[i]));
  return SearchIndex(queries, -1, options, hits);
}

Status MotionStore::GetMotion(const std::string& name, StoredMotion* motion) {
  return catalog_->GetMotion(name, motion);
}

Status MotionStore::ListMotions(std::vector<MotionSummary>* out) {
  return catalog_->ListMotions(out);
}

Status MotionStore::DeleteMotion(const std::string& name) {
  std::lock_guard<std::mutex> writer(write_mu_);
  int64_t id = 0;
  MOTIONDB_RETURN_IF_ERROR(catalog_->DeleteMotion(name, &id));
  std::unique_lock<std::shared_mutex> lock(index_mu_);
  auto it = motions_.find(id);
  if (it != motions_.end()) {
    ids_by_name_.erase(it->second.name);
    motions_.erase(it);
  }
  Status st = index_->RemoveMotion(id);
  lock.unlock();
  MaintainIndex();
  return st;
}

void MotionStore::MaintainIndex() {
  // Only the writer (holding write_mu_) changes the index and searches only
  // read it, so planning (the tree build, up to seconds at 1M segments)
  // needs no index lock; queries wait only for the swap.
  while (std::unique_ptr<FeatureIndex::Maintenance> plan =
             index_->PlanMaintenance()) {
    {
      std::unique_lock<std::shared_mutex> lock(index_mu_);
      index_->CommitMaintenance(plan.get());
    }
    plan.reset();  // frees the replaced trees while queries run
  }
}

Status MotionStore::Stats(StoreStats* stats) {
  MOTIONDB_RETURN_IF_ERROR(catalog_->Stats(&stats->catalog));
  std::shared_lock<std::shared_mutex> lock(index_mu_);
  stats->indexed_segments = index_->size();
  return Status::OK();
}

}  // namespace motiondb
