// The shared distance/validation code and the brute-force FeatureIndex.
#include "index/feature_index.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <unordered_map>
#include <utility>

#include "index/feature_distance.h"

namespace motiondb {
namespace feature_internal {

void PartDistances(const float* a, const float* b, double* part_distances) {
  for (int p = 0; p < kNumBodyParts; ++p) {
    double sum = 0.0;
    for (int j = 0; j < kFeaturesPerPart; ++j) {
      const int d = p * kFeaturesPerPart + j;
      const double diff = static_cast<double>(a[d]) - static_cast<double>(b[d]);
      sum += diff * diff;
    }
    part_distances[p] = sum;
  }
}

PreparedQuery::PreparedQuery(const float* query, const double* part_weights) {
  for (int d = 0; d < kFeatureDims; ++d) {
    q[d] = static_cast<double>(query[d]);
    dim_weight[d] = part_weights[FeaturePart(d)];
  }
  for (int p = 0; p < kNumBodyParts; ++p) {
    w[p] = part_weights[p];
    active[p] = 0;
    if (w[p] > 0) active[num_active++] = p;
  }
  // Heaviest part first: the partial sum passes a search's limit sooner.
  std::stable_sort(active, active + num_active,
                   [&](int a, int b) { return w[a] > w[b]; });
}

namespace {

std::string FormatDouble(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

Status ValidateFeatures(const std::vector<float>& features) {
  if (features.size() != static_cast<size_t>(kFeatureDims)) {
    return Status::InvalidArgument("features have " +
                                   std::to_string(features.size()) +
                                   " values, expected " +
                                   std::to_string(kFeatureDims));
  }
  return ValidateFinite(features, "feature");
}

Status ValidateFinite(const std::vector<float>& values, const char* what) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return Status::InvalidArgument(
          std::string(what) + " " + std::to_string(i) + " is " +
          (std::isnan(values[i]) ? "NaN" : "infinite"));
    }
  }
  return Status::OK();
}

Status ValidateSearch(const std::vector<float>& query,
                      const SearchParams& params) {
  if (query.size() != static_cast<size_t>(kFeatureDims)) {
    return Status::InvalidArgument("query has " + std::to_string(query.size()) +
                                   " values, expected " +
                                   std::to_string(kFeatureDims));
  }
  MOTIONDB_RETURN_IF_ERROR(ValidateFinite(query, "query feature"));
  if (params.k < 1) {
    return Status::InvalidArgument("k is " + std::to_string(params.k) +
                                   ", must be at least 1");
  }
  for (int p = 0; p < kNumBodyParts; ++p) {
    const double w = params.part_weights[p];
    const std::string part = BodyPartName(p);
    if (std::isnan(w)) {
      return Status::InvalidArgument("weight for " + part + " is NaN");
    }
    if (w < 0) {
      return Status::InvalidArgument("weight for " + part + " is negative (" +
                                     FormatDouble(w) + ")");
    }
    if (!std::isfinite(w)) {
      return Status::InvalidArgument("weight for " + part + " is infinite");
    }
    if (w > kMaxPartWeight) {
      return Status::InvalidArgument("weight for " + part + " is " +
                                     FormatDouble(w) + ", above the maximum " +
                                     FormatDouble(kMaxPartWeight));
    }
  }
  return Status::OK();
}

void TopK::Offer(double distance, const SegmentKey& key, const float* row) {
  if (heap_.size() < k_) {
    heap_.push_back(Entry{distance, key, row});
    std::push_heap(heap_.begin(), heap_.end(), HeapLess());
    return;
  }
  if (!HitLess(distance, key, heap_.front().distance, heap_.front().key)) return;
  // Replace the worst entry and sift it down: one pass, not a pop and a push.
  const Entry entry{distance, key, row};
  const HeapLess less;
  const size_t n = heap_.size();
  size_t i = 0;
  while (true) {
    size_t child = 2 * i + 1;
    if (child >= n) break;
    if (child + 1 < n && less(heap_[child], heap_[child + 1])) ++child;
    if (!less(entry, heap_[child])) break;
    heap_[i] = heap_[child];
    i = child;
  }
  heap_[i] = entry;
}

std::vector<SegmentHit> TopK::Take(const float* query) {
  std::sort_heap(heap_.begin(), heap_.end(), HeapLess());
  std::vector<SegmentHit> hits(heap_.size());
  for (size_t i = 0; i < heap_.size(); ++i) {
    hits[i].key = heap_[i].key;
    hits[i].distance = heap_[i].distance;
    PartDistances(query, heap_[i].row, hits[i].part_distances.data());
  }
  heap_.clear();
  return hits;
}

}  // namespace feature_internal

namespace {

using feature_internal::TopK;

// Rows in insertion order; removal compacts. O(n) per query and removal.
class BruteForceIndex : public FeatureIndex {
 public:
  Status Add(const SegmentKey& key, const std::vector<float>& features) override {
    MOTIONDB_RETURN_IF_ERROR(
        feature_internal::ValidateFeatures(features));
    std::vector<int>& segs = segments_[key.motion_id];
    if (std::find(segs.begin(), segs.end(), key.segment) != segs.end()) {
      return Status::AlreadyExists("segment " + std::to_string(key.segment) +
                                   " of motion id " +
                                   std::to_string(key.motion_id) +
                                   " is already indexed");
    }
    segs.push_back(key.segment);
    keys_.push_back(key);
    feats_.insert(feats_.end(), features.begin(), features.end());
    return Status::OK();
  }

  Status RemoveMotion(int64_t motion_id) override {
    if (segments_.erase(motion_id) == 0) return Status::OK();
    size_t out = 0;
    for (size_t i = 0; i < keys_.size(); ++i) {
      if (keys_[i].motion_id == motion_id) continue;
      if (out != i) {
        keys_[out] = keys_[i];
        std::copy_n(&feats_[i * kFeatureDims], kFeatureDims,
                    &feats_[out * kFeatureDims]);
      }
      ++out;
    }
    keys_.resize(out);
    feats_.resize(out * kFeatureDims);
    return Status::OK();
  }

  Status Search(const std::vector<float>& query, const SearchParams& params,
                std::vector<SegmentHit>* hits) const override {
    MOTIONDB_RETURN_IF_ERROR(feature_internal::ValidateSearch(query, params));
    const feature_internal::PreparedQuery pq(query.data(),
                                             params.part_weights.data());
    TopK top(params.k);
    for (size_t i = 0; i < keys_.size(); ++i) {
      if (keys_[i].motion_id == params.exclude_motion_id) continue;
      const double d = feature_internal::WeightedDistance(
          pq, &feats_[i * kFeatureDims], top.worst());
      top.Offer(d, keys_[i], &feats_[i * kFeatureDims]);
    }
    *hits = top.Take(query.data());
    return Status::OK();
  }

  int64_t size() const override { return static_cast<int64_t>(keys_.size()); }

 private:
  std::vector<SegmentKey> keys_;
  std::vector<float> feats_;  // keys_.size() x kFeatureDims
  std::unordered_map<int64_t, std::vector<int>> segments_;
};

}  // namespace

std::unique_ptr<FeatureIndex> NewBruteForceIndex() {
  return std::make_unique<BruteForceIndex>();
}

}  // namespace motiondb
