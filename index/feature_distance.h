// Internal to index/: the one definition of the part-weighted distance and
// of the result ordering, shared by every FeatureIndex implementation so
// that they agree bit for bit (brute force is the reference).
#ifndef MOTIONDB_INDEX_FEATURE_DISTANCE_H_
#define MOTIONDB_INDEX_FEATURE_DISTANCE_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/features/features.h"
#include "core/base/status.h"
#include "index/feature_index.h"

namespace motiondb {
namespace feature_internal {

// Weights above this are rejected: with any finite float features the
// weighted sum then stays finite (18 * (2 * FLT_MAX)^2 * 1e100 < DBL_MAX),
// so no distance or kd-tree bound ever becomes inf or NaN.
constexpr double kMaxPartWeight = 1e100;

using PartWeights = std::array<double, kNumBodyParts>;

// Unweighted squared Euclidean distance of every part, in double.
void PartDistances(const float* a, const float* b, double* part_distances);

// One search's query, prepared once: the vector widened to double, the
// weight of every dimension, and the parts whose weight is not zero. A
// zero-weight part adds exactly +0.0 to a distance (features are finite),
// so skipping it changes no result bit.
struct PreparedQuery {
  PreparedQuery(const float* query, const double* part_weights);
  double q[kFeatureDims];
  double dim_weight[kFeatureDims];  // part_weights[FeaturePart(d)]
  double w[kNumBodyParts];
  // Parts with w > 0, by descending weight (ties: ascending part).
  int active[kNumBodyParts];
  int num_active = 0;
};

// sum_p w[p] * d_p over the parts with w[p] > 0, accumulated in the order
// of pq.active, each d_p summed over its dimensions in order, in double.
// Every index computes distances with this function, so the results are
// bit-identical, also where it is inlined into the AVX2 copy of a kernel
// (core/base/simd.h: that copy is compiled without FMA, so no multiply-add
// is fused; feature_index_test.cc checks both copies against brute force).
// Stops early and returns a partial sum > `limit` once the sum exceeds it
// (partial sums are non-decreasing, so the true distance is > limit too).
inline double WeightedDistance(
    const PreparedQuery& pq, const float* row,
    double limit = std::numeric_limits<double>::infinity()) {
  double total = 0.0;
  for (int a = 0; a < pq.num_active; ++a) {
    const int base = pq.active[a] * kFeaturesPerPart;
    double sum = 0.0;
    for (int j = 0; j < kFeaturesPerPart; ++j) {
      const double diff = pq.q[base + j] - static_cast<double>(row[base + j]);
      sum += diff * diff;
    }
    total += pq.w[pq.active[a]] * sum;
    if (total > limit) return total;
  }
  return total;
}

// Total order of results: ascending distance, then motion id, then segment.
inline bool HitLess(double da, const SegmentKey& a, double db,
                    const SegmentKey& b) {
  if (da != db) return da < db;
  if (a.motion_id != b.motion_id) return a.motion_id < b.motion_id;
  return a.segment < b.segment;
}

// InvalidArgument naming the bad value, per FeatureIndex::Add:
// "features have 17 values, expected 18", "feature 3 is NaN".
Status ValidateFeatures(const std::vector<float>& features);
// InvalidArgument "<what> 3 is infinite" for the first non-finite value.
Status ValidateFinite(const std::vector<float>& values, const char* what);
// InvalidArgument for a bad query vector, k < 1 or a bad weight.
Status ValidateSearch(const std::vector<float>& query,
                      const SearchParams& params);

// The k smallest (distance, key) pairs offered so far, in HitLess order.
class TopK {
 public:
  explicit TopK(int k) : k_(static_cast<size_t>(k)) {
    heap_.reserve(k_ < 1024 ? k_ : 1024);
  }
  bool full() const { return heap_.size() >= k_; }
  // Distance of the current k-th entry; +inf until k entries are held.
  double worst() const {
    return full() ? heap_.front().distance
                  : std::numeric_limits<double>::infinity();
  }
  // Keeps the entry if it is among the k smallest in HitLess order.
  // `row` (kFeatureDims floats) is kept by pointer: it must stay valid
  // until Take (every index offers rows it holds for the whole search).
  void Offer(double distance, const SegmentKey& key, const float* row);
  // Moves the entries out in ascending HitLess order, with part distances
  // computed against `query`.
  std::vector<SegmentHit> Take(const float* query);

 private:
  struct Entry {
    double distance;
    SegmentKey key;
    const float* row;
  };
  struct HeapLess {  // max-heap on HitLess: the worst entry on top
    bool operator()(const Entry& a, const Entry& b) const {
      return HitLess(a.distance, a.key, b.distance, b.key);
    }
  };
  size_t k_;
  std::vector<Entry> heap_;
};

}  // namespace feature_internal
}  // namespace motiondb

#endif  // MOTIONDB_INDEX_FEATURE_DISTANCE_H_
