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
#include <flann/flann.hpp>
#include <limits>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "index/feature_distance.h"
#include "index/feature_index.h"
#include "index/levelled_index.h"

namespace motiondb {
namespace {

using feature_internal::PreparedQuery;
using feature_internal::TopK;
using feature_internal::WeightedDistance;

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

class FlannIndex : public levelled_internal::LevelledIndex<Level, BuildLevel> {
 public:
  Status Search(const std::vector<float>& query, const SearchParams& params,
                std::vector<SegmentHit>* hits) const override {
    MOTIONDB_RETURN_IF_ERROR(feature_internal::ValidateSearch(query, params));
    try {
      const PreparedQuery pq(query.data(), params.part_weights.data());
      QueryScope scope(&pq);
      const float* q = query.data();
      TopK top(params.k);
      ScanBuffer(pq, params.exclude_motion_id, &top);
      const flann::SearchParams flann_params(flann::FLANN_CHECKS_UNLIMITED,
                                             /*eps=*/0.0f);
      // Largest level first: it tightens the bound for the others.
      for (size_t i = levels().size(); i-- > 0;) {
        const Level* level = levels()[i].get();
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
};

}  // namespace

std::unique_ptr<FeatureIndex> NewFlannIndex() {
  return std::make_unique<FlannIndex>();
}

}  // namespace motiondb
