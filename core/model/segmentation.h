// Automatic segmentation of a motion (FitOptions::auto_segments): cuts
// where the content changes (core/model/change_points.h), then a model pass that
// splits every segment whose network (options' size, or the AICc choice)
// misses FitOptions::max_segment_mpjpe_mm, at its strongest change below
// the cut threshold, until each fits or is too short to split.
#ifndef MOTIONDB_CORE_MODEL_SEGMENTATION_H_
#define MOTIONDB_CORE_MODEL_SEGMENTATION_H_

#include <vector>

#include "core/model/fit.h"
#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

// Shortest segment the model pass creates, in seconds.
constexpr double kMinSplitSeconds = 1.0;

// Fits `motion` segmented automatically; `segments` in frame order, each
// fitted across the blend zones of half-width *blend_frames.
Status SegmentMotion(const Motion& motion, const FitOptions& options, int* blend_frames,
                     std::vector<SegmentModel>* segments);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_SEGMENTATION_H_
