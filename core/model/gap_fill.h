// Gap filling: estimates the missing samples (NaN) of every point that has
// data somewhere, leaving every recorded coordinate bit-for-bit unchanged.
//
// kCombined (the default) predicts each gap with several fills and uses the
// one that was best on gaps of the same length planted in that point's own
// recorded samples (self-validation):
//  * linear and cubic-spline interpolation across the gap (time only);
//  * a low-rank model of the whole take (iterative SVD, the PCA fill of
//    Gloersen & Federolf 2016) predicting the point from the other points
//    recorded at that frame, offset to meet the recorded samples at both
//    gap edges (cross-marker structure);
//  * a rigid cluster: the points whose distance to this one varies least
//    over the take; at every gap frame the rigid motion of that cluster
//    since the last (and until the next) recorded sample is applied to the
//    point's recorded position there;
//  * the mean of the rigid and low-rank fills.
// The other methods are the baselines the bench compares against.
#ifndef MOTIONDB_CORE_MODEL_GAP_FILL_H_
#define MOTIONDB_CORE_MODEL_GAP_FILL_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

enum class FillMethod : int {
  kCombined = 0,
  kLinear = 1,        // straight line between the gap's edge samples
  kCubicSpline = 2,   // natural cubic spline through nearby recorded samples
  kIterativeSvd = 3,  // low-rank (PCA) imputation, iterated to convergence
};
// "combined", "linear", "spline", "svd".
const char* FillMethodName(FillMethod method);

struct GapFillOptions {
  FillMethod method = FillMethod::kCombined;
};

struct GapFillReport {
  // Point samples (a point at a frame) with a missing coordinate that were
  // filled; gaps: maximal runs of such samples; longest_gap_frames: the
  // longest run.
  int64_t filled_samples = 0;
  int gaps = 0;
  int longest_gap_frames = 0;
  // Points without one complete recorded sample: left as they are.
  std::vector<std::string> points_without_data;
};

// Fills motion->positions in place. A gap that touches the first or last
// frame is filled too (interpolation then holds the nearest recorded
// sample). InvalidArgument when a coordinate is infinite or no point has a
// complete sample.
Status FillGaps(const GapFillOptions& options, Motion* motion,
                GapFillReport* report);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_GAP_FILL_H_
