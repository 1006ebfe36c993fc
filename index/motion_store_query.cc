// MotionStore's queries: windows nearest the query under the part weights,
// overlapping windows of one motion merged into the nearest of them.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/features/features.h"
#include "core/features/window_features.h"
#include "index/motion_store.h"

namespace motiondb {

namespace {

bool Overlap(const FrameSpan& a, const FrameSpan& b) {
  return a.start < b.end && b.start < a.end;
}

// The segment (by its start frames) covering most of `span`.
int CoveringIndex(const std::vector<int>& starts, int frames, const FrameSpan& span) {
  int best = 0, best_overlap = -1;
  for (size_t i = 0; i < starts.size(); ++i) {
    const int end = i + 1 < starts.size() ? starts[i + 1] : frames;
    const int overlap = std::min(span.end, end) - std::max(span.start, starts[i]);
    if (overlap > best_overlap) {
      best_overlap = overlap;
      best = static_cast<int>(i);
    }
  }
  return best;
}

Status CheckQueryOptions(const QueryOptions& options) {
  if (options.k < 1) return Status::InvalidArgument("k must be at least 1");
  if (options.offset < 0) return Status::InvalidArgument("offset must not be negative");
  for (int p = 0; p < kNumBodyParts; ++p) {
    const double w = options.part_weights[p];
    if (!std::isfinite(w) || w < 0)
      return Status::InvalidArgument(std::string("weight for ") + BodyPartName(p) +
                                     " must be a finite number >= 0");
  }
  return Status::OK();
}

Status CheckDuration(double seconds, int frames, double fps, const std::string& what) {
  if (seconds + 1e-9 >= kMinQuerySeconds) return Status::OK();
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.2f s (%d frames at %g fps)", seconds, frames, fps);
  return Status::InvalidArgument(what + " is " + buf + ", shorter than the minimum query length of " +
                                 std::to_string(static_cast<int>(kMinQuerySeconds)) + " s");
}

}  // namespace

struct MotionStore::Candidate {
  int64_t motion_id = 0;
  const std::string* name = nullptr;  // the motion's, for ties
  FrameSpan span;
  SegmentHit hit;
  bool mirrored = false;
};

struct MotionStore::ListBound {
  // Smallest last distance of the lists cut short at `request`.
  double distance = std::numeric_limits<double>::infinity();
  bool cut_short = false;
};

namespace {

// Ascending distance, then motion name, span and the plain variant first.
bool CandidateLess(const MotionStore::Candidate& a, const MotionStore::Candidate& b) {
  if (a.hit.distance != b.hit.distance) return a.hit.distance < b.hit.distance;
  if (*a.name != *b.name) return *a.name < *b.name;
  if (a.span.start != b.span.start) return a.span.start < b.span.start;
  if (a.span.end != b.span.end) return a.span.end < b.span.end;
  return !a.mirrored && b.mirrored;
}

// The first `wanted` candidates of the sorted `found` that overlap no
// earlier accepted window of their motion.
void MergeOverlapping(const std::vector<MotionStore::Candidate>& found, int64_t wanted,
                      std::vector<MotionStore::Candidate>* accepted) {
  accepted->clear();
  for (const MotionStore::Candidate& c : found) {
    if (static_cast<int64_t>(accepted->size()) == wanted) break;
    bool overlaps = false;
    for (const MotionStore::Candidate& a : *accepted)
      overlaps = overlaps || (a.motion_id == c.motion_id && Overlap(a.span, c.span));
    if (!overlaps) accepted->push_back(c);
  }
}

}  // namespace

Status MotionStore::FetchCandidates(const IndexSet& indexes, const std::vector<float>& query,
                                    bool mirrored, const std::vector<int>& scales,
                                    int64_t request, int64_t exclude_id,
                                    const QueryOptions& options, std::vector<Candidate>* found,
                                    ListBound* bound) const {
  SearchParams params;
  params.part_weights = options.part_weights;
  params.exclude_motion_id = exclude_id;
  for (int s : scales) {
    const FeatureIndex& index = *indexes[s];
    if (index.size() == 0) continue;
    params.k = static_cast<int>(std::min<int64_t>(request, index.size()));
    std::vector<SegmentHit> list;
    MOTIONDB_RETURN_IF_ERROR(index.Search(query, params, &list));
    if (static_cast<int64_t>(list.size()) == params.k && params.k < index.size()) {
      bound->cut_short = true;
      bound->distance = std::min(bound->distance, list.back().distance);
    }
    for (const SegmentHit& h : list) {
      auto it = motions_.find(h.key.motion_id);
      if (it == motions_.end()) continue;
      const IndexedMotion& m = it->second;
      if (!options.label_filter.empty() && m.label != options.label_filter) continue;
      found->push_back({h.key.motion_id, &m.name,
                        WindowSpanAt(m.frames, m.fps, s, h.key.segment), h, mirrored});
    }
  }
  return Status::OK();
}

QueryHit MotionStore::HitFor(const Candidate& c) const {
  const IndexedMotion* m = &motions_.at(c.motion_id);
  QueryHit q;
  q.motion = m->name;
  q.label = m->label;
  q.segment = CoveringIndex(m->segment_starts, m->frames, c.span);
  q.distance = c.hit.distance;
  q.part_distances = c.hit.part_distances;
  q.start = c.span.start;
  q.end = c.span.end;
  q.start_s = c.span.start / m->fps;
  q.end_s = c.span.end / m->fps;
  q.mirrored = c.mirrored;
  return q;
}

// Exactness: every searched list is exact for its first `request` entries.
// Merging is greedy in distance order, so the first k + offset merged hits
// are final once the last of them is no farther than the last entry of
// every list that was cut short: anything not fetched is at least that far.
// Until then the lists are widened (x4), as a label filter also needs.
// With `mirror` each window is in two lists, plain and mirrored; its score
// is the smaller distance, and sorting puts that copy first, so the later
// one overlaps it and is dropped. A window whose smaller distance is below
// the bound is in the list of that variant; one above it may be fetched
// only with its larger distance, which is above the bound too. So the
// merged hits are final once the last is strictly below the bound (a tie
// at the bound could hide the plain copy of a mirrored hit).
Status MotionStore::SearchWindows(const std::vector<float>& query, const std::vector<int>& scales,
                                  int64_t exclude_id, const QueryOptions& options,
                                  std::vector<QueryHit>* hits) {
  MOTIONDB_RETURN_IF_ERROR(CheckQueryOptions(options));
  const int64_t wanted = static_cast<int64_t>(options.k) + options.offset;
  struct Variant {
    std::vector<float> query;
    bool mirrored;
  };
  std::vector<Variant> variants;
  variants.push_back({options.tempo_invariant ? TempoFreeFeatures(query) : query, false});
  if (options.mirror) {
    const std::vector<float> mirrored = MirrorFeatures(query);
    variants.push_back(
        {options.tempo_invariant ? TempoFreeFeatures(mirrored) : mirrored, true});
  }
  std::shared_lock<std::shared_mutex> lock(index_mu_);
  const IndexSet& indexes = options.tempo_invariant ? tempo_index_ : index_;
  int64_t largest = 1;
  for (int s : scales) largest = std::max<int64_t>(largest, indexes[s]->size());
  int64_t request = std::min<int64_t>(std::max<int64_t>(wanted, 16), largest);
  std::vector<Candidate> accepted;
  while (true) {
    std::vector<Candidate> found;
    ListBound bound;
    for (const Variant& v : variants)
      MOTIONDB_RETURN_IF_ERROR(FetchCandidates(indexes, v.query, v.mirrored, scales, request,
                                               exclude_id, options, &found, &bound));
    std::sort(found.begin(), found.end(), CandidateLess);
    MergeOverlapping(found, wanted, &accepted);
    const bool complete =
        static_cast<int64_t>(accepted.size()) == wanted &&
        (options.mirror ? accepted.back().hit.distance < bound.distance
                        : accepted.back().hit.distance <= bound.distance);
    if (complete || !bound.cut_short) break;
    request = std::min<int64_t>(largest, request * 4);
  }
  hits->clear();
  for (size_t i = static_cast<size_t>(options.offset); i < accepted.size(); ++i)
    hits->push_back(HitFor(accepted[i]));
  return Status::OK();
}

Status MotionStore::QueryByMotion(const std::string& name, int segment,
                                  const QueryOptions& options, std::vector<QueryHit>* hits) {
  std::vector<float> query;
  double seconds = 0.0;
  int64_t id = 0;
  {
    std::shared_lock<std::shared_mutex> lock(index_mu_);
    auto by_name = ids_by_name_.find(name);
    if (by_name == ids_by_name_.end()) return Status::NotFound("motion '" + name + "' not found");
    id = by_name->second;
    const IndexedMotion& m = motions_.at(id);
    const int segments = static_cast<int>(m.segment_starts.size());
    int frames = m.frames;
    if (segment < 0) {
      query = m.whole_features;
    } else {
      if (segment >= segments)
        return Status::InvalidArgument("segment " + std::to_string(segment) +
                                       " out of range: motion '" + name + "' has " +
                                       std::to_string(segments) + " segments");
      const auto begin = m.segment_features.begin() + static_cast<ptrdiff_t>(segment) * kFeatureDims;
      query.assign(begin, begin + kFeatureDims);
      frames = (segment + 1 < segments ? m.segment_starts[segment + 1] : m.frames) -
               m.segment_starts[segment];
    }
    seconds = frames / m.fps;
    const std::string what = segment < 0 ? "motion '" + name + "'"
                                         : "motion '" + name + "' segment " + std::to_string(segment);
    MOTIONDB_RETURN_IF_ERROR(CheckDuration(seconds, frames, m.fps, what));
  }
  return SearchWindows(query, QueryScales(seconds), id, options, hits);
}

Status MotionStore::QueryByFeatures(const std::vector<float>& features,
                                    const QueryOptions& options, std::vector<QueryHit>* hits) {
  if (static_cast<int>(features.size()) != kFeatureDims)
    return Status::InvalidArgument("feature vector has " + std::to_string(features.size()) +
                                   " values, expected " + std::to_string(kFeatureDims));
  std::vector<int> every(kWindowScales);
  for (int s = 0; s < kWindowScales; ++s) every[s] = s;
  return SearchWindows(features, every, -1, options, hits);
}

Status MotionStore::QueryByClip(const Motion& clip, const QueryOptions& options,
                                std::vector<QueryHit>* hits) {
  MOTIONDB_RETURN_IF_ERROR(CheckFinitePositions(clip));
  if (!(clip.fps > 0)) return Status::InvalidArgument(clip.name + ": fps must be positive");
  MOTIONDB_RETURN_IF_ERROR(
      CheckDuration(clip.duration_s(), clip.frames(), clip.fps, "clip '" + clip.name + "'"));
  SegmentModel whole;
  whole.end = clip.frames();
  std::vector<float> query;
  MOTIONDB_RETURN_IF_ERROR(ComputeSegmentFeatures(clip, whole, &query));
  return SearchWindows(query, QueryScales(clip.duration_s()), -1, options, hits);
}

}  // namespace motiondb
