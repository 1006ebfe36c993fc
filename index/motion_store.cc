#include "index/motion_store.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>

#include "core/features/features.h"
#include "core/features/window_features.h"

namespace motiondb {

namespace {

// "auto", "cuts" or "none": how `o` segments a motion.
std::string SegmentationName(const FitOptions& o) {
  if (!o.cuts.empty()) return "cuts";
  return o.auto_segments ? "auto" : "none";
}

std::string FitSettingsJson(const FitOptions& o) {
  std::string s = "{\"oscillators\": " + std::to_string(o.oscillators) +
                  ", \"satellites\": " + std::to_string(o.satellites) +
                  ", \"basis\": \"" + BasisKindName(o.basis) + "\", \"cuts\": [";
  for (size_t i = 0; i < o.cuts.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(o.cuts[i]);
  }
  s += "], \"segments\": \"" + SegmentationName(o) + "\", \"size\": \"" +
       (o.auto_size ? "auto" : "fixed") + "\"";
  // Only when not the default, so motions fitted before the option compare
  // equal to a harmonic re-fit.
  if (o.centers != CenterKind::kHarmonic)
    s += std::string(", \"centers\": \"") + CenterKindName(o.centers) + "\"";
  return s + "}";
}

MotionSummary Summarize(const StoredMotion& m) {
  MotionSummary s;
  s.id = m.id;
  s.name = m.name;
  s.label = m.label;
  s.source_file = m.source_file;
  s.source_format = m.source_format;
  s.content_hash = m.content_hash.empty() ? m.legacy_hash : m.content_hash;
  if (!m.model.segments.empty()) s.basis = m.model.segments.front().basis;
  s.fps = m.fps;
  s.frames = m.frames;
  s.points = static_cast<int>(m.point_names.size());
  s.segments = static_cast<int>(m.model.segments.size());
  s.relative_error = m.model.relative_error;
  s.mpjpe_mm = m.model.mpjpe_mm;
  s.created_unix = m.created_unix;
  s.segmentation = m.segmentation;
  s.has_source = m.has_source || m.source.size() > 0;
  return s;
}

MotionIndexEntry EntryFor(const StoredMotion& m) {
  MotionIndexEntry e;
  e.id = m.id;
  e.name = m.name;
  e.label = m.label;
  e.fps = m.fps;
  e.frames = m.frames;
  for (const SegmentModel& s : m.model.segments) e.segment_starts.push_back(s.start);
  e.segment_features = m.segment_features;
  e.whole_features = m.whole_features;
  e.window_features = m.window_features;
  return e;
}

// `stored` as a Motion with `positions` (its recording or reconstruction).
Motion AsMotion(const StoredMotion& stored, Eigen::MatrixXd positions) {
  Motion motion;
  motion.name = stored.name;
  motion.label = stored.label;
  motion.source_format = stored.source_format;
  motion.source_file = stored.source_file;
  motion.fps = stored.fps;
  motion.point_names = stored.point_names;
  motion.point_parts = stored.point_parts;
  motion.point_parents = stored.point_parents;
  if (motion.point_parts.empty()) motion.point_parts.assign(stored.point_names.size(), -1);
  motion.positions = std::move(positions);
  return motion;
}

// The fields of `motion` a StoredMotion keeps as they are (AsMotion's
// inverse, without label and positions).
void CopyMotionFields(const Motion& motion, StoredMotion* m) {
  m->name = motion.name;
  m->source_file = motion.source_file;
  m->source_format = motion.source_format;
  m->fps = motion.fps;
  m->frames = motion.frames();
  m->point_names = motion.point_names;
  m->point_parts = motion.point_parts;
  m->point_parents = motion.point_parents;
}

// Fits `motion` and computes everything it is retrieved by into `m`.
Status FitAndDescribe(const Motion& motion, const IngestOptions& options, StoredMotion* m) {
  const std::function<Status()> fit = [&]() -> Status {
    MOTIONDB_RETURN_IF_ERROR(FitMotion(motion, options.fit, &m->model));
    MotionFeatures features;
    MOTIONDB_RETURN_IF_ERROR(ComputeMotionFeatures(motion, m->model, &features));
    m->segment_features = std::move(features.segments);
    m->whole_features = std::move(features.whole);
    m->window_features = std::move(features.windows);
    return Status::OK();
  };
  MOTIONDB_RETURN_IF_ERROR(options.fit_runner ? options.fit_runner(fit) : fit());
  m->segmentation = SegmentationName(options.fit);
  m->fit_settings_json = FitSettingsJson(options.fit);
  return Status::OK();
}

// Calls `progress`, when set, with one OpenProgress.
Status Report(const std::function<Status(const OpenProgress&)>& progress,
              OpenProgress::Stage stage, size_t done, size_t total) {
  if (!progress) return Status::OK();
  OpenProgress p;
  p.stage = stage;
  p.done = static_cast<int64_t>(done);
  p.total = static_cast<int64_t>(total);
  return progress(p);
}

}  // namespace

Status MotionStore::Open(const std::string& db_path,
                         std::unique_ptr<MotionStore>* out) {
  return Open(db_path, StoreOptions(), out);
}

Status MotionStore::Open(const std::string& db_path, const StoreOptions& options,
                         std::unique_ptr<MotionStore>* out) {
  if (options.index != "flann" && options.index != "kdtree")
    return Status::InvalidArgument("index: unknown index '" + options.index +
                                   "' (expected flann or kdtree)");
  std::unique_ptr<MotionStore> store(new MotionStore());
  for (IndexSet* set : {&store->index_, &store->tempo_index_})
    for (auto& index : *set) index = options.index == "flann" ? NewFlannIndex() : NewKdTreeIndex();
  // Adds only fill the write buffers; BuildIndex builds each tree once at
  // the end. From then on searches run concurrently, so trees are built
  // off the lock (MaintainIndex).
  for (IndexSet* set : {&store->index_, &store->tempo_index_})
    for (auto& index : *set) index->SetDeferredMaintenance(true);
  MOTIONDB_RETURN_IF_ERROR(Catalog::Open(db_path, &store->catalog_));
  MOTIONDB_RETURN_IF_ERROR(store->RecomputeStaleFeatures(options.progress));
  MOTIONDB_RETURN_IF_ERROR(store->BuildIndex(db_path, options.progress));
  *out = std::move(store);
  return Status::OK();
}

Status MotionStore::RecomputeFeatures(int64_t id) {
  StoredMotion m;
  MOTIONDB_RETURN_IF_ERROR(catalog_->GetMotionById(id, &m));
  // The kept recording when there is one, else the networks' replay.
  Eigen::MatrixXd positions;
  Status source = m.has_source ? catalog_->GetSource(id, &positions)
                               : Status::NotFound("no recording");
  if (!source.ok()) MOTIONDB_RETURN_IF_ERROR(ReconstructMotion(m.model, &positions));
  const Motion motion = AsMotion(m, std::move(positions));
  MotionFeatures f;
  MOTIONDB_RETURN_IF_ERROR(ComputeMotionFeatures(motion, m.model, &f));
  // Current segment vectors came from the recording at ingest: kept.
  if (m.segment_features_current) f.segments = m.segment_features;
  return catalog_->ReplaceFeatures(id, f.segments, f.whole, f.windows);
}

Status MotionStore::RecomputeStaleFeatures(
    const std::function<Status(const OpenProgress&)>& progress) {
  std::vector<int64_t> stale;
  MOTIONDB_RETURN_IF_ERROR(catalog_->ListStaleFeatures(&stale));
  if (stale.empty()) return Status::OK();
  const OpenProgress::Stage stage = OpenProgress::Stage::kRecomputing;
  MOTIONDB_RETURN_IF_ERROR(Report(progress, stage, 0, stale.size()));
  // Motions are independent: workers recompute them (the catalog
  // serialises their reads and writes), this thread reports each one done.
  std::mutex mu;
  std::condition_variable changed;
  size_t next = 0, done = 0;
  int running = 0;
  Status failed;  // the first error; stops the workers
  auto work = [&] {
    std::unique_lock<std::mutex> lock(mu);
    while (failed.ok() && next < stale.size()) {
      const int64_t id = stale[next++];
      lock.unlock();
      Status st;
      try {
        st = RecomputeFeatures(id);
      } catch (const std::exception& e) {  // no exception leaves a worker
        st = Status::ResourceExhausted(std::string("recomputing features: ") + e.what());
      }
      lock.lock();
      if (!st.ok() && failed.ok()) failed = st;
      ++done;
      changed.notify_all();
    }
    --running;
    changed.notify_all();
  };
  std::vector<std::thread> workers;
  const size_t wanted = std::min<size_t>(stale.size(), std::thread::hardware_concurrency());
  running = static_cast<int>(std::max<size_t>(wanted, 1));
  try {
    while (workers.size() < wanted) workers.emplace_back(work);
  } catch (const std::exception&) {
    std::lock_guard<std::mutex> lock(mu);
    running -= static_cast<int>(wanted - workers.size());  // never started
  }
  if (workers.empty()) {
    running = 1;
    work();  // no thread to spare: reports come after the last motion
  }
  std::unique_lock<std::mutex> lock(mu);
  for (size_t reported = 0;;) {
    changed.wait(lock, [&] { return (done > reported && failed.ok()) || running == 0; });
    while (reported < done && failed.ok()) {
      ++reported;
      lock.unlock();
      const Status st = Report(progress, stage, reported, stale.size());
      lock.lock();
      if (!st.ok() && failed.ok()) failed = st;
    }
    if (running == 0) break;
  }
  lock.unlock();
  for (std::thread& t : workers) t.join();
  return failed;
}

Status MotionStore::BuildIndex(const std::string& db_path,
                               const std::function<Status(const OpenProgress&)>& progress) {
  std::vector<MotionIndexEntry> entries;
  MOTIONDB_RETURN_IF_ERROR(catalog_->ReadMotionIndex(&entries));
  const OpenProgress::Stage stage = OpenProgress::Stage::kIndexing;
  MOTIONDB_RETURN_IF_ERROR(Report(progress, stage, 0, entries.size()));
  for (size_t i = 0; i < entries.size(); ++i) {
    const Status st = AddToIndex(entries[i]);
    if (!st.ok())
      return Status::Corruption("rebuilding the index from " + db_path + ": " + st.message());
    entries[i] = MotionIndexEntry();  // the index holds its own copy
    // The last report waits for the trees.
    if (i + 1 < entries.size())
      MOTIONDB_RETURN_IF_ERROR(Report(progress, stage, i + 1, entries.size()));
  }
  BuildTrees();
  if (entries.empty()) return Status::OK();
  return Report(progress, stage, entries.size(), entries.size());
}

void MotionStore::BuildTrees() {
  // Independent indexes that nothing else reads yet: built side by side,
  // largest first, each on one thread.
  std::vector<FeatureIndex*> all;
  for (IndexSet* set : {&index_, &tempo_index_})
    for (auto& index : *set) all.push_back(index.get());
  std::sort(all.begin(), all.end(),
            [](FeatureIndex* a, FeatureIndex* b) { return a->size() > b->size(); });
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next++; i < all.size(); i = next++)
      while (std::unique_ptr<FeatureIndex::Maintenance> plan = all[i]->PlanMaintenance())
        all[i]->CommitMaintenance(plan.get());
  };
  const size_t threads = std::min<size_t>(all.size(), std::thread::hardware_concurrency());
  std::vector<std::thread> helpers;
  try {
    while (helpers.size() + 1 < threads) helpers.emplace_back(work);
  } catch (const std::exception&) {
    // Fewer threads: this one works through the rest.
  }
  work();
  for (std::thread& t : helpers) t.join();
}

Status MotionStore::AddToIndex(const MotionIndexEntry& e) {
  for (int s = 0; s < kWindowScales; ++s) {
    const std::vector<float>& all = e.window_features[s];
    for (size_t i = 0; i * kFeatureDims < all.size(); ++i) {
      const std::vector<float> one(all.begin() + i * kFeatureDims,
                                   all.begin() + (i + 1) * kFeatureDims);
      const SegmentKey key{e.id, static_cast<int>(i)};
      Status st = index_[s]->Add(key, one);
      if (st.ok()) st = tempo_index_[s]->Add(key, TempoFreeFeatures(one));
      if (!st.ok()) {
        RemoveFromIndex(e.id);
        return st;
      }
    }
  }
  IndexedMotion& m = motions_[e.id];
  m.name = e.name;
  m.label = e.label;
  m.fps = e.fps;
  m.frames = e.frames;
  m.segment_starts = e.segment_starts;
  m.segment_features.clear();
  for (const std::vector<float>& f : e.segment_features)
    m.segment_features.insert(m.segment_features.end(), f.begin(), f.end());
  m.whole_features = e.whole_features;
  ids_by_name_[e.name] = e.id;
  return Status::OK();
}

void MotionStore::RemoveFromIndex(int64_t id) {
  for (auto& index : index_) index->RemoveMotion(id);
  for (auto& index : tempo_index_) index->RemoveMotion(id);
  auto it = motions_.find(id);
  if (it == motions_.end()) return;
  ids_by_name_.erase(it->second.name);
  motions_.erase(it);
}

Status MotionStore::Ingest(const Motion& motion, const std::string& content_hash,
                           const IngestOptions& options, IngestResult* result) {
  if (motion.name.empty())
    return Status::InvalidArgument("motion name is empty");
  MOTIONDB_RETURN_IF_ERROR(CheckFinitePositions(motion));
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
  if (!options.legacy_content_hash.empty()) {
    Status st = catalog_->FindByHash(options.legacy_content_hash, &existing);
    if (st.ok()) {
      MOTIONDB_RETURN_IF_ERROR(
          catalog_->AdoptContentHash(options.legacy_content_hash, content_hash));
      return report_skip(existing);
    }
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
  MOTIONDB_RETURN_IF_ERROR(FitAndDescribe(motion, options, &m));
  CopyMotionFields(motion, &m);
  m.label = options.label.empty() ? motion.label : options.label;
  m.content_hash = content_hash;
  if (options.keep_source) m.source = motion.positions;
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
  {
    std::unique_lock<std::shared_mutex> lock(index_mu_);
    Status st = AddToIndex(EntryFor(m));
    if (!st.ok()) {
      // Keep catalog and index in step: undo the whole motion.
      int64_t ignored = 0;
      catalog_->DeleteMotion(m.name, &ignored);
      return st;
    }
  }
  MaintainIndex();
  result->stored_name = m.name;
  result->summary = Summarize(m);
  result->model = std::move(m.model);
  return Status::OK();
}

Status MotionStore::Resegment(const std::string& name, const IngestOptions& options,
                              ResegmentResult* result) {
  *result = ResegmentResult();
  StoredMotion m;
  MOTIONDB_RETURN_IF_ERROR(catalog_->GetMotion(name, &m));
  if (!m.has_source)
    return Status::FailedPrecondition(
        "motion '" + name + "' has no kept recording (stored before schema version 4 "
        "or without one), so it cannot be re-segmented; delete it and ingest its file again");
  if (m.segmentation == SegmentationName(options.fit) &&
      m.fit_settings_json == FitSettingsJson(options.fit)) {
    result->unchanged = true;
    result->summary = Summarize(m);
    result->model = std::move(m.model);
    return Status::OK();
  }
  Eigen::MatrixXd positions;
  MOTIONDB_RETURN_IF_ERROR(catalog_->GetSource(m.id, &positions));
  const Motion motion = AsMotion(m, std::move(positions));
  MOTIONDB_RETURN_IF_ERROR(FitAndDescribe(motion, options, &m));

  std::lock_guard<std::mutex> writer(write_mu_);
  MOTIONDB_RETURN_IF_ERROR(catalog_->ReplaceModel(m));
  {
    std::unique_lock<std::shared_mutex> lock(index_mu_);
    RemoveFromIndex(m.id);
    MOTIONDB_RETURN_IF_ERROR(AddToIndex(EntryFor(m)));
  }
  MaintainIndex();
  result->summary = Summarize(m);
  result->model = std::move(m.model);
  return Status::OK();
}

Status MotionStore::GetMotion(const std::string& name, StoredMotion* motion) {
  return catalog_->GetMotion(name, motion);
}

Status MotionStore::GetRecording(const std::string& name, StoredMotion* stored,
                                 Motion* recording) {
  MOTIONDB_RETURN_IF_ERROR(catalog_->GetMotion(name, stored));
  if (!stored->has_source)
    return Status::FailedPrecondition(
        "motion '" + name + "' has no kept recording (stored before schema version 4 "
        "or without one); delete it and ingest its file again");
  Eigen::MatrixXd positions;
  MOTIONDB_RETURN_IF_ERROR(catalog_->GetSource(stored->id, &positions));
  *recording = AsMotion(*stored, std::move(positions));
  return Status::OK();
}

Status MotionStore::ListMotions(std::vector<MotionSummary>* out) {
  return catalog_->ListMotions(out);
}

Status MotionStore::DeleteMotion(const std::string& name) {
  std::lock_guard<std::mutex> writer(write_mu_);
  int64_t id = 0;
  MOTIONDB_RETURN_IF_ERROR(catalog_->DeleteMotion(name, &id));
  {
    std::unique_lock<std::shared_mutex> lock(index_mu_);
    RemoveFromIndex(id);
  }
  MaintainIndex();
  return Status::OK();
}

void MotionStore::MaintainIndex() {
  // Only the writer (holding write_mu_) changes the indexes and searches
  // only read them, so planning (the tree build, up to seconds at 1M
  // entries) needs no index lock; queries wait only for the swap.
  for (IndexSet* set : {&index_, &tempo_index_}) {
    for (auto& index : *set) {
      while (std::unique_ptr<FeatureIndex::Maintenance> plan = index->PlanMaintenance()) {
        {
          std::unique_lock<std::shared_mutex> lock(index_mu_);
          index->CommitMaintenance(plan.get());
        }
        plan.reset();  // frees the replaced trees while queries run
      }
    }
  }
}

Status MotionStore::Stats(StoreStats* stats) {
  MOTIONDB_RETURN_IF_ERROR(catalog_->Stats(&stats->catalog));
  std::shared_lock<std::shared_mutex> lock(index_mu_);
  stats->indexed_segments = 0;
  for (const auto& [id, m] : motions_)
    stats->indexed_segments += static_cast<int64_t>(m.segment_starts.size());
  stats->indexed_windows = 0;
  for (const auto& index : index_) stats->indexed_windows += index->size();
  return Status::OK();
}

}  // namespace motiondb
