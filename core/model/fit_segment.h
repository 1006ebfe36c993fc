// The steps of fitting one segment's network (internal to core/): FitMotion
// runs them in order; the model-size selection searches the frequencies
// once per oscillator count and scores several satellite grids with them.
#ifndef MOTIONDB_CORE_MODEL_FIT_SEGMENT_H_
#define MOTIONDB_CORE_MODEL_FIT_SEGMENT_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/model/fit.h"
#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

constexpr int kMinSegmentFrames = 8;
// Seconds of cross-fade on each side of a segment boundary.
constexpr double kBlendSeconds = 0.2;

// A segment [start, end) whose network is fitted on [fit_start, fit_end),
// the blend zones around it included; t = 0 at fit_start.
struct SegmentRange {
  int start = 0, end = 0, fit_start = 0, fit_end = 0;
};

struct AbsoluteErrors {
  double rmse_mm = 0.0;
  double mpjpe_mm = 0.0;
  double sq_sum = 0.0;  // sum of squared coordinate errors
  int64_t coord_count = 0;
  double dist_sum = 0.0;  // sum of per-point Euclidean errors
  int64_t point_count = 0;
};
// Errors of `fit` against `recorded` over the samples recorded has.
AbsoluteErrors ComputeAbsoluteErrors(const Eigen::MatrixXd& recorded,
                                     const Eigen::MatrixXd& fit);

// Frame times (s) of `rows` frames starting `offset` frames after t = 0.
Eigen::VectorXd FrameTimes(int rows, int offset, double fps);

// Columns of the points named in `names` (all points when empty);
// InvalidArgument naming an unknown point.
Status SearchColumns(const Motion& motion, const std::vector<std::string>& names,
                     std::vector<int>* cols);

// Step 1: the frequencies of options.oscillators centers for the range
// (extending `known` by one when given; see SearchFrequencies).
Status SearchSegmentFrequencies(const Motion& motion, const FitOptions& options,
                                const SegmentRange& range,
                                std::vector<double>* frequencies_hz,
                                const std::vector<double>& known = {});

// Step 2: the basis (options' network, sharpness chosen) and ridge weight
// that predict held-out frames best.
struct WeightPlan {
  BasisSpec spec;
  int sharpness_index = 0;  // into SharpnessCandidates(spec)
  double lambda = 1e-6;
};
WeightPlan ChooseWeightPlan(const Motion& motion, const FitOptions& options,
                            const std::vector<double>& frequencies_hz,
                            const SegmentRange& range);

// `plan`'s sharpness (by candidate index, i.e. the same bump width
// relative to the grid spacing) and ridge for options' network.
WeightPlan SameWeightPlanFor(const FitOptions& options, const WeightPlan& plan,
                             int frames, double fps);

// Step 3: weights on every frame of the range and the segment's errors on
// its own frames.
Status FitSegmentWeights(const Motion& motion, const std::vector<double>& frequencies_hz,
                         const WeightPlan& plan, const SegmentRange& range,
                         SegmentModel* segment);

// Steps 1-3 with options' network.
Status FitSegment(const Motion& motion, const FitOptions& options,
                  const SegmentRange& range, SegmentModel* segment);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_FIT_SEGMENT_H_
