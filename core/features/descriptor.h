// Per-body-part trajectories for exact (re-rank) comparison of motions, and
// dynamic time warping between them. A part's trajectory is the centroid of
// its points relative to the root (the trunk centroid), expressed in a body
// frame (left, up, forward) fixed over the segment, so that where the
// subject stands and which way it faces do not matter; the trunk's own
// trajectory is the root's movement without its straight-line travel.
#ifndef MOTIONDB_CORE_FEATURES_DESCRIPTOR_H_
#define MOTIONDB_CORE_FEATURES_DESCRIPTOR_H_

#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

struct TrajectoryOptions {
  // Samples per second after resampling (linear interpolation), > 0.
  double rate_hz = 10.0;
  // Upper bound on samples; a longer segment is resampled to this many.
  int max_samples = 96;
  // Rotate into the body frame (heading-normalised); false keeps the
  // recording's axes.
  bool heading_normalise = true;
  // Divide every part by the body's size (mean root-to-leg distance), so
  // subjects of different height compare; false keeps millimetres.
  bool scale_normalise = true;
};

// samples x 3 per part, row-major floats; an absent part is empty.
struct PartTrajectories {
  int samples = 0;
  std::array<std::vector<float>, kNumBodyParts> parts;
};

// Trajectories of `positions` (frames x 3 * points, mm, NaN = missing),
// whose point i belongs to part point_parts[i] (-1: none), sampled at `fps`.
// InvalidArgument when sizes disagree, fps <= 0 or there are < 2 frames.
Status ComputePartTrajectories(const Eigen::MatrixXd& positions,
                               const std::vector<int>& point_parts, double fps,
                               const TrajectoryOptions& options,
                               PartTrajectories* out);

// DTW between two sequences of `dims`-dimensional rows (row-major): the
// minimum over monotone alignments of the summed Euclidean row distances,
// divided by na + nb so sequences of different lengths compare. `band` > 0
// limits |i * nb / na - j| to band samples (Sakoe-Chiba); <= 0: no limit.
// Empty input returns 0 when both are empty, else the other's mean norm.
double DtwDistance(const float* a, int na, const float* b, int nb, int dims,
                   int band = 0);

// Per part: DtwDistance of the two parts (an absent part compares as a
// zero trajectory; two absent parts are 0 apart).
std::array<double, kNumBodyParts> PartDtwDistances(const PartTrajectories& a,
                                                   const PartTrajectories& b,
                                                   int band = 0);

// Removes each column's least-squares line over time (travel, drift).
void DetrendColumns(Eigen::MatrixXd* x);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_FEATURES_DESCRIPTOR_H_
