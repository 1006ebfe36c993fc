// Model size and segmentation chosen by the model itself: the corrected
// Akaike information criterion (AICc, as in the paper's Fig. 13) weighs a
// fit's residual against its parameter count.
#ifndef MOTIONDB_CORE_MODEL_SELECTION_H_
#define MOTIONDB_CORE_MODEL_SELECTION_H_

#include <cstdint>
#include <vector>

#include "core/fit.h"
#include "core/motion.h"
#include "core/status.h"

namespace motiondb {

struct ModelScore {
  int oscillators = 0;
  int satellites = 0;      // as fitted (grid-rounded)
  int64_t samples = 0;     // coordinate samples with data
  int64_t parameters = 0;  // (satellites + 1) per coordinate + frequencies
  double rss = 0.0;        // mm^2
  double aicc = 0.0;
  double relative_error = 0.0;
  double mpjpe_mm = 0.0;
};

// AICc = n ln(RSS/n) + 2k + 2k(k+1)/(n-k-1) for a fitted segment of
// `motion`; +inf when n <= k + 1 (too many parameters for the data).
ModelScore ScoreSegment(const Motion& motion, const SegmentModel& segment);

// Fits every (oscillators, satellites) pair on the whole motion as one
// segment and fills `table` (row order: oscillators major). `best` gets
// `base` with the pair of lowest AICc.
Status SelectModelSize(const Motion& motion, const FitOptions& base,
                       const std::vector<int>& oscillators,
                       const std::vector<int>& satellites,
                       std::vector<ModelScore>* table, FitOptions* best);

struct SegmentationOptions {
  // Candidate cuts every `step_s` seconds; segments at least `min_s` long.
  double step_s = 0.5;
  double min_s = 2.0;
  int max_candidates = 24;  // step grows for long motions
};

// Cuts minimising the summed AICc of the segments (dynamic programming
// over candidate cut frames; every candidate segment is fitted once).
Status AutoSegment(const Motion& motion, const FitOptions& options,
                   const SegmentationOptions& seg_options,
                   std::vector<int>* cuts);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_SELECTION_H_
