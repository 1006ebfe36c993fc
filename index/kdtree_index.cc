// NewKdTreeIndex: exact part-weighted k-NN over log-structured kd-trees.
//
// Why not FLANN's own incremental API: in FLANN 1.9.2,
// KDTreeSingleIndex::addPoints() calls buildIndex() on every call (a full
// O(n log n) rebuild per added motion), and removePoint() renumbers points
// on the next rebuild, so internal indices stop matching ours. Instead this
// index uses the logarithmic method (Bentley & Saxe):
//
//   * a small write buffer (at most kBufferRows rows) scanned linearly;
//   * levels 0, 1, 2, ...: level i holds at most kBufferRows * 8^(i+1)
//     rows in an immutable kd-tree. When the buffer fills, it is merged
//     with levels 0, 1, ... until the rows fit the capacity of the level
//     reached, which gets one new tree over all of them (the levels below
//     become empty). A row is rebuilt O(8) times per level, so an add costs
//     O(8 log_8(n) log n) amortised, and a search visits only
//     log_8(n / 256) + 1 trees (4 at a million rows), nearly all of the
//     rows sitting in the largest one;
//   * removal marks rows dead (tombstones), which the search skips; a level
//     that is more than half dead is rebuilt from its live rows.
//
// The tree itself was FLANN's KDTreeSingleIndex until bench/index_bench
// showed that the same split rule (FLANN's middle split, kept below) in a
// tree of our own builds 2.5x faster and holds 40% less memory per
// segment (no reordered copy of the rows, no per-point index
// indirection), with the same query work: rows are stored in tree order,
// so a leaf is a contiguous run of rows with their keys and tombstones.
// Tight per-node bounding boxes (checked at every node, or only before a
// leaf's rows) measured 1.2-1.7x slower at 1M rows than the incremental
// cell bound below: they prune little more and cost a box read per node.
// Each level owns its rows and is never modified while searchable except
// for its tombstones; levels are replaced whole, never edited in place.
//
// Exactness. A kd-tree search is exact for any distance that is a sum of
// non-negative per-dimension terms, which the part-weighted squared
// distance is (weight w_p on each of part p's dims; weight 0 just makes
// that dimension's bound 0). The query and its weights live in a
// PreparedQuery on the searching thread's stack, so concurrent searches
// with different weights are safe. Leaf distances come from the same
// WeightedDistance() as brute force, so candidate distances are bit-equal
// to the reference, and TopK orders them exactly (distance, then key). The
// only rounding added is in the incremental lower bound of a cell (a sum
// of ~depth doubles); the pruning test therefore inflates the k-th
// distance by a relative 1e-9 (plus an absolute 1e-300 for underflow), so
// no cell holding a point at or below the true k-th distance is ever
// pruned and ties at the k-th boundary are resolved by key exactly as the
// linear scan does. Excluded and dead rows are simply not offered.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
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

using feature_internal::TopK;
using feature_internal::WeightedDistance;

// Leaf size: a node with more rows than this is split. At 1M rows 40
// measured ~5% faster queries than 24 (8 and 16 were 15-40% slower) and
// 64 built 2x slower.
constexpr size_t kLeafMaxSize = 40;
// Slack on the k-th distance in the pruning test (see top).
constexpr double kBoundRelativeSlack = 1e-9;
constexpr double kBoundAbsoluteSlack = 1e-300;

// One immutable kd-tree and the rows it indexes, stored in tree order:
// every node covers a contiguous range of rows.
struct Level {
  struct Node {
    uint32_t begin, end;  // rows [begin, end)
    int32_t dim;          // split dimension; -1 for a leaf
    uint32_t right;       // index of the right child (left is this + 1)
    float lo, hi;         // max of the left rows, min of the right ones on dim
  };
  std::vector<float> feats;  // rows x kFeatureDims
  std::vector<SegmentKey> keys;
  std::vector<uint8_t> dead;
  size_t live = 0;
  std::vector<Node> nodes;  // nodes[0] is the root (when rows > 0)
  float box_lo[kFeatureDims], box_hi[kFeatureDims];  // bounding box

  size_t rows() const { return keys.size(); }
  const float* row(size_t r) const { return &feats[r * kFeatureDims]; }
};

// Builds nodes over order[begin, end) of `feats`, whose cell (the box cut
// out by the splits above) is [cell_lo, cell_hi]; returns the node's index.
// The split rule is FLANN's KDTreeSingleIndex middle split, which measured
// fastest here: among the dimensions where the cell is (nearly) widest, the
// one whose rows spread most; split at the cell's middle clamped to the
// rows' range, moving the boundary among rows equal to it towards the
// median.
uint32_t BuildNode(const std::vector<float>& feats, std::vector<uint32_t>* order,
                   uint32_t begin, uint32_t end, const float* cell_lo,
                   const float* cell_hi, std::vector<Level::Node>* nodes) {
  const uint32_t id = static_cast<uint32_t>(nodes->size());
  nodes->push_back(Level::Node{begin, end, -1, 0, 0.f, 0.f});
  if (end - begin <= kLeafMaxSize) return id;
  auto value = [&](uint32_t i, int d) {
    return feats[size_t{(*order)[i]} * kFeatureDims + d];
  };
  auto min_max = [&](int d, float* mn, float* mx) {
    *mn = std::numeric_limits<float>::infinity();
    *mx = -*mn;
    for (uint32_t i = begin; i < end; ++i) {
      *mn = std::min(*mn, value(i, d));
      *mx = std::max(*mx, value(i, d));
    }
  };
  float max_span = 0.f;
  for (int d = 0; d < kFeatureDims; ++d) max_span = std::max(max_span, cell_hi[d] - cell_lo[d]);
  int dim = -1;
  float spread = 0.f, dim_min = 0.f, dim_max = 0.f;
  for (int d = 0; d < kFeatureDims; ++d) {
    if (!(cell_hi[d] - cell_lo[d] > (1 - 1e-5f) * max_span)) continue;
    float mn, mx;
    min_max(d, &mn, &mx);
    if (dim < 0 || mx - mn > spread) {
      dim = d;
      spread = mx - mn;
      dim_min = mn;
      dim_max = mx;
    }
  }
  if (dim < 0 || !(spread > 0)) {
    // The widest cell dimensions hold equal rows: split on any that varies.
    dim = -1;
    for (int d = 0; d < kFeatureDims && dim < 0; ++d) {
      min_max(d, &dim_min, &dim_max);
      if (dim_max > dim_min) dim = d;
    }
    if (dim < 0) return id;  // all rows equal: stays a leaf
  }
  float cut = cell_lo[dim] + (cell_hi[dim] - cell_lo[dim]) / 2;
  cut = std::min(std::max(cut, dim_min), dim_max);
  auto first = order->begin() + begin, last = order->begin() + end;
  auto row_value = [&](uint32_t r) { return feats[size_t{r} * kFeatureDims + dim]; };
  auto lim1 = std::partition(first, last, [&](uint32_t r) { return row_value(r) < cut; });
  auto lim2 = std::partition(lim1, last, [&](uint32_t r) { return row_value(r) <= cut; });
  const uint32_t n1 = static_cast<uint32_t>(lim1 - first);
  const uint32_t n2 = static_cast<uint32_t>(lim2 - first);
  const uint32_t half = (end - begin) / 2;
  uint32_t split = n1 > half ? n1 : n2 < half ? n2 : half;
  if (split == 0 || split == end - begin) split = half;  // never an empty side
  const uint32_t mid = begin + split;
  float left_max = -std::numeric_limits<float>::infinity();
  for (uint32_t i = begin; i < mid; ++i) left_max = std::max(left_max, value(i, dim));
  float right_min = std::numeric_limits<float>::infinity();
  for (uint32_t i = mid; i < end; ++i) right_min = std::min(right_min, value(i, dim));
  float child_lo[kFeatureDims], child_hi[kFeatureDims];
  std::copy_n(cell_lo, kFeatureDims, child_lo);
  std::copy_n(cell_hi, kFeatureDims, child_hi);
  child_hi[dim] = cut;
  BuildNode(feats, order, begin, mid, child_lo, child_hi, nodes);  // id + 1
  child_hi[dim] = cell_hi[dim];
  child_lo[dim] = cut;
  const uint32_t right = BuildNode(feats, order, mid, end, child_lo, child_hi, nodes);
  Level::Node& node = (*nodes)[id];
  node.dim = dim;
  node.right = right;
  node.lo = left_max;
  node.hi = right_min;
  return id;
}

// Builds a level over `feats`/`keys` (all live), reordering the rows into
// tree order. Throws on allocation failure; nothing else is touched, so
// callers commit only on success.
std::unique_ptr<Level> BuildLevel(std::vector<float> feats,
                                  std::vector<SegmentKey> keys) {
  auto level = std::make_unique<Level>();
  const size_t n = keys.size();
  level->dead.assign(n, 0);
  level->live = n;
  for (int d = 0; d < kFeatureDims; ++d) {
    level->box_lo[d] = std::numeric_limits<float>::infinity();
    level->box_hi[d] = -std::numeric_limits<float>::infinity();
  }
  if (n == 0) return level;
  std::vector<uint32_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = static_cast<uint32_t>(i);
  level->nodes.reserve(4 * n / kLeafMaxSize + 1);
  for (size_t i = 0; i < n; ++i) {
    const float* src = &feats[i * kFeatureDims];
    for (int d = 0; d < kFeatureDims; ++d) {
      level->box_lo[d] = std::min(level->box_lo[d], src[d]);
      level->box_hi[d] = std::max(level->box_hi[d], src[d]);
    }
  }
  BuildNode(feats, &order, 0, static_cast<uint32_t>(n), level->box_lo,
            level->box_hi, &level->nodes);
  level->feats.resize(n * kFeatureDims);
  level->keys.resize(n);
  for (size_t i = 0; i < n; ++i) {
    std::copy_n(&feats[size_t{order[i]} * kFeatureDims], kFeatureDims,
                &level->feats[i * kFeatureDims]);
    level->keys[i] = keys[order[i]];
  }
  return level;
}

// A cheap float lower bound of WeightedDistance, to skip most leaf rows
// without the exact double sum. With weights scaled by 1 / max weight
// (rounded down), the float sum of weighted squared differences is within
// a relative 2e-6 of the exact distance / max weight, plus ~1e-37 absolute
// from underflow; so a row whose float sum, shrunk by kFilterRelative and
// kFilterAbsolute, still exceeds the k-th distance is farther than it.
// Only such rows are skipped; every other row gets the exact distance, so
// results stay bit-identical to brute force. A non-finite float sum (huge
// features) skips nothing.
constexpr double kFilterRelative = 1e-5;
constexpr double kFilterAbsolute = 1e-35;

class FloatFilter {
 public:
  explicit FloatFilter(const float* query, const double* dim_weight) {
    double wmax = 0.0;
    for (int d = 0; d < kFeatureDims; ++d) wmax = std::max(wmax, dim_weight[d]);
    enabled_ = wmax > 0;
    for (int d = 0; d < kPadded; ++d) {
      q_[d] = d < kFeatureDims ? query[d] : 0.f;
      w_[d] = 0.f;
      if (d < kFeatureDims && enabled_) {
        const double exact = dim_weight[d] / wmax;
        float f = static_cast<float>(exact);
        if (static_cast<double>(f) > exact) f = std::nextafter(f, 0.f);
        w_[d] = f;
      }
    }
    scale_ = wmax * (1.0 - kFilterRelative);
    slack_ = wmax * kFilterAbsolute;
  }

  // True if the row is certainly farther than `worst`.
  bool Farther(const float* row, double worst) const {
    if (!enabled_) return false;
    typedef float V4 __attribute__((vector_size(16)));
    V4 acc = {0.f, 0.f, 0.f, 0.f};
    constexpr int kVec = kFeatureDims / 4 * 4;
    for (int d = 0; d < kVec; d += 4) {
      V4 x, q, w;
      std::memcpy(&x, row + d, sizeof(x));
      std::memcpy(&q, q_ + d, sizeof(q));
      std::memcpy(&w, w_ + d, sizeof(w));
      const V4 diff = q - x;
      acc += w * (diff * diff);
    }
    float sum = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (int d = kVec; d < kFeatureDims; ++d) {
      const float diff = q_[d] - row[d];
      sum += w_[d] * (diff * diff);
    }
    if (!(sum < std::numeric_limits<float>::infinity())) return false;
    return static_cast<double>(sum) * scale_ - slack_ > worst;
  }

 private:
  static constexpr int kPadded = (kFeatureDims + 3) / 4 * 4;
  float q_[kPadded];
  float w_[kPadded];
  double scale_ = 0.0, slack_ = 0.0;
  bool enabled_ = false;
};

// One search over the levels: the prepared query, the result set and the
// row filter (dead rows, the excluded motion).
class LevelSearch {
 public:
  LevelSearch(const feature_internal::PreparedQuery& pq, const float* query,
              TopK* top, int64_t exclude_motion_id)
      : pq_(pq), filter_(query, pq.dim_weight), top_(top),
        exclude_(exclude_motion_id) {}

  void Run(const Level& level) {
    level_ = &level;
    // Distance from the query to the bounding box, per dimension.
    double dists[kFeatureDims];
    double mindist = 0.0;
    for (int d = 0; d < kFeatureDims; ++d) {
      dists[d] = 0.0;
      if (pq_.q[d] < level.box_lo[d]) dists[d] = Cut(d, level.box_lo[d]);
      if (pq_.q[d] > level.box_hi[d]) dists[d] = Cut(d, level.box_hi[d]);
      mindist += dists[d];
    }
    if (mindist <= Bound()) Visit(0, mindist, dists);
  }

 private:
  // The pruning bound: the k-th distance plus slack (inf until k found).
  double Bound() const {
    return top_->worst() * (1.0 + kBoundRelativeSlack) + kBoundAbsoluteSlack;
  }
  // Weighted squared distance from the query to the plane x[d] = v.
  double Cut(int d, float v) const {
    const double diff = pq_.q[d] - static_cast<double>(v);
    return pq_.dim_weight[d] * (diff * diff);
  }

  // Arya-Mount incremental distance: `mindist` is the weighted distance
  // from the query to the node's cell, dists[d] its term for dimension d.
  void Visit(uint32_t id, double mindist, double* dists) {
    const Level::Node& node = level_->nodes[id];
    if (node.dim < 0) {
      for (uint32_t r = node.begin; r < node.end; ++r) {
        if (level_->dead[r]) continue;
        const SegmentKey& key = level_->keys[r];
        if (key.motion_id == exclude_) continue;
        const float* row = level_->row(r);
        const double worst = top_->worst();
        if (filter_.Farther(row, worst)) continue;
        top_->Offer(WeightedDistance(pq_, row, worst), key, row);
      }
      return;
    }
    const int d = node.dim;
    const double val = pq_.q[d];
    uint32_t near_child, far_child;
    double cut;
    if ((val - node.lo) + (val - node.hi) < 0) {  // nearer the left side
      near_child = id + 1;
      far_child = node.right;
      cut = val > node.hi ? 0.0 : Cut(d, node.hi);
    } else {
      near_child = node.right;
      far_child = id + 1;
      cut = val < node.lo ? 0.0 : Cut(d, node.lo);
    }
    Visit(near_child, mindist, dists);
    const double saved = dists[d];
    // The far cell is at least `cut` away along d (and its other terms
    // are those of this node's cell).
    const double far_dist = mindist + std::max(cut, saved) - saved;
    if (far_dist <= Bound()) {
      dists[d] = std::max(cut, saved);
      Visit(far_child, far_dist, dists);
      dists[d] = saved;
    }
  }

  const feature_internal::PreparedQuery& pq_;
  const FloatFilter filter_;
  TopK* top_;
  int64_t exclude_;
  const Level* level_ = nullptr;
};

class KdTreeIndex : public levelled_internal::LevelledIndex<Level, BuildLevel> {
 public:
  Status Search(const std::vector<float>& query, const SearchParams& params,
                std::vector<SegmentHit>* hits) const override {
    MOTIONDB_RETURN_IF_ERROR(feature_internal::ValidateSearch(query, params));
    try {
      const float* q = query.data();
      const feature_internal::PreparedQuery pq(q, params.part_weights.data());
      TopK top(params.k);
      ScanBuffer(pq, params.exclude_motion_id, &top);
      LevelSearch search(pq, q, &top, params.exclude_motion_id);
      // Largest level first: it tightens the bound for the others.
      for (size_t i = levels().size(); i-- > 0;) {
        const Level* level = levels()[i].get();
        if (level == nullptr || level->live == 0) continue;
        search.Run(*level);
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

std::unique_ptr<FeatureIndex> NewKdTreeIndex() {
  return std::make_unique<KdTreeIndex>();
}

}  // namespace motiondb
