// Retrieval features of a fitted segment: small, fixed-size vectors whose
// dimensions each belong to one body part, so a query can weight parts.
#ifndef MOTIONDB_CORE_FEATURES_FEATURES_H_
#define MOTIONDB_CORE_FEATURES_FEATURES_H_

#include <array>
#include <vector>

#include "core/model/fit.h"
#include "core/base/motion.h"
#include "core/base/status.h"

namespace motiondb {

// Per body part, in this order:
//  [0] rhythm: kRhythmScale * log2 Hz of the part's dominant periodicity
//      over the window (the peak of the spectrum of its root-relative
//      points, the trunk's absolute ones; core/features/window_features.h);
//  [1] amplitude: log2 of 1 + RMS root-relative displacement in cm;
//  [2] posture: kPostureScale * the part's mean height above the root, in
//      body sizes (root-to-legs distance), in the heading-normalised body
//      frame (core/features/descriptor.h); for the trunk the RMS of its vertical bob.
// The scales weigh the three under the index's squared Euclidean distance;
// they were chosen on bench/retrieval_bench (see bench/README.md).
constexpr int kFeaturesPerPart = 3;
constexpr double kRhythmScale = 0.5;
constexpr double kPostureScale = 10.0;
constexpr int kFeatureDims = kNumBodyParts * kFeaturesPerPart;
// Version of the layout above, stored with every segment's features.
// 1: per part log2 f1, log2 f2, amplitude (before posture was added);
// 2: rhythm = the faster of a 2-oscillator search's frequencies;
// 3: rhythm = the window's own spectral peak.
constexpr int kFeaturesVersion = 3;

// The body part (0..5) that feature dimension `dim` belongs to.
inline int FeaturePart(int dim) { return dim / kFeaturesPerPart; }

// The features of the left/right mirror image of the motion a vector was
// computed from: the left and right arms' blocks swap, as do the legs';
// head and trunk stay. A feature that is signed along the body's lateral
// axis changes sign (kLateralFeature; none is today). Every mirrored
// query goes through this function, so a lateral feature added later
// needs only its flag set here. `features` has kFeatureDims values.
constexpr std::array<bool, kFeaturesPerPart> kLateralFeature{{false, false, false}};
int MirrorPart(int part);
std::vector<float> MirrorFeatures(const std::vector<float>& features);

// The tempo-free form of a vector: every present part's rhythm (dim 0 of
// its block) minus the unweighted mean rhythm over the present parts,
// computed in double and rounded once (clamped to the float range so it
// stays finite); amplitude and posture as they are.
// A part is present when any of its three values is not zero (an absent
// part has zeros, core/features/window_features.h). A common change of
// tempo adds one constant to every present part's rhythm, so it leaves
// this form unchanged (to float rounding) while differences between
// parts, the ratios of their frequencies, stay.
std::vector<float> TempoFreeFeatures(const std::vector<float>& features);

// What a per-part oscillator search finds in one segment (the part's own
// two centers; bench/retrieval_bench compares them as features alone).
struct PartRhythms {
  std::array<bool, kNumBodyParts> present{};  // false: no complete column
  // The part's own two frequencies, ascending.
  std::array<std::array<double, 2>, kNumBodyParts> frequencies_hz{};
};

// Runs a 2-oscillator frequency search on each part's root-relative
// coordinates over frames [segment.start, segment.end) of `motion`.
Status ComputePartRhythms(const Motion& motion, const SegmentModel& segment,
                          PartRhythms* out);

// Computes kFeatureDims features for frames [segment.start, segment.end) of
// `motion` (core/features/window_features.h on its frames). A part with no points
// gets zeros (it then matches only parts that are also absent).
Status ComputeSegmentFeatures(const Motion& motion,
                              const SegmentModel& segment,
                              std::vector<float>* features);

}  // namespace motiondb

#endif  // MOTIONDB_CORE_FEATURES_FEATURES_H_
