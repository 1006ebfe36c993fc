#include "core/model/segmentation.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/model/change_points.h"
#include "core/model/fit_segment.h"
#include "core/model/model_selection.h"

namespace motiondb {

namespace {

class Segmenter {
 public:
  Segmenter(const Motion& motion, const FitOptions& options, const ChangePoints& changes,
            int min_frames, int blend)
      : motion_(motion), options_(options), changes_(changes), min_frames_(min_frames),
        blend_(blend),
        shoulder_frames_(static_cast<int>(std::lround(0.5 * options.change_points.window_s *
                                                      motion.fps))) {}

  // Fits [start, end) and appends it to `out`, or splits it first when its
  // network misses the error bound and both halves stay long enough.
  Status FitOrSplit(int start, int end, std::vector<SegmentModel>* out) const {
    SegmentRange range;
    range.start = start;
    range.end = end;
    range.fit_start = std::max(0, start - blend_);
    range.fit_end = std::min(motion_.frames(), end + blend_);
    SegmentModel seg;
    MOTIONDB_RETURN_IF_ERROR(FitSegmentModel(motion_, options_, range, &seg, nullptr));
    if (seg.mpjpe_mm <= options_.max_segment_mpjpe_mm || end - start < 2 * min_frames_) {
      out->push_back(std::move(seg));
      return Status::OK();
    }
    const int cut = SplitPoint(start, end);
    MOTIONDB_RETURN_IF_ERROR(FitOrSplit(start, cut, out));
    return FitOrSplit(cut, end, out);
  }

 private:
  // The strongest local maximum of the change-point novelty inside the
  // segment, half a novelty window away from its ends (nearer, the novelty
  // still sees the cut there); the middle where the novelty has none.
  int SplitPoint(int start, int end) const {
    const int margin = std::max(min_frames_, shoulder_frames_);
    const int lo = start + margin, hi = end - margin;
    const std::vector<double>& v = changes_.novelty;
    const int step = changes_.step;
    int best = (start + end) / 2;
    double best_novelty = 0.0;
    for (int s = 1; s + 1 < static_cast<int>(v.size()); ++s) {
      const int frame = s * step;
      if (frame < lo || frame > hi) continue;
      if (v[s] > v[s - 1] && v[s] >= v[s + 1] && v[s] > best_novelty) {
        best_novelty = v[s];
        best = frame;
      }
    }
    return best;
  }

  const Motion& motion_;
  const FitOptions& options_;
  const ChangePoints& changes_;
  int min_frames_;
  int blend_;
  int shoulder_frames_;
};

}  // namespace

Status SegmentMotion(const Motion& motion, const FitOptions& options, int* blend_frames,
                     std::vector<SegmentModel>* segments) {
  ChangePoints changes;
  MOTIONDB_RETURN_IF_ERROR(FindChangePoints(motion, options.change_points, &changes));
  const int frames = motion.frames();
  const int min_frames = std::max(
      kMinSegmentFrames, static_cast<int>(std::lround(kMinSplitSeconds * motion.fps)));
  const int blend = std::max(
      1, std::min(static_cast<int>(std::lround(kBlendSeconds * motion.fps)), min_frames / 4));
  // Content cuts closer than min_frames to a neighbour or an end are dropped.
  std::vector<int> bounds = {0};
  for (int c : changes.cuts)
    if (c - bounds.back() >= min_frames && frames - c >= min_frames) bounds.push_back(c);
  bounds.push_back(frames);
  const Segmenter segmenter(motion, options, changes, min_frames, blend);
  segments->clear();
  for (size_t i = 0; i + 1 < bounds.size(); ++i)
    MOTIONDB_RETURN_IF_ERROR(segmenter.FitOrSplit(bounds[i], bounds[i + 1], segments));
  *blend_frames = segments->size() > 1 ? blend : 0;
  return Status::OK();
}

}  // namespace motiondb
