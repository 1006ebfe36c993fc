// NewFlannIndex: exact part-weighted k-NN over FLANN single kd-trees
// (the design card's FLANN index; NewKdTreeIndex is our own tree, same
// levels, measured in bench/index_bench).
//
// Why not FLANN's own incremental API: in FLANN 1.9.2,
// KDTreeSingleIndex::addPoints() calls buildIndex() on every call (a full
// O(n log n) rebuild per added motion), and removePoint() renumbers points
// on the next rebuild, so internal indices stop matching ours. Instead this
// index uses the logarithmic method (Bentley & Saxe):
//
//   * a small write buffer (at most kBufferRows rows) scanned linearly;
//   * levels 0, 1, 2, ...: level i holds at most kBufferRows * 8^(i+1)
//     rows in an immutable FLANN KDTreeSingleIndex. When the buffer fills,
//     it is merged with levels 0, 1, ... until the rows fit the capacity of
//     the level reached, which gets one new tree over all of them (the
//     levels below become empty). A row is rebuilt O(8) times per level, so
//     an add costs O(8 log_8(n) log n) amortised, and a search visits only
//     log_8(n / 256) + 1 trees (4 at a million rows), nearly all of the
//     rows sitting in the largest one;
//   * removal marks rows dead (tombstones), which the search skips; a level
//     that is more than half dead is rebuilt from its live rows.
//
// Each level owns its rows (features, keys, tombstones) and is never
// modified while its tree exists, so the raw pointers FLANN keeps into the
// features stay valid; levels are replaced whole, never edited in place.
//
// Exactness. FLANN's kd-tree search is exact at eps = 0 for any distance
// that is a sum of non-negative per-dimension terms, which the
// part-weighted squared distance is (weight w_p on each of part p's dims;
// weight 0 just makes that dimension's bound 0). Query-time weights reach
// the functor through a thread-local pointer, so concurrent searches with
// different weights are safe. The leaf distance is computed by the same
// WeightedDistance() as brute force, so candidate distances are bit-equal
// to the reference, and the result set orders them exactly (distance, then
// key) in TopK. The only rounding FLANN adds is in its incremental
// lower bound of a subtree (a sum of ~depth doubles); the result set
// therefore reports its k-th distance inflated by a relative 1e-9 (plus an
// absolute 1e-300 for underflow), so no subtree holding a point at or
// below the true k-th distance is ever pruned and ties at the k-th
// boundary are resolved by key exactly as the linear scan does.
// Excluded and dead rows are simply not offered to the result set.
#include <algorithm>
#include <cstdint>
#include <exception>
#include <limits>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <flann/flann.hpp>

#include "index/feature_distance.h"
#include "index/feature_index.h"

namespace motiondb {
namespace {

using feature_internal::PreparedQuery;
using feature_internal::TopK;
using feature_internal::WeightedDistance;

// Rows in the write buffer before it becomes a tree.
constexpr size_t kBufferRows = 256;
// Capacity ratio of consecutive levels.
constexpr size_t kGrowth = 8;
// FLANN leaf size: 24 measured ~20% faster than 12 on clustered features.
constexpr int kLeafMaxSize = 24;
// Slack on the k-th distance handed to FLANN's pruning test (see top).
constexpr double kBoundRelativeSlack = 1e-9;
constexpr double kBoundAbsoluteSlack = 1e-300;

// The prepared query of the search running on this thread (set by Search).
thread_local const PreparedQuery* tls_query = nullptr;

// FLANN distance functor: sum over dims of w[part(dim)] * (a - b)^2.
struct PartWeightedL2 {
  typedef bool is_kdtree_distance;
  typedef float ElementType;
  typedef double ResultType;

  template <typename Iterator1, typename Iterator2>
  ResultType operator()(Iterator1 /*query*/, Iterator2 b, size_t /*size*/,
                        ResultType worst_dist = -1) const {
    // FLANN passes the query first; tls_query holds it prepared.
    // size is always kFeatureDims (every index holds 18-float rows).
    const ResultType limit = worst_dist < 0
                                 ? std::numeric_limits<ResultType>::infinity()
                                 : worst_dist;
    return WeightedDistance(*tls_query, &b[0], limit);
  }

  template <typename U, typename V>
  ResultType accum_dist(const U& a, const V& b, int dim) const {
    const double diff = static_cast<double>(a) - static_cast<double>(b);
    return tls_query->dim_weight[dim] * (diff * diff);
  }
};

using Tree = flann::KDTreeSingleIndex<PartWeightedL2>;

// Sets tls_query for the lifetime of one search.
class QueryScope {
 public:
  explicit QueryScope(const PreparedQuery* q) : saved_(tls_query) {
    tls_query = q;
  }
  ~QueryScope() { tls_query = saved_; }
  QueryScope(const QueryScope&) = delete;
  QueryScope& operator=(const QueryScope&) = delete;

 private:
  const PreparedQuery* saved_;
};

// One immutable tree and the rows it indexes.
struct Level {
  std::vector<float> feats;  // rows x kFeatureDims; FLANN points into it
  std::vector<SegmentKey> keys;
  std::vector<uint8_t> dead;
  size_t live = 0;
  std::unique_ptr<Tree> tree;

  size_t rows() const { return keys.size(); }
  const float* row(size_t r) const { return &feats[r * kFeatureDims]; }
};

// Builds a level over `feats`/`keys` (all live). Throws on allocation
// failure; nothing else is touched, so callers commit only on success.
std::unique_ptr<Level> BuildLevel(std::vector<float> feats,
                                  std::vector<SegmentKey> keys) {
  auto level = std::make_unique<Level>();
  level->feats = std::move(feats);
  level->keys = std::move(keys);
  level->dead.assign(level->keys.size(), 0);
  level->live = level->keys.size();
  if (level->live > 0) {
    flann::Matrix<float> data(level->feats.data(), level->keys.size(),
                              kFeatureDims);
    level->tree = std::make_unique<Tree>(
        data, flann::KDTreeSingleIndexParams(kLeafMaxSize, /*reorder=*/true),
        PartWeightedL2());
    level->tree->buildIndex();
  }
  return level;
}

// Adapts TopK to FLANN's result set for the rows of one level.
class LevelResultSet : public flann::ResultSet<double> {
 public:
  LevelResultSet(TopK* top, const Level* level, int64_t exclude_motion_id)
      : top_(top), level_(level), exclude_(exclude_motion_id) {}

  bool full() const override { return top_->full(); }

  void addPoint(double dist, size_t index) override {
    if (level_->dead[index]) return;
    const SegmentKey& key = level_->keys[index];
    if (key.motion_id == exclude_) return;
    top_->Offer(dist, key, level_->row(index));
  }

  // The pruning bound: the k-th distance plus slack (inf until k found).
  double worstDist() const override {
    return top_->worst() * (1.0 + kBoundRelativeSlack) + kBoundAbsoluteSlack;
  }

 private:
  TopK* top_;
  const Level* level_;
  int64_t exclude_;
};

class FlannIndex : public FeatureIndex {
 public:
  Status Add(const SegmentKey& key, const std::vector<float>& features) override {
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
      locs.reserve(locs.size() + 1);
      buffer_feats_.reserve(buffer_feats_.size() + kFeatureDims);
      buffer_keys_.reserve(buffer_keys_.size() + 1);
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
    if (buffer_keys_.size() >= kBufferRows) {
      // The row is stored and searchable either way; a failed merge
      // (out of memory) leaves the buffer larger and is retried next add.
      try {
        FlushBuffer();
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
    if (buffer_touched) CompactBuffer(motion_id);
    for (int i : touched) {
      std::unique_ptr<Level>& level = levels_[i];
      if (level == nullptr) continue;  // already handled
      if (level->live == 0) {
        level.reset();
      } else if (level->live * 2 < level->rows()) {
        // More than half dead: rebuild from the live rows. On failure the
        // tombstoned level stays, which is still correct.
        try {
          RebuildLevel(i);
        } catch (const std::exception&) {
        }
      }
    }
    return Status::OK();
  }

  Status Search(const std::vector<float>& query, const SearchParams& params,
                std::vector<SegmentHit>* hits) const override {
    MOTIONDB_RETURN_IF_ERROR(feature_internal::ValidateSearch(query, params));
    try {
      const PreparedQuery pq(query.data(), params.part_weights.data());
      QueryScope scope(&pq);
      const float* q = query.data();
      TopK top(params.k);
      for (size_t r = 0; r < buffer_keys_.size(); ++r) {
        const SegmentKey& key = buffer_keys_[r];
        if (key.motion_id == params.exclude_motion_id) continue;
        const float* row = &buffer_feats_[r * kFeatureDims];
        top.Offer(WeightedDistance(pq, row, top.worst()), key, row);
      }
      const flann::SearchParams flann_params(flann::FLANN_CHECKS_UNLIMITED,
                                             /*eps=*/0.0f);
      // Largest level first: it tightens the bound for the others.
      for (size_t i = levels_.size(); i-- > 0;) {
        const Level* level = levels_[i].get();
        if (level == nullptr || level->live == 0) continue;
        LevelResultSet result(&top, level, params.exclude_motion_id);
        level->tree->findNeighbors(result, q, flann_params);
      }
      *hits = top.Take(q);
    } catch (const std::exception& e) {
      return Status::ResourceExhausted(std::string("kd-tree search: ") +
                                       e.what());
    }
    return Status::OK();
  }

  int64_t size() const override { return static_cast<int64_t>(live_); }

 private:
  static constexpr int kInBuffer = -1;

  // Where a live segment is: the buffer or (level, row).
  struct Loc {
    int segment;
    int level;  // kInBuffer or an index into levels_
    uint32_t row;
  };

  // Records a live segment's new place; does not allocate.
  void SetLoc(const SegmentKey& key, int level, size_t row) {
    auto found = motions_.find(key.motion_id);
    if (found == motions_.end()) return;  // unreachable for live rows
    for (Loc& loc : found->second) {
      if (loc.segment == key.segment) {
        loc.level = level;
        loc.row = static_cast<uint32_t>(row);
        return;
      }
    }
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

  // Merges the buffer, and levels 0, 1, ... in turn, until the merged rows
  // fit a level's capacity; that level gets a new tree over all of them and
  // the levels below it become empty. Leaves everything unchanged if
  // building throws.
  void FlushBuffer() {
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
    std::unique_ptr<Level> level = BuildLevel(std::move(feats), std::move(keys));
    if (target >= levels_.size()) levels_.resize(target + 1);  // before commit
    // Commit (no allocation from here on).
    for (size_t i = 0; i < target; ++i) levels_[i].reset();
    buffer_feats_.clear();
    buffer_keys_.clear();
    for (size_t r = 0; r < level->rows(); ++r) {
      SetLoc(level->keys[r], static_cast<int>(target), r);
    }
    levels_[target] = std::move(level);
  }

  void RebuildLevel(int i) {
    std::vector<float> feats;
    std::vector<SegmentKey> keys;
    feats.reserve(levels_[i]->live * kFeatureDims);
    keys.reserve(levels_[i]->live);
    AppendLive(*levels_[i], &feats, &keys);
    std::unique_ptr<Level> level = BuildLevel(std::move(feats), std::move(keys));
    for (size_t r = 0; r < level->rows(); ++r) SetLoc(level->keys[r], i, r);
    levels_[i] = std::move(level);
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
};

}  // namespace

std::unique_ptr<FeatureIndex> NewFlannIndex() {
  return std::make_unique<FlannIndex>();
}

}  // namespace motiondb
