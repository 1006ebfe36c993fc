// Retrieval features of a fitted segment: small, fixed-size vectors whose
// dimensions each belong to one body part, so a query can weight parts.
#ifndef MOTIONDB_CORE_FEATURES_H_
#define MOTIONDB_CORE_FEATURES_H_

#include <vector>

#include "core/fit.h"
#include "core/motion.h"
#include "core/status.h"

namespace motiondb {

// Per body part: the part's own two frequencies (log2 Hz, ascending) and a
// movement amplitude (log2 of 1 + RMS root-relative displacement in cm).
constexpr int kFeaturesPerPart = 3;
constexpr int kFeatureDims = kNumBodyParts * kFeaturesPerPart;

// The body part (0..5) that feature dimension `dim` belongs to.
inline int FeaturePart(int dim) { return dim / kFeaturesPerPart; }

// Computes kFeatureDims features for frames [segment.start, segment.end) of
// `motion`. A part with no points gets zeros (it then matches only parts
// that are also absent).
Status ComputeSegmentFeatures(const Motion& motion,
                              const SegmentModel& segment,
                              std::vector<float>* features);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_FEATURES_H_
