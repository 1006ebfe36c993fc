// Model size chosen by the model itself: the corrected Akaike information
// criterion (AICc, as in the paper's Fig. 13) weighs a fit's residual
// against its parameter count. Recordings here are smooth (their sample
// noise is ~0.01 mm), so a plain AICc keeps rewarding satellites until the
// network interpolates the frames; the residual variance is therefore
// floored at FitOptions::noise_floor_mm^2, below which a closer fit is
// worth nothing.
#ifndef MOTIONDB_CORE_MODEL_MODEL_SELECTION_H_
#define MOTIONDB_CORE_MODEL_MODEL_SELECTION_H_

#include <cstdint>
#include <vector>

#include "core/model/fit.h"
#include "core/model/fit_segment.h"
#include "core/base/motion.h"
#include "core/base/status.h"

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

// AICc = n ln(max(RSS/n, noise_floor_mm^2)) + 2k + 2k(k+1)/(n-k-1) for a
// fitted segment of `motion`; +inf when n <= k + 1 (too many parameters
// for the data). A zero floor still keeps a perfect fit from scoring -inf.
ModelScore ScoreSegment(const Motion& motion, const SegmentModel& segment,
                        double noise_floor_mm = 0.0);

// Fits every (oscillators, satellites) pair on the whole motion as one
// segment and fills `table` (row order: oscillators major). `best` gets
// `base` with the pair of lowest AICc (base.noise_floor_mm applies).
Status SelectModelSize(const Motion& motion, const FitOptions& base,
                       const std::vector<int>& oscillators,
                       const std::vector<int>& satellites,
                       std::vector<ModelScore>* table, FitOptions* best);

// The sizes options.auto_size tries: for 1, 2 and 3 oscillators a few grids
// per oscillator (satellites = per_axis^n), smallest first.
struct SizeCandidate {
  int oscillators = 2;
  int per_axis = 10;
};
const std::vector<SizeCandidate>& AutoSizeCandidates();

// Fits `range` of `motion` with options' network, or with options.auto_size
// the candidate of lowest AICc. Two oscillators are tried first, then one
// while the smallest two-oscillator grid wins and three (extending the two
// frequencies) while the largest does. Frequencies are searched once per
// count; a count's grids are scored smallest first until the AICc rises.
// `score` (may be null) gets the chosen model's score.
Status FitSegmentModel(const Motion& motion, const FitOptions& options,
                       const SegmentRange& range, SegmentModel* segment,
                       ModelScore* score);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_MODEL_SELECTION_H_
