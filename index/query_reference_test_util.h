// The last step of a brute-force reference for MotionStore queries, as the
// store defines it: window hits in (distance, motion, span, plain before
// mirrored) order, merged greedily (a window overlapping a kept one of its
// motion is left out), then the page [offset, offset + k).
#ifndef MOTIONDB_INDEX_QUERY_REFERENCE_TEST_UTIL_H_
#define MOTIONDB_INDEX_QUERY_REFERENCE_TEST_UTIL_H_

#include <algorithm>
#include <vector>

#include "index/motion_store.h"

namespace motiondb {
namespace testing_util {

inline std::vector<QueryHit> MergeAndPage(std::vector<QueryHit> all, const QueryOptions& o) {
  std::sort(all.begin(), all.end(), [](const QueryHit& a, const QueryHit& b) {
    if (a.distance != b.distance) return a.distance < b.distance;
    if (a.motion != b.motion) return a.motion < b.motion;
    if (a.start != b.start) return a.start < b.start;
    if (a.end != b.end) return a.end < b.end;
    return !a.mirrored && b.mirrored;
  });
  std::vector<QueryHit> kept;
  for (const QueryHit& h : all) {
    bool overlaps = false;
    for (const QueryHit& k : kept)
      overlaps = overlaps || (k.motion == h.motion && h.start < k.end && k.start < h.end);
    if (!overlaps) kept.push_back(h);
  }
  std::vector<QueryHit> page;
  for (size_t i = o.offset; i < kept.size() && i < static_cast<size_t>(o.offset + o.k); ++i)
    page.push_back(kept[i]);
  return page;
}

}  // namespace testing_util
}  // namespace motiondb

#endif  // MOTIONDB_INDEX_QUERY_REFERENCE_TEST_UTIL_H_
