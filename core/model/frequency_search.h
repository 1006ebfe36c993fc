// Frequency search for the oscillator centers (internal to core/).
//
// The paper searches an exhaustive grid (n <= 2) or random vectors (n > 2)
// for the frequencies minimising the relative error (eq. 26). The error
// surface has basins only ~1/duration wide, so a fixed grid either misses
// them or costs thousands of least-squares fits. We keep the paper's
// objective and search shape but draw the candidates from the signal: the
// peaks of the coordinates' power spectrum, their subharmonics and a few
// slow "clock" frequencies (the paper's slow + fast oscillator pair),
// then refine the best few by a shrinking pattern search in Hz.
// Each evaluation fits on subsampled frames, with the coordinates scaled
// by the paper's denominators and reduced to their principal components.
#ifndef MOTIONDB_CORE_MODEL_FREQUENCY_SEARCH_H_
#define MOTIONDB_CORE_MODEL_FREQUENCY_SEARCH_H_

#include <vector>

#include <Eigen/Core>

#include "core/model/fit.h"

namespace motiondb {

struct SearchPlan {
  BasisSpec spec;      // basis evaluated during the search
  double lo_hz = 0.0;  // search range
  double hi_hz = 0.0;
  int stride = 1;      // frame subsampling during the search
};

// The plan for a segment of `frames` frames at `fps`.
SearchPlan PlanSearch(const FitOptions& options, int frames, double fps);

// Grid size per oscillator that best matches `satellites`.
int PerAxisFor(int satellites, int oscillators, BasisKind kind);

// Sharpness values worth trying for `spec`'s kind and grid size.
std::vector<double> SharpnessCandidates(const BasisSpec& spec);

struct SearchOutcome {
  std::vector<double> frequencies_hz;  // ascending
  // sqrt(sum of squared relative residuals / columns): eq. (26) squared
  // and pooled, on the search frames.
  double error = 0.0;
  int evaluations = 0;
};

// Searches frequencies for `coords` (frames x C, no NaN, C >= 1). With
// `known` (options.oscillators - 1 frequencies) only the last oscillator's
// candidates are scored, each beside `known`, before the usual refinement.
SearchOutcome RunFrequencySearch(const Eigen::MatrixXd& coords, double fps,
                                 const FitOptions& options,
                                 const std::vector<double>& known = {});

// The strongest periodicity of `coords` (frames x C, no NaN): the highest
// peak in [lo_hz, hi_hz] of the pooled power spectrum of the columns
// (scaled as for the search, detrended, Hann-windowed) on a grid of
// 1 / (4 duration), refined by parabolic interpolation; the frames are
// subsampled to about `rows`. 0 when there is no peak in the range.
double DominantFrequency(const Eigen::MatrixXd& coords, double fps, double lo_hz,
                         double hi_hz, int rows);
// DominantFrequency of each of several coordinate sets of the same frames
// (same row count; e.g. a window's body parts), bit for bit, with one
// trigonometric table for all their spectra.
std::vector<double> DominantFrequencies(const std::vector<const Eigen::MatrixXd*>& coords,
                                        double fps, double lo_hz, double hi_hz, int rows);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_MODEL_FREQUENCY_SEARCH_H_
