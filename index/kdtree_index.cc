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
// The tree is our own, with FLANN's middle split rule (BuildNode): rows
// are stored in tree order, so a leaf is a contiguous run of rows with
// their keys and tombstones, and there is no reordered copy of the rows or
// per-point index indirection. Leaves also hold their rows as one-byte
// codes (see Level), which bound the distance of 8 rows per vector
// operation; a row's floats are read only when its bound cannot drop it.
// Internal nodes carry no bounding boxes: the incremental cell bound
// (Search) prunes nearly as well without a box read per node. A leaf's
// box, read with its code ranges, drops about half the leaves that the
// cell bound lets through. Timings of these choices are in bench/README.md
// (index_bench).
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
// only rounding added is in the incremental lower bound of a cell and in
// the distance to a leaf's box (sums of ~depth and of kFeatureDims
// doubles, their squares rounded as in WeightedDistance); the pruning test
// therefore inflates the k-th distance by a relative 1e-9 (plus an
// absolute 1e-300 for underflow), so no cell or leaf holding a point at or
// below the true k-th distance is ever pruned and ties at the k-th boundary are resolved by key exactly as the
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

#include "core/base/simd.h"
#include "index/feature_distance.h"
#include "index/feature_index.h"
#include "index/kdtree_codes.h"
#include "index/levelled_index.h"

namespace motiondb {
namespace {

using feature_internal::TopK;
using feature_internal::WeightedDistance;
using kdtree_internal::kBlock;
using kdtree_internal::LeafFilter;
using kdtree_internal::V8;

// Leaf size: a node with more rows than this is split. The search is bound
// by cache misses per leaf visited, and the code filter makes a leaf's rows
// cheap, so large leaves win (index_bench, bench/README.md).
constexpr size_t kLeafMaxSize = 192;
// Slack on the k-th distance in the pruning test (see top).
constexpr double kBoundRelativeSlack = 1e-9;
constexpr double kBoundAbsoluteSlack = 1e-300;

// One immutable kd-tree and the rows it indexes, stored in tree order:
// every node covers a contiguous range of rows, so a leaf is a contiguous
// run of rows with their keys and tombstones.
//
// Each leaf also holds its rows quantised to one byte per dimension
// against the leaf's own range (code c stands for [lo + c step, lo + (c+1)
// step]), column by column, each column padded to a multiple of kBlock by
// repeating the last row. The search bounds kBlock rows per vector
// operation from the codes and reads a row's floats only when the bound
// cannot drop it: the leaf scan is bound by memory traffic, and codes are
// a quarter of the floats (bench/README: index_bench).
struct Level {
  struct Node {
    uint32_t begin, end;  // rows [begin, end)
    int32_t dim;          // split dimension; -1 for a leaf
    // Internal node: index of the right child (the left is this + 1).
    // Leaf: its index in `leaves`.
    uint32_t right;
    float lo, hi;         // max of the left rows, min of the right ones on dim
  };
  struct Leaf {
    size_t codes;  // offset of its first column in `codes`
    // Per dimension: the rows' range [lo, hi] (the leaf's bounding box)
    // and the step of one code; a leaf whose range does not fit a float
    // has quantised = false (no codes).
    float lo[kFeatureDims];
    float hi[kFeatureDims];
    float step[kFeatureDims];
    bool quantised;
  };
  std::vector<float> feats;  // rows x kFeatureDims
  std::vector<SegmentKey> keys;
  std::vector<uint8_t> dead;
  size_t live = 0;
  std::vector<Node> nodes;  // nodes[0] is the root (when rows > 0)
  std::vector<Leaf> leaves;
  std::vector<uint8_t> codes;
  float box_lo[kFeatureDims], box_hi[kFeatureDims];  // bounding box

  size_t rows() const { return keys.size(); }
  const float* row(size_t r) const { return &feats[r * kFeatureDims]; }
  // Padded rows per code column of a leaf node.
  static uint32_t Stride(const Node& leaf) {
    return (leaf.end - leaf.begin + kBlock - 1) / kBlock * kBlock;
  }
};

// Quantises the rows of leaf node `node` into level->leaves/codes.
void QuantiseLeaf(Level* level, Level::Node* node) {
  Level::Leaf leaf;
  leaf.codes = level->codes.size();
  leaf.quantised = true;
  const uint32_t n = node->end - node->begin;
  for (int d = 0; d < kFeatureDims; ++d) {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (uint32_t r = node->begin; r < node->end; ++r) {
      lo = std::min(lo, level->row(r)[d]);
      hi = std::max(hi, level->row(r)[d]);
    }
    const float range = hi - lo;
    if (!(range < std::numeric_limits<float>::infinity())) leaf.quantised = false;
    leaf.lo[d] = lo;
    leaf.hi[d] = hi;
    // 255 steps span the range; the top code holds hi.
    leaf.step[d] = range / 255.f;
  }
  node->right = static_cast<uint32_t>(level->leaves.size());
  level->leaves.push_back(leaf);
  if (!leaf.quantised) return;
  const uint32_t stride = Level::Stride(*node);
  level->codes.resize(leaf.codes + size_t{stride} * kFeatureDims);
  uint8_t* c = &level->codes[leaf.codes];
  for (int d = 0; d < kFeatureDims; ++d) {
    for (uint32_t i = 0; i < stride; ++i) {
      const uint32_t r = node->begin + std::min(i, n - 1);  // pad: last row
      const float x = level->row(r)[d];
      int code = 0;
      if (leaf.step[d] > 0) {
        code = static_cast<int>(std::floor((x - leaf.lo[d]) / leaf.step[d]));
        code = std::min(std::max(code, 0), 255);
      }
      c[static_cast<size_t>(d) * stride + i] = static_cast<uint8_t>(code);
    }
  }
}

// Builds nodes over order[begin, end) of `feats`, whose cell (the box cut
// out by the splits above) is [cell_lo, cell_hi]; returns the node's index.
// The split rule is FLANN's KDTreeSingleIndex middle split: among the
// dimensions where the cell is (nearly) widest, the one whose rows spread
// most; split at the cell's middle clamped to the rows' range, moving the
// boundary among rows equal to it towards the median.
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
  size_t leaves = 0;
  for (const Level::Node& node : level->nodes) leaves += node.dim < 0 ? 1 : 0;
  level->leaves.reserve(leaves);
  level->codes.reserve(n * kFeatureDims + leaves * kBlock * kFeatureDims);
  for (Level::Node& node : level->nodes) {
    if (node.dim < 0) QuantiseLeaf(level.get(), &node);
  }
  return level;
}

// One search over the levels: the prepared query, the result set and the
// row filter (dead rows, the excluded motion).
class LevelSearch {
 public:
  LevelSearch(const feature_internal::PreparedQuery& pq, TopK* top,
              int64_t exclude_motion_id)
      : pq_(pq), filter_(pq), top_(top), exclude_(exclude_motion_id),
        avx2_(UseAvx2()) {}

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
      ScanLeaf(node);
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

  // Weighted distance from the query to a leaf's box, its terms computed
  // as Cut() computes them: no row of the leaf is nearer, but for rounding
  // that the pruning bound's slack covers (see top).
  double BoxDistance(const Level::Leaf& leaf) const {
    double sum = 0.0;
    for (int a = 0; a < pq_.num_active; ++a) {
      for (int j = 0; j < kFeaturesPerPart; ++j) {
        const int d = pq_.active[a] * kFeaturesPerPart + j;
        if (pq_.q[d] < leaf.lo[d]) sum += Cut(d, leaf.lo[d]);
        if (pq_.q[d] > leaf.hi[d]) sum += Cut(d, leaf.hi[d]);
      }
    }
    return sum;
  }

  // Offers the leaf's rows that neither its box nor the code filter can
  // drop.
  void ScanLeaf(const Level::Node& node) {
    const Level::Leaf& leaf = level_->leaves[node.right];
    if (BoxDistance(leaf) > Bound()) return;
    if (!leaf.quantised) {
      for (uint32_t r = node.begin; r < node.end; ++r) OfferRow(r);
      return;
    }
#ifdef MOTIONDB_HAVE_AVX2
    if (avx2_) {
      ScanCodesAvx2(node, leaf);
      return;
    }
#endif
    ScanCodesPortable(node, leaf);
  }

  // The same code twice: the code filter is most of a search's time, and
  // with AVX2 a search takes ~0.4x the CPU time of the SSE2 copy
  // (bench/index_bench, query CPU p50 at 100k and 1M rows).
#ifdef MOTIONDB_HAVE_AVX2
  MOTIONDB_TARGET_AVX2 void ScanCodesAvx2(const Level::Node& node, const Level::Leaf& leaf) {
    ScanCodes<true>(node, leaf);
  }
#endif
  void ScanCodesPortable(const Level::Node& node, const Level::Leaf& leaf) {
    ScanCodes<false>(node, leaf);
  }

  template <bool kAvx2>
  MOTIONDB_ALWAYS_INLINE void ScanCodes(const Level::Node& node, const Level::Leaf& leaf) {
    filter_.PrepareLeaf(leaf.lo, leaf.step);
    const uint8_t* codes = &level_->codes[leaf.codes];
    const uint32_t stride = Level::Stride(node);
    const uint32_t n = node.end - node.begin;
    float threshold = filter_.Threshold(top_->worst());
    for (uint32_t b = 0; b < n; b += kBlock) {
      V8 sums;
      if (filter_.DropBlock<kAvx2>(codes + b, stride, threshold, &sums)) continue;
      const uint32_t lanes = std::min(kBlock, n - b);
      for (uint32_t i = 0; i < lanes; ++i) {
        // inf sums (overflow) are never trusted to drop a row.
        if (sums[i] > threshold && sums[i] < std::numeric_limits<float>::infinity())
          continue;
        OfferRow(node.begin + b + i);
        threshold = filter_.Threshold(top_->worst());
      }
    }
  }

  void OfferRow(uint32_t r) {
    if (level_->dead[r]) return;
    const SegmentKey& key = level_->keys[r];
    if (key.motion_id == exclude_) return;
    const float* row = level_->row(r);
    top_->Offer(WeightedDistance(pq_, row, top_->worst()), key, row);
  }

  const feature_internal::PreparedQuery& pq_;
  LeafFilter filter_;
  TopK* top_;
  int64_t exclude_;
  const Level* level_ = nullptr;
  const bool avx2_;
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
      LevelSearch search(pq, &top, params.exclude_motion_id);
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
