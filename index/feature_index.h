// FeatureIndex: exact k-NN over segment feature vectors under per-query
// body-part weights (FAISS-style: one interface, brute force as reference).
// Distance = sum over parts p of weight_p * d_p, where d_p is the squared
// Euclidean distance between the two vectors' dimensions of part p.
#ifndef MOTIONDB_INDEX_FEATURE_INDEX_H_
#define MOTIONDB_INDEX_FEATURE_INDEX_H_

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/features/features.h"
#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

struct SegmentKey {
  int64_t motion_id = 0;
  int segment = 0;
  bool operator==(const SegmentKey& o) const {
    return motion_id == o.motion_id && segment == o.segment;
  }
};

struct SearchParams {
  int k = 10;
  std::array<double, kNumBodyParts> part_weights{{1, 1, 1, 1, 1, 1}};
  // Segments of this motion are never returned (the query's own motion).
  int64_t exclude_motion_id = -1;
};

struct SegmentHit {
  SegmentKey key;
  double distance = 0.0;
  std::array<double, kNumBodyParts> part_distances{};
};

class FeatureIndex {
 public:
  virtual ~FeatureIndex() = default;
  // Adds one vector of kFeatureDims floats. InvalidArgument if the size is
  // wrong or a value is not finite; AlreadyExists if the key is present.
  virtual Status Add(const SegmentKey& key, const std::vector<float>& features) = 0;
  // Removes every segment of the motion; removing an absent motion is OK.
  virtual Status RemoveMotion(int64_t motion_id) = 0;
  // The k nearest stored segments, ascending distance, ties broken by key.
  // InvalidArgument for a bad query size, NaN, negative or non-finite weight,
  // a weight above 1e100, k < 1.
  virtual Status Search(const std::vector<float>& query,
                        const SearchParams& params,
                        std::vector<SegmentHit>* hits) const = 0;
  virtual int64_t size() const = 0;

  // Tree maintenance (merging the write buffer into a tree, rebuilding a
  // tree that is mostly tombstones) in two phases, so that a caller that
  // serialises writers builds trees while searches go on and excludes
  // them only for the swap. Off by default: Add and RemoveMotion then
  // maintain inline. After SetDeferredMaintenance(true) they never build a
  // tree, and the writer runs, with no Add/RemoveMotion in between,
  //   while (auto plan = PlanMaintenance()) {
  //     { exclusive lock; CommitMaintenance(plan.get()); }
  //     plan.reset();  // frees the replaced trees, outside the lock
  //   }
  // PlanMaintenance is const (safe alongside Search) and returns null when
  // nothing is due; CommitMaintenance is cheap (a pointer write per row of
  // the new tree), needs exclusive access, leaves the trees it replaced in
  // the plan, and ignores a plan made before a later Add/RemoveMotion.
  class Maintenance {
   public:
    virtual ~Maintenance() = default;
  };
  virtual void SetDeferredMaintenance(bool /*deferred*/) {}
  virtual std::unique_ptr<Maintenance> PlanMaintenance() const {
    return nullptr;
  }
  virtual void CommitMaintenance(Maintenance* /*plan*/) {}
};

// Linear scan; the reference every other index is tested against.
std::unique_ptr<FeatureIndex> NewBruteForceIndex();
// Log-structured kd-trees searched under the part-weighted distance; exact:
// hits, order and distances equal NewBruteForceIndex's bit for bit. Adds
// and removes are incremental (see index/kdtree_index.cc); weights above
// 1e100 are rejected so that no distance can overflow.
// Not thread-safe by itself: MotionStore serialises writers against readers.
// Concurrent Search calls (with any weights) are safe, for both indexes.
std::unique_ptr<FeatureIndex> NewKdTreeIndex();
// The same log-structured levels with FLANN KDTreeSingleIndex trees and a
// part-weighted FLANN distance functor (is_kdtree_distance, accum_dist);
// exact at eps = 0, bit-equal to NewBruteForceIndex. Measured against
// NewKdTreeIndex in bench/index_bench (about 2x the query time at 1M,
// slower build, more memory); selectable with MotionStore's index option.
std::unique_ptr<FeatureIndex> NewFlannIndex();

}  // namespace motiondb

#endif  // MOTIONDB_INDEX_FEATURE_INDEX_H_
