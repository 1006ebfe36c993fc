// LevelledIndex: the bookkeeping both kd-tree indexes share (internal to
// index/). The logarithmic method (Bentley & Saxe): a write buffer of at
// most kBufferRows rows scanned linearly, and levels 0, 1, ... where level
// i holds at most kBufferRows * kGrowth^(i+1) rows in one immutable tree.
// A full buffer is merged upwards into one new tree; removals tombstone
// rows and a level more than half dead is rebuilt. Both are planned (the
// tree built) by a const PlanFlush/PlanRebuild and swapped in by Commit;
// with deferred maintenance (FeatureIndex::SetDeferredMaintenance) the
// caller runs the two phases, and the buffer may exceed kBufferRows until
// it does. `Level` is the tree
// type (fields feats, keys, dead, live; rows(), row(r)); `BuildLevel`
// builds one over all-live rows and may throw (nothing changes then).
// Subclasses implement Search over ScanBuffer() and levels().
#ifndef MOTIONDB_INDEX_LEVELLED_INDEX_H_
#define MOTIONDB_INDEX_LEVELLED_INDEX_H_

#include <algorithm>
#include <cstdint>
#include <exception>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "index/feature_distance.h"
#include "index/feature_index.h"

namespace motiondb {
namespace levelled_internal {

// Rows in the write buffer before it becomes a tree.
constexpr size_t kBufferRows = 256;
// Capacity ratio of consecutive levels.
constexpr size_t kGrowth = 8;

template <typename Level, std::unique_ptr<Level> (*BuildLevel)(
                              std::vector<float>, std::vector<SegmentKey>)>
class LevelledIndex : public FeatureIndex {
 public:
  Status Add(const SegmentKey& key,
             const std::vector<float>& features) override {
    MOTIONDB_RETURN_IF_ERROR(feature_internal::ValidateFeatures(features));
    auto found = motions_.find(key.motion_id);
    if (found != motions_.end()) {
      for (const Loc& loc : found->second) {
        if (loc.segment == key.segment) {
          return Status::AlreadyExists(
              "segment " + std::to_string(key.segment) + " of motion id " +
              std::to_string(key.motion_id) + " is already indexed");
        }
      }
    }
    try {
      std::vector<Loc>& locs = motions_[key.motion_id];
      ReserveFor(&locs, 1);
      ReserveFor(&buffer_feats_, kFeatureDims);
      ReserveFor(&buffer_keys_, 1);
      // No allocation below: the add is all or nothing.
      locs.push_back(Loc{key.segment, kInBuffer,
                         static_cast<uint32_t>(buffer_keys_.size())});
      buffer_feats_.insert(buffer_feats_.end(), features.begin(),
                           features.end());
      buffer_keys_.push_back(key);
      ++live_;
    } catch (const std::exception& e) {
      return Status::ResourceExhausted(std::string("kd-tree index add: ") +
                                       e.what());
    }
    ++version_;
    if (!deferred_ && buffer_keys_.size() >= kBufferRows) {
      // The row is stored and searchable either way; a failed merge
      // (out of memory) leaves the buffer larger and is retried next add.
      try {
        Commit(PlanFlush().get());
      } catch (const std::exception&) {
      }
    }
    return Status::OK();
  }

  Status RemoveMotion(int64_t motion_id) override {
    auto found = motions_.find(motion_id);
    if (found == motions_.end()) return Status::OK();
    std::vector<int> touched;
    try {
      touched.reserve(found->second.size());
    } catch (const std::exception& e) {
      return Status::ResourceExhausted(std::string("kd-tree index remove: ") +
                                       e.what());
    }
    // No allocation below.
    std::vector<Loc> locs = std::move(found->second);
    motions_.erase(found);
    bool buffer_touched = false;
    for (const Loc& loc : locs) {
      if (loc.level == kInBuffer) {
        buffer_touched = true;
      } else {
        Level& level = *levels_[loc.level];
        level.dead[loc.row] = 1;
        --level.live;
        touched.push_back(loc.level);
      }
      --live_;
    }
    ++version_;
    if (buffer_touched) CompactBuffer(motion_id);
    for (int i : touched) {
      std::unique_ptr<Level>& level = levels_[i];
      if (level == nullptr) continue;  // already handled
      if (level->live == 0) {
        level.reset();
      } else if (!deferred_ && level->live * 2 < level->rows()) {
        // More than half dead: rebuild from the live rows. On failure the
        // tombstoned level stays, which is still correct.
        try {
          Commit(PlanRebuild(i).get());
        } catch (const std::exception&) {
        }
      }
    }
    return Status::OK();
  }

  void SetDeferredMaintenance(bool deferred) override { deferred_ = deferred; }

  // A due buffer merge first, else the rebuild of one half-dead level.
  // A plan that cannot be built (out of memory) is skipped: the index stays
  // correct, only larger, and the next call tries again.
  std::unique_ptr<FeatureIndex::Maintenance> PlanMaintenance() const override {
    try {
      if (buffer_keys_.size() >= kBufferRows) return PlanFlush();
      for (size_t i = 0; i < levels_.size(); ++i) {
        if (levels_[i] != nullptr && levels_[i]->live * 2 < levels_[i]->rows())
          return PlanRebuild(static_cast<int>(i));
      }
    } catch (const std::exception&) {
    }
    return nullptr;
  }

  void CommitMaintenance(FeatureIndex::Maintenance* plan) override {
    auto* p = dynamic_cast<Plan*>(plan);
    if (p == nullptr || p->version != version_) return;  // stale or foreign
    Commit(p);
  }

  int64_t size() const override { return static_cast<int64_t>(live_); }

 protected:
  // Offers every buffered row (except `exclude_motion_id`'s) to `top`.
  void ScanBuffer(const feature_internal::PreparedQuery& pq,
                  int64_t exclude_motion_id,
                  feature_internal::TopK* top) const {
    for (size_t r = 0; r < buffer_keys_.size(); ++r) {
      const SegmentKey& key = buffer_keys_[r];
      if (key.motion_id == exclude_motion_id) continue;
      const float* row = &buffer_feats_[r * kFeatureDims];
      top->Offer(feature_internal::WeightedDistance(pq, row, top->worst()), key,
                 row);
    }
  }
  // levels_[i]: null or a tree of at most Capacity(i) rows.
  const std::vector<std::unique_ptr<Level>>& levels() const { return levels_; }

 private:
  static constexpr int kInBuffer = -1;

  // Where a live segment is: the buffer or (level, row).
  struct Loc {
    int segment;
    int level;  // kInBuffer or an index into levels_
    uint32_t row;
  };

  // Room for `more` elements in *v, growing it geometrically: a buffer
  // filled by many Adds (deferred maintenance at Open) is not copied once
  // per row. Throws like reserve.
  template <typename T>
  static void ReserveFor(std::vector<T>* v, size_t more) {
    if (v->size() + more > v->capacity()) v->reserve(std::max(v->size() + more, 2 * v->capacity()));
  }

  // Records a live segment's new place; does not allocate.
  void SetLoc(const SegmentKey& key, int level, size_t row) {
    Loc* loc = FindLoc(key);
    if (loc == nullptr) return;  // unreachable for live rows
    loc->level = level;
    loc->row = static_cast<uint32_t>(row);
  }

  // Where a live segment's location is recorded; null if absent. Const so
  // that a const planner can find the entries its Commit will write.
  Loc* FindLoc(const SegmentKey& key) const {
    auto found = motions_.find(key.motion_id);
    if (found == motions_.end()) return nullptr;
    for (const Loc& loc : found->second) {
      if (loc.segment == key.segment) return const_cast<Loc*>(&loc);
    }
    return nullptr;
  }

  // Appends the live rows of `level` to feats/keys.
  static void AppendLive(const Level& level, std::vector<float>* feats,
                         std::vector<SegmentKey>* keys) {
    for (size_t r = 0; r < level.rows(); ++r) {
      if (level.dead[r]) continue;
      feats->insert(feats->end(), level.row(r), level.row(r) + kFeatureDims);
      keys->push_back(level.keys[r]);
    }
  }

  // Rows level i may hold: kBufferRows * kGrowth^(i+1).
  static size_t Capacity(size_t level) {
    size_t cap = kBufferRows * kGrowth;
    for (size_t i = 0; i < level; ++i) cap *= kGrowth;
    return cap;
  }

  // A tree built for levels_[target], replacing it and, when
  // `takes_buffer` (a flush), also levels_[0..target) and the write
  // buffer; valid while version_ is.
  struct Plan : FeatureIndex::Maintenance {
    uint64_t version = 0;
    size_t target = 0;
    bool takes_buffer = false;
    std::unique_ptr<Level> level;
    // locs[r]: where level row r's location is recorded in motions_, found
    // while planning so that the swap under the lock is a pointer write per
    // row, not a hash lookup (1M rows: 104 ms -> a few ms).
    std::vector<Loc*> locs;
    // The levels the commit replaced (freed with the plan, off the lock).
    std::vector<std::unique_ptr<Level>> replaced;
  };

  // Fills plan->locs. motions_ is only read; the pointers are written in
  // Commit, which the version check confines to an unchanged index.
  void FindLocs(Plan* plan) const {
    const Level& level = *plan->level;
    plan->locs.resize(level.rows());
    for (size_t r = 0; r < level.rows(); ++r) plan->locs[r] = FindLoc(level.keys[r]);
  }

  // Plans merging the buffer, and levels 0, 1, ... in turn, until the
  // merged rows fit a level's capacity; that level gets a new tree over
  // all of them and the levels below it become empty. Throws on
  // allocation failure (nothing has changed then).
  std::unique_ptr<Plan> PlanFlush() const {
    size_t target = 0;
    size_t rows = buffer_keys_.size();
    for (;; ++target) {
      if (target < levels_.size() && levels_[target] != nullptr) {
        rows += levels_[target]->live;
      }
      if (rows <= Capacity(target)) break;
    }
    std::vector<float> feats;
    std::vector<SegmentKey> keys;
    feats.reserve(rows * kFeatureDims);
    keys.reserve(rows);
    for (size_t i = 0; i <= target && i < levels_.size(); ++i) {
      if (levels_[i] != nullptr) AppendLive(*levels_[i], &feats, &keys);
    }
    feats.insert(feats.end(), buffer_feats_.begin(), buffer_feats_.end());
    keys.insert(keys.end(), buffer_keys_.begin(), buffer_keys_.end());
    auto plan = std::make_unique<Plan>();
    plan->version = version_;
    plan->target = target;
    plan->takes_buffer = true;
    plan->replaced.reserve(target + 1);
    plan->level = BuildLevel(std::move(feats), std::move(keys));
    FindLocs(plan.get());
    return plan;
  }

  // Plans rebuilding level i from its live rows. Throws like PlanFlush.
  std::unique_ptr<Plan> PlanRebuild(int i) const {
    std::vector<float> feats;
    std::vector<SegmentKey> keys;
    feats.reserve(levels_[i]->live * kFeatureDims);
    keys.reserve(levels_[i]->live);
    AppendLive(*levels_[i], &feats, &keys);
    auto plan = std::make_unique<Plan>();
    plan->version = version_;
    plan->target = static_cast<size_t>(i);
    plan->replaced.reserve(1);
    plan->level = BuildLevel(std::move(feats), std::move(keys));
    FindLocs(plan.get());
    return plan;
  }

  // Swaps a plan's tree in; the levels it replaces move into the plan.
  // Throws only before changing anything.
  void Commit(Plan* plan) {
    if (plan->target >= levels_.size()) levels_.resize(plan->target + 1);
    // No allocation from here on (plan->replaced is reserved).
    const size_t clear_below = plan->takes_buffer ? plan->target : 0;
    for (size_t i = 0; i < clear_below; ++i) {
      if (levels_[i] != nullptr) plan->replaced.push_back(std::move(levels_[i]));
    }
    if (levels_[plan->target] != nullptr)
      plan->replaced.push_back(std::move(levels_[plan->target]));
    if (plan->takes_buffer) {
      buffer_feats_.clear();
      buffer_keys_.clear();
    }
    const int target = static_cast<int>(plan->target);
    for (size_t r = 0; r < plan->locs.size(); ++r) {
      Loc* loc = plan->locs[r];
      if (loc == nullptr) continue;  // unreachable for live rows
      loc->level = target;
      loc->row = static_cast<uint32_t>(r);
    }
    levels_[plan->target] = std::move(plan->level);
    ++version_;
  }

  // Drops the buffer rows of `motion_id`, keeping the others in order.
  void CompactBuffer(int64_t motion_id) {
    size_t out = 0;
    for (size_t r = 0; r < buffer_keys_.size(); ++r) {
      if (buffer_keys_[r].motion_id == motion_id) continue;
      if (out != r) {
        buffer_keys_[out] = buffer_keys_[r];
        std::copy_n(&buffer_feats_[r * kFeatureDims], kFeatureDims,
                    &buffer_feats_[out * kFeatureDims]);
        SetLoc(buffer_keys_[out], kInBuffer, out);
      }
      ++out;
    }
    buffer_keys_.resize(out);
    buffer_feats_.resize(out * kFeatureDims);
  }

  // Write buffer, linear scan.
  std::vector<float> buffer_feats_;
  std::vector<SegmentKey> buffer_keys_;
  // levels_[i]: null or a tree of at most Capacity(i) rows.
  std::vector<std::unique_ptr<Level>> levels_;
  // Live segments by motion id.
  std::unordered_map<int64_t, std::vector<Loc>> motions_;
  size_t live_ = 0;
  // Bumped by every change, so a stale Plan is never committed.
  uint64_t version_ = 0;
  bool deferred_ = false;
};

}  // namespace levelled_internal
}  // namespace motiondb

#endif  // MOTIONDB_INDEX_LEVELLED_INDEX_H_
